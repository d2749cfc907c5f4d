"""Foot contacts: when each foot is planted, from the height and speed of its lowest point.

The combined test (low *and* still) is the HuMoR heuristic that pybvh 0.9's
``foot_contacts`` also uses; we compute it on our own forward kinematics so it works on
any rig :func:`.rig.find_legs` understands (pybvh's reader rejects position channels below
the root). Thresholds scale with the leg length, so centimetre and inch rigs read alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError
from .kinematics import Kinematics, forward_kinematics
from .rig import Leg, Legs, find_legs
from .skeleton import Motion

__all__ = ["FootContact", "Contacts", "detect_contacts", "intervals", "contact_fraction"]

HEIGHT_FRACTION = 0.10  # planted: lowest foot point within 10 % of the leg length of the floor
SPEED_FRACTION = 0.6    # ... and moving slower than 0.6 leg lengths per second
MIN_RUN_S = 0.05        # contacts and gaps shorter than this are jitter


@dataclass(frozen=True, eq=False)
class FootContact:
    """Contacts of one foot.

    Attributes
    ----------
    side : str
        ``"L"`` or ``"R"``.
    mask : (F,) bool array
        In contact in that frame.
    height : (F,) array
        Height above the clip's floor of the foot's lowest point (ankle, toe, toe tip).
    speed : (F,) array
        Horizontal speed of its slowest point (units per second).
    """

    side: str
    mask: np.ndarray
    height: np.ndarray
    speed: np.ndarray

    @property
    def fraction(self) -> float:
        return float(self.mask.mean()) if len(self.mask) else 0.0


@dataclass(frozen=True, eq=False)
class Contacts:
    """Contacts of both feet of a motion."""

    left: FootContact
    right: FootContact
    frame_time: float

    def __iter__(self):
        return iter((self.left, self.right))

    @property
    def fraction(self) -> float:
        """Share of foot-frames in contact (both feet)."""
        return 0.5 * (self.left.fraction + self.right.fraction)

    def intervals(self) -> dict[str, list[tuple[float, float]]]:
        """``{"L": [(start_s, end_s), ...], "R": ...}`` in seconds (end inclusive)."""
        return {c.side: [(a * self.frame_time, b * self.frame_time)
                         for a, b in intervals(c.mask)] for c in self}


def intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    """Runs of True in ``mask`` as ``(first, last)`` frame indices (inclusive)."""
    m = np.asarray(mask, bool).astype(np.int8)
    edges = np.diff(np.concatenate([[0], m, [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True)]


def _drop_short(mask: np.ndarray, value: bool, min_len: int) -> np.ndarray:
    """Runs of ``value`` shorter than ``min_len`` frames (not touching the ends) flipped."""
    out = mask.copy()
    runs = intervals(out if value else ~out)
    for a, b in runs:
        if b - a + 1 < min_len and a > 0 and b < len(out) - 1:
            out[a:b + 1] = not value
    return out


def _leg_length(motion: Motion, leg: Leg) -> float:
    sk = motion.skeleton
    length = sum(float(np.linalg.norm(sk.joints[k].offset)) for k in (leg.knee, leg.foot))
    return max(length, 1e-9)


def _foot_points(kin: Kinematics, motion: Motion, leg: Leg) -> np.ndarray:
    """(P, F, 3) the points a foot stands on: ankle, toe joint and toe tip (as present)."""
    pts = [kin.positions[:, leg.foot]]
    sk = motion.skeleton
    if leg.toe is not None:
        pts.append(kin.positions[:, leg.toe])
        if sk.joints[leg.toe].end_site is not None:
            pts.append(kin.end_sites[:, leg.toe])
    elif sk.joints[leg.foot].end_site is not None:
        pts.append(kin.end_sites[:, leg.foot])
    return np.stack(pts)


def _speed(p: np.ndarray, frame_time: float) -> np.ndarray:
    """(..., F) horizontal speed of points (..., F, 3), centred differences."""
    step = np.linalg.norm(np.diff(p[..., [0, 2]], axis=-2), axis=-1) / frame_time
    return np.concatenate([step[..., :1], 0.5 * (step[..., 1:] + step[..., :-1]),
                           step[..., -1:]], axis=-1)


def detect_contacts(motion: Motion, legs: Legs | None = None, feet=None,
                    kin: Kinematics | None = None, floor: float | None = None) -> Contacts:
    """Foot contacts of ``motion``.

    Parameters
    ----------
    motion : Motion
    legs : Legs, optional
        Found by :func:`.rig.find_legs` (with ``feet``) when not given.
    feet : (left, right) or "LEFT,RIGHT", optional
        Ankle joint names when the rig's are not recognised.
    kin : Kinematics, optional
        Precomputed forward kinematics.
    floor : float, optional
        Ground height; default the 2nd percentile of the lower foot's height over the clip
        (robust to a few glitched frames).

    Returns
    -------
    Contacts
        A foot is planted where its lowest point is within ``HEIGHT_FRACTION`` leg lengths
        of the floor and slower than ``SPEED_FRACTION`` leg lengths per second; contacts
        and gaps shorter than ``MIN_RUN_S`` are removed.
    """
    if motion.n_frames < 2:
        raise InputError("contact detection needs at least 2 frames")
    legs = find_legs(motion.skeleton, feet) if legs is None else legs
    kin = forward_kinematics(motion) if kin is None else kin
    pts = {leg.side: _foot_points(kin, motion, leg) for leg in legs}
    if floor is None:
        lowest = np.minimum(pts["L"][..., 1].min(axis=0), pts["R"][..., 1].min(axis=0))
        floor = float(np.percentile(lowest, 2.0))
    min_len = max(1, int(round(MIN_RUN_S / motion.frame_time)))
    out = {}
    for leg in legs:
        p = pts[leg.side]
        scale = _leg_length(motion, leg)
        h = p[..., 1] - floor                   # (P, F)
        v = _speed(p, motion.frame_time)        # (P, F)
        # planted when any of its points (heel, ball, toe) is low and still: a rolling
        # foot stands on different points through the stance
        mask = np.any((h < HEIGHT_FRACTION * scale) & (v < SPEED_FRACTION * scale), axis=0)
        mask = _drop_short(_drop_short(mask, True, min_len), False, min_len)
        out[leg.side] = FootContact(leg.side, mask, h.min(axis=0), v.min(axis=0))
    return Contacts(out["L"], out["R"], motion.frame_time)


def contact_fraction(motion: Motion, feet=None) -> float:
    """Share of foot-frames in contact (see :func:`detect_contacts`)."""
    return detect_contacts(motion, feet=feet).fraction
