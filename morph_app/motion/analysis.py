"""Gait quality of a motion: foot strikes, alternation errors, foot sliding.

What Figs. 5–6 of the paper show by eye, counted: a walk alternates feet (L, R, L, …);
a blend that lets one foot strike twice while the other stands has an *alternation error*.
A planted foot should not move; its horizontal speed while in contact is *foot sliding*.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError
from .kinematics import Kinematics, forward_kinematics
from .rig import find_legs
from .skeleton import Motion

__all__ = ["FootTrack", "GaitAnalysis", "foot_tracks", "analyze_gait"]



@dataclass(frozen=True, eq=False)
class FootTrack:
    """One foot over time.

    Attributes
    ----------
    foot : str
        ``"L"`` or ``"R"``.
    ankle : (F, 3) array
        Ankle (Foot joint) positions: what the foot-trajectory figures draw.
    height : (F,) array
        Height of the foot's lowest point (ankle, toe joint, toe tip) above the floor
        (see :func:`foot_tracks`).
    """

    foot: str
    ankle: np.ndarray
    height: np.ndarray


@dataclass(frozen=True)
class GaitAnalysis:
    """Foot strikes and their quality.

    Attributes
    ----------
    strikes : list of (float, str)
        ``(seconds, "L" | "R")`` for every landing, in time order.
    alternation_errors : int
        Consecutive strikes by the same foot.
    sliding : float
        Mean horizontal speed of the ankle while the foot is in contact (units/s).
    contact_fraction : float
        Share of foot-frames in contact.
    """

    strikes: list[tuple[float, str]]
    alternation_errors: int
    sliding: float
    contact_fraction: float

    @property
    def n_strikes(self) -> int:
        return len(self.strikes)

    @property
    def sequence(self) -> str:
        """The strikes as a string, e.g. ``"RLRLRL"``."""
        return "".join(f for _, f in self.strikes)


def foot_tracks(motion: Motion, kin: Kinematics | None = None, floor: str = "lowest-foot",
                feet=None) -> dict[str, FootTrack]:
    """Ankle positions and foot heights of both feet.

    Parameters
    ----------
    floor : {"lowest-foot", "clip"}
        What a height is measured from. ``"lowest-foot"`` (default): the lower foot of the
        same frame, i.e. the character is grounded by its lowest foot, as a game engine
        would place it; a blend whose pelvis floats or sinks is still read step by step.
        ``"clip"``: the lowest foot point over the whole clip.
    feet : (left, right) or "LEFT,RIGHT", optional
        Ankle joints, for rigs whose feet are not recognised by name (:mod:`.rig`).
    """
    sk = motion.skeleton
    kin = forward_kinematics(motion) if kin is None else kin
    low = {}
    ankles = {}
    for leg in find_legs(sk, feet):
        f, a = leg.side, leg.foot
        pts = [kin.positions[:, a, 1]]
        if leg.toe is not None:
            pts.append(kin.positions[:, leg.toe, 1])
            if sk.joints[leg.toe].end_site is not None:
                pts.append(kin.end_sites[:, leg.toe, 1])
        elif sk.joints[a].end_site is not None:
            pts.append(kin.end_sites[:, a, 1])
        low[f] = np.min(np.stack(pts), axis=0)
        ankles[f] = kin.positions[:, a]
    if floor == "lowest-foot":
        ground = np.minimum(low["L"], low["R"])
    elif floor == "clip":
        ground = np.full(motion.n_frames, min(low["L"].min(), low["R"].min()))
    else:
        raise InputError(f"floor must be 'lowest-foot' or 'clip', got {floor!r}")
    return {f: FootTrack(f, ankles[f], low[f] - ground) for f in ("L", "R")}


CONTACT_FRACTION = 0.025  # of the leg length: 2 cm on a 86 cm leg
LIFT_FRACTION = 0.06      # 5 cm on a 86 cm leg


def _leg_length(motion: Motion, feet) -> float:
    sk = motion.skeleton
    lengths = [sum(float(np.linalg.norm(sk.joints[k].offset)) for k in (leg.knee, leg.foot))
               for leg in find_legs(sk, feet)]
    return max(float(np.mean(lengths)), 1e-9)


def analyze_gait(motion: Motion, contact: float | None = None, lift: float | None = None,
                 kin: Kinematics | None = None, feet=None) -> GaitAnalysis:
    """Foot strikes, alternation errors and sliding of ``motion``.

    Parameters
    ----------
    contact : float, optional
        A foot is in contact when its lowest point is within this height of the floor
        (skeleton units); default ``CONTACT_FRACTION`` of the leg length, so inch and
        centimetre rigs read alike.
    lift : float, optional
        A foot has stepped when it rose above this height since its last contact; the next
        contact is then a strike (hysteresis, so shuffles and jitter are no steps); default
        ``LIFT_FRACTION`` of the leg length.
    feet : (left, right) or "LEFT,RIGHT", optional
        Ankle joints, for rigs whose feet are not recognised by name.

    Returns
    -------
    GaitAnalysis
    """
    if contact is None or lift is None:
        leg = _leg_length(motion, feet)
        contact = CONTACT_FRACTION * leg if contact is None else contact
        lift = LIFT_FRACTION * leg if lift is None else lift
    if not 0 < contact < lift:
        raise InputError("need 0 < contact < lift")
    tracks = foot_tracks(motion, kin, feet=feet)
    ft = motion.frame_time
    strikes = []
    speeds, n_contact = [], 0
    for f, tr in tracks.items():
        h = tr.height
        down = h < contact
        lifted = not down[0]
        for k in range(1, len(h)):
            if h[k] > lift:
                lifted = True
            elif down[k] and lifted:
                lifted = False
                # sub-frame landing time where h crosses the contact height
                frac = (h[k - 1] - contact) / max(h[k - 1] - h[k], 1e-12)
                strikes.append(((k - 1 + min(max(frac, 0.0), 1.0)) * ft, f))
        vel = np.linalg.norm(np.diff(tr.ankle[:, [0, 2]], axis=0), axis=1) / ft
        both = down[1:] & down[:-1]  # in contact at both ends of the frame step
        speeds.append(vel[both])
        n_contact += int(down.sum())
    strikes.sort()
    errors = sum(1 for a, b in zip(strikes, strikes[1:], strict=False) if a[1] == b[1])
    allv = np.concatenate(speeds)
    sliding = float(allv.mean()) if len(allv) else 0.0
    return GaitAnalysis(strikes, errors, sliding, n_contact / (2 * motion.n_frames))
