"""A motion as a curve in joint space R^d (paper §4, Remark 9).

Every rotation channel becomes one coordinate in radians, unwrapped over time so a
359° → 1° step is a 2° step, not a jump across the torus. The reference parameter is time
at the uniform frame rate, mapped to [0, 1]. Position channels (the root translation) are
not part of the curve: they are carried beside it and blended after alignment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.curve import Curve
from ..core.errors import InputError
from .skeleton import Motion, Skeleton

__all__ = ["JointSpaceCurve", "to_joint_space", "from_joint_space", "unwrap_degrees",
           "srv_geodesic"]


def unwrap_degrees(angles: np.ndarray) -> np.ndarray:
    """(F, k) angles in degrees with every frame-to-frame jump above 180° unwrapped."""
    return np.rad2deg(np.unwrap(np.deg2rad(np.asarray(angles, dtype=float)), axis=0))


@dataclass(frozen=True, eq=False)
class JointSpaceCurve:
    """A motion split into its joint-space curve and its translations.

    Attributes
    ----------
    skeleton : Skeleton
    angles : (F, d) array
        Rotation channels in radians, unwrapped over time, in channel order.
    translations : (F, p) array
        Position channels (skeleton units), in channel order.
    frame_time : float
    rotation_columns, position_columns : int arrays
        Where the two parts sit in a BVH row.
    """

    skeleton: Skeleton
    angles: np.ndarray
    translations: np.ndarray
    frame_time: float
    rotation_columns: np.ndarray
    position_columns: np.ndarray

    @property
    def n_frames(self) -> int:
        return len(self.angles)

    @property
    def duration(self) -> float:
        return (self.n_frames - 1) * self.frame_time

    @property
    def params(self) -> np.ndarray:
        """(F,) reference parameters: time over duration, uniform in [0, 1]."""
        return np.linspace(0.0, 1.0, self.n_frames)

    def curve(self) -> Curve:
        """The joint-space curve as a :class:`~morph_app.Curve`, parameter = time."""
        return Curve(self.angles, closed=False, params=self.params)


def to_joint_space(motion: Motion) -> JointSpaceCurve:
    """Split ``motion`` into unwrapped joint angles (radians) and translations.

    Raises
    ------
    InputError
        If the motion has fewer than 2 frames or no rotation channels.
    """
    sk = motion.skeleton
    if motion.n_frames < 2:
        raise InputError("a motion needs at least 2 frames to be a curve")
    rot = sk.columns("rotation")
    pos = sk.columns("position")
    if len(rot) == 0:
        raise InputError("the motion has no rotation channels")
    angles = np.unwrap(np.deg2rad(motion.channels[:, rot]), axis=0)
    return JointSpaceCurve(sk, angles, motion.channels[:, pos].copy(), motion.frame_time,
                           rot, pos)


def from_joint_space(skeleton: Skeleton, angles: np.ndarray, translations: np.ndarray,
                     frame_time: float) -> Motion:
    """Assemble a :class:`Motion` from angles (radians) and translations (the inverse split).

    Angles are written in degrees as they are, possibly beyond ±180° (BVH allows that, and
    it keeps the motion continuous).
    """
    rot = skeleton.columns("rotation")
    pos = skeleton.columns("position")
    angles = np.asarray(angles, dtype=float)
    translations = np.asarray(translations, dtype=float).reshape(len(angles), len(pos))
    rows = np.zeros((len(angles), skeleton.n_channels))
    rows[:, rot] = np.rad2deg(angles)
    rows[:, pos] = translations
    return Motion(skeleton, rows, frame_time)


def srv_geodesic(c0: np.ndarray, c1: np.ndarray, t: float, s: np.ndarray | None = None
                 ) -> np.ndarray:
    """Point ``t`` of the SRV geodesic (eq. 9) between two curves sampled on one grid.

    Parameters
    ----------
    c0, c1 : (n, d) arrays
        Both curves at the same reference parameters ``s``.
    t : float
    s : (n,) array, optional
        Increasing grid from 0 to 1 (default: uniform).

    Returns
    -------
    (n, d) array
        ``Q⁻¹((1 − t) Q(ĉ0) + t Q(ĉ1))`` on the unit-length curves ĉ, scaled by the
        interpolated length and started at the interpolated first point; exactly ``c0`` at
        ``t = 0`` and ``c1`` at ``t = 1`` (the polylines' SRVs are piecewise constant).
    """
    n = len(c0)
    s = np.linspace(0.0, 1.0, n) if s is None else np.asarray(s, dtype=float)
    ds = np.diff(s)[:, None]
    d0, d1 = np.diff(c0, axis=0) / ds, np.diff(c1, axis=0) / ds
    len0 = float((np.linalg.norm(d0, axis=1, keepdims=True) * ds).sum())
    len1 = float((np.linalg.norm(d1, axis=1, keepdims=True) * ds).sum())

    def srv(v, length):
        if length <= 0:
            return np.zeros_like(v)
        v = v / length
        speed = np.linalg.norm(v, axis=1, keepdims=True)
        return np.where(speed > 0, v / np.sqrt(np.where(speed > 0, speed, 1.0)), 0.0)

    q = (1 - t) * srv(d0, len0) + t * srv(d1, len1)
    vel = np.linalg.norm(q, axis=1, keepdims=True) * q * ((1 - t) * len0 + t * len1)
    out = np.empty_like(c0)
    out[0] = (1 - t) * c0[0] + t * c1[0]
    out[1:] = out[0] + np.cumsum(vel * ds, axis=0)
    return out
