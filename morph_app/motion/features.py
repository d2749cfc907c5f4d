"""Feature times of a walk: when the left knee moves forward past the right knee (paper §4.2).

The signal is ``s(t) = (p_left_knee − p_right_knee) · forward(t)``, with ``forward`` the
horizontal direction the pelvis faces in that frame (perpendicular to the right-to-left hip
axis), so a walk that turns is still read correctly. A feature is a sign change of ``s``
from behind to in front; a hysteresis band (a fraction of the signal's range) keeps the
jitter of a character standing with its knees side by side from counting as crossings.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError
from .kinematics import Kinematics, forward_kinematics
from .rig import find_legs
from .skeleton import Motion

__all__ = ["FeatureTimes", "knee_signal", "detect_knee_crossings", "feature_times", "UP"]

UP = np.array([0.0, 1.0, 0.0])  # BVH convention: Y is up


@dataclass(frozen=True)
class FeatureTimes:
    """Feature times of one clip.

    Attributes
    ----------
    times : (n,) array
        Seconds from the first frame.
    params : (n,) array
        The same instants as reference parameters in [0, 1] (time / duration).
    """

    times: np.ndarray
    params: np.ndarray

    def __len__(self) -> int:
        return len(self.times)


def knee_signal(motion: Motion, kin: Kinematics | None = None, feet=None) -> np.ndarray:
    """(F,) signed forward distance of the left knee ahead of the right knee.

    Knees and hips are the feet's parents and grandparents (:func:`.rig.find_legs`), so
    any rig whose feet are recognised, or given as ``feet``, works.
    """
    legs = find_legs(motion.skeleton, feet)
    kin = forward_kinematics(motion) if kin is None else kin
    lk, rk = legs.left.knee, legs.right.knee
    lh, rh = legs.left.hip, legs.right.hip
    lateral = kin.positions[:, lh] - kin.positions[:, rh]
    forward = np.cross(lateral, UP)
    forward -= np.outer(forward @ UP, UP)
    norm = np.linalg.norm(forward, axis=1, keepdims=True)
    forward = forward / np.where(norm > 0, norm, 1.0)
    return np.einsum("fa,fa->f", kin.positions[:, lk] - kin.positions[:, rk], forward)


def detect_knee_crossings(motion: Motion, count: int | None = 3, hysteresis: float = 0.1,
                          kin: Kinematics | None = None, feet=None) -> FeatureTimes:
    """The first ``count`` times the left knee passes the right knee going forward.

    Parameters
    ----------
    motion : Motion
    count : int or None
        How many to return (``None``: all).
    hysteresis : float
        Half-width of the dead band as a fraction of ``max |s|``: a crossing counts only
        when ``s`` goes from below ``-h`` to above ``+h``; its time is the last zero of
        ``s`` in between, linearly interpolated between frames.
    kin : Kinematics, optional
        Precomputed forward kinematics.
    feet : (left, right) or "LEFT,RIGHT", optional
        Ankle joints, when the rig's are not recognised by name.

    Returns
    -------
    FeatureTimes
        Possibly fewer than ``count`` if the clip has fewer crossings.
    """
    if motion.n_frames < 2:
        raise InputError("feature detection needs at least 2 frames")
    s = knee_signal(motion, kin, feet)
    h = hysteresis * float(np.max(np.abs(s)))
    if h <= 0:
        return FeatureTimes(np.zeros(0), np.zeros(0))
    frames: list[float] = []
    state = 0  # -1 behind, +1 in front, 0 unknown
    last_zero = None
    for k in range(len(s)):
        if k > 0 and s[k - 1] < 0 <= s[k]:
            last_zero = (k - 1) + s[k - 1] / (s[k - 1] - s[k])
        if s[k] < -h:
            state = -1
        elif s[k] > h:
            if state == -1 and last_zero is not None:
                frames.append(last_zero)
                if count is not None and len(frames) >= count:
                    break
            state = 1
    f = np.asarray(frames, dtype=float)
    return FeatureTimes(f * motion.frame_time, f / (motion.n_frames - 1))


def feature_times(motion: Motion, count: int | None = 3, feet=None) -> FeatureTimes:
    """Automatic feature times: knee crossings; none (empty) when the clip has no legs
    that can be found or no crossings, so the caller can fall back."""
    try:
        return detect_knee_crossings(motion, count, feet=feet)
    except InputError:
        if feet is not None:
            raise  # the user named the feet: a wrong name is their mistake to hear about
        return FeatureTimes(np.zeros(0), np.zeros(0))
