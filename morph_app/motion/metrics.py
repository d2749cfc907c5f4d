"""Measures of a motion that say whether a blend pops, drifts or loses its root motion.

All angles are measured on rotations, never on Euler components: a joint's angular speed
in frame f is the angle of ``R_fᵀ R_{f+1}`` of its local rotation (the root's included),
and its angular acceleration the frame-to-frame change of that speed, in degrees per
frame².
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .pose import PoseTrack, pose_track
from .rotations import quat_angle
from .skeleton import Motion

__all__ = ["angular_speed", "angular_acceleration", "max_angular_acceleration",
           "pose_difference", "net_displacement", "AccelerationReport", "acceleration_report"]


def _track(x: Motion | PoseTrack) -> PoseTrack:
    return x if isinstance(x, PoseTrack) else pose_track(x)


def angular_speed(motion: Motion | PoseTrack) -> np.ndarray:
    """(F − 1, J) angle in degrees each joint's local rotation turns from frame to frame."""
    q = _track(motion).rotations
    return np.rad2deg(quat_angle(q[:-1], q[1:]))


def angular_acceleration(motion: Motion | PoseTrack) -> np.ndarray:
    """(F − 2, J) absolute change of :func:`angular_speed` between frames (degrees/frame²)."""
    return np.abs(np.diff(angular_speed(motion), axis=0))


def max_angular_acceleration(motion: Motion | PoseTrack) -> float:
    """The largest angular acceleration of any joint in any frame (degrees per frame²)."""
    acc = angular_acceleration(motion)
    return float(acc.max()) if acc.size else 0.0


def pose_difference(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """(F, J) angle in degrees between corresponding local rotations (F, J, 4)."""
    return np.rad2deg(quat_angle(q0, q1))


def net_displacement(motion: Motion | PoseTrack) -> np.ndarray:
    """(2,) the root's horizontal (X, Z) displacement from the first to the last frame."""
    p = _track(motion).root_position
    return np.array([p[-1, 0] - p[0, 0], p[-1, 2] - p[0, 2]])


@dataclass(frozen=True)
class AccelerationReport:
    """Largest angular accelerations of a blend and its inputs (degrees per frame²).

    ``ratio`` is the blend's over the larger of the inputs': a popping blend has a ratio
    far above 1 (the issue's bar: at most 2).
    """

    blend: float
    input_a: float
    input_b: float

    @property
    def ratio(self) -> float:
        ref = max(self.input_a, self.input_b)
        return self.blend / ref if ref > 0 else float("inf") if self.blend > 0 else 1.0


def acceleration_report(blend: Motion, a: Motion, b: Motion) -> AccelerationReport:
    """:class:`AccelerationReport` of ``blend`` against ``a`` and ``b``.

    Accelerations are per frame², so clips at different frame rates are compared at the
    blend's rate: each input's value is converted to degrees per second² and back to
    degrees per blend frame², a factor (blend frame time / input frame time)².
    """
    def per_blend_frame(m: Motion) -> float:
        scale = (blend.frame_time / m.frame_time) ** 2
        return max_angular_acceleration(m) * scale

    return AccelerationReport(max_angular_acceleration(blend), per_blend_frame(a),
                              per_blend_frame(b))
