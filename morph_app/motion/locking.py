"""Foot locking: hold each planted foot still on the ground, with two-bone IK of the leg.

What an animator's "foot lock" does after a blend. While a foot is in contact it rolls as
a real foot does — on its heel (the ankle), then on its ball (the toe joint) — and the
point it stands on does not slide: at each frame the foot is moved on the ground plane by
a *correction* that cancels the motion of its slowest point (the one it is rolling over),
so the pinned point stays where it was and the foot keeps its blended orientation and
height. The leg follows by two-bone IK: the thigh and shin turn just enough (law of
cosines) in the knee's own bending plane, the foot keeps its world orientation, and every
bone keeps its length; the body (the root and the hips) does not move.

The correction blends in over the first frames of a contact and, in the swing that
follows, blends out (smoothstep) to nothing by the next contact, so the foot lands where
the blend puts it and never pops. A correction never stretches the leg beyond the larger
of its blended extension and ``REACH_FRACTION`` of its length. Where moving the foot whole
would (a straight leg at toe-off, the blend's hips already ahead), the foot turns about its
held toe instead, the heel rising as a real foot's does, by at most ``MAX_PIVOT``; only
beyond that does the foot slide, just as far as needed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError
from .contacts import Contacts, intervals
from .kinematics import Kinematics, forward_kinematics
from .pose import UP, channels_from_pose, pose_track
from .rig import Leg, find_legs
from .rotations import matrix_to_quat, quat_conj, quat_mul, quat_rotate, slerp
from .skeleton import Motion

__all__ = ["lock_feet", "foot_corrections", "EASE_FRAMES", "REACH_FRACTION", "MAX_PIVOT"]

EASE_FRAMES = 0        # frames over which a lock takes hold at the start of a contact
REACH_FRACTION = 0.999  # a correction never straightens the leg beyond this of its length
MAX_PIVOT = np.deg2rad(40.0)  # the most a held toe lifts the heel beyond the blend's own
_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
_GROUND = [a for a in range(3) if a != UP]  # the ground-plane axes (X, Z)


@dataclass(frozen=True, eq=False)
class FootCorrection:
    """How far one foot is moved on the ground, frame by frame.

    Attributes
    ----------
    leg : Leg
    offset : (F, 3) array
        Added to the ankle's blended position (zero along the up axis unless the heel
        lifts about the toe).
    rotation : (F, 4) array
        Turns the foot's blended world orientation (the identity unless the heel lifts).
    pinned : (F,) bool array
        Frames where the foot is in contact and fully held.
    """

    leg: Leg
    offset: np.ndarray
    rotation: np.ndarray
    pinned: np.ndarray


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _leg_reach(kin: Kinematics, leg: Leg) -> float:
    p = kin.positions
    return float(np.linalg.norm(p[0, leg.knee] - p[0, leg.hip])
                 + np.linalg.norm(p[0, leg.foot] - p[0, leg.knee]))


def _within_reach(offset: np.ndarray, ankle: np.ndarray, hip: np.ndarray,
                  limit: np.ndarray) -> np.ndarray:
    """``offset`` (N, 3) shortened (never lengthened) so that ``ankle + offset`` lies within
    ``limit`` (N,) of ``hip``; ``ankle`` itself is within it."""
    r = ankle - hip
    aa = np.einsum("ij,ij->i", offset, offset)
    bb = 2.0 * np.einsum("ij,ij->i", r, offset)
    cc = np.einsum("ij,ij->i", r, r) - limit ** 2  # <= 0
    out = (aa + bb + cc > 0) & (aa > 1e-24)
    lam = np.ones(len(offset))
    if out.any():
        a, b, c = aa[out], bb[out], np.minimum(cc[out], 0.0)
        lam[out] = (-b + np.sqrt(np.maximum(b * b - 4 * a * c, 0.0))) / (2 * a)
    return offset * np.clip(lam, 0.0, 1.0)[:, None]


def _pivot(offset: np.ndarray, ankle: np.ndarray, toe: np.ndarray, hip: np.ndarray,
           limit: float):
    """The foot moved by ``offset`` (3,) at its toe, its heel lifted about the toe just
    enough that the ankle is within ``limit`` of ``hip``.

    Returns ``(ankle_offset (3,), rotation (4,))``, the ankle's move and the foot's extra
    world rotation, or None where that needs more than ``MAX_PIVOT`` of heel lift (or
    cannot be done at all).
    """
    target = toe + offset
    foot = toe - ankle
    lf = float(np.linalg.norm(foot))
    to_hip = hip - target
    d = float(np.linalg.norm(to_hip))
    if lf < 1e-9 or d < 1e-9 or d > limit + lf or d < abs(limit - lf):
        return None
    u = to_hip / d
    along = (lf * lf - limit * limit + d * d) / (2 * d)
    radius = np.sqrt(max(lf * lf - along * along, 0.0))
    centre = target + along * u
    side = ankle + offset - centre
    side -= np.dot(side, u) * u
    if np.linalg.norm(side) < 1e-9:
        return None
    new_ankle = centre + radius * side / np.linalg.norm(side)
    q = _arc(foot[None], (target - new_ankle)[None])[0]
    if 2 * np.arccos(min(1.0, abs(q[0]))) > MAX_PIVOT:
        return None
    return new_ankle - ankle, q


def _place(offset: np.ndarray, ankle: np.ndarray, toe: np.ndarray | None, hip: np.ndarray,
           limit: float):
    """Where the foot goes for a ground-plane ``offset`` (3,) of the point it stands on:
    ``(held offset, ankle offset, foot rotation)``. Moved whole while the ankle stays
    within ``limit`` of ``hip``; past that, pivoted about the toe (:func:`_pivot`); past
    that, the offset shortened to the most the leg and the foot's pivot allow."""
    def fits(o):
        if np.linalg.norm(ankle + o - hip) <= limit:
            return o, _IDENTITY
        return None if toe is None else _pivot(o, ankle, toe, hip, limit)

    got = fits(offset)
    if got is not None:
        return offset, *got
    lo, hi = 0.0, 1.0  # fits(0): the ankle itself is within the limit
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        if fits(mid * offset) is None:
            hi = mid
        else:
            lo = mid
    got = fits(lo * offset)
    return (lo * offset, *got) if got is not None else (0 * offset, 0 * offset, _IDENTITY)


def foot_corrections(motion: Motion, masks: dict, legs, kin: Kinematics | None = None,
                     ease: int = EASE_FRAMES) -> list[FootCorrection]:
    """The correction of each foot that holds its planted point still.

    Parameters
    ----------
    motion : Motion
    masks : {"L": (F,) bool, "R": (F,) bool}
        Frames each foot is planted.
    legs : Legs
    kin : Kinematics, optional
        ``motion``'s forward kinematics.
    ease : int
        Frames over which the hold takes effect at a contact's start.

    Returns
    -------
    list of FootCorrection
        One per leg. Inside a contact, step by step, the correction cancels the ground
        motion of the foot's slowest point (ankle or toe joint), moving the foot whole;
        where the leg cannot reach that far the heel lifts about the held toe (up to
        ``MAX_PIVOT``), and beyond that the foot slides as far as needed. In the swing
        after a contact the correction eases (smoothstep) to nothing by the next contact;
        after the last one it stays.
    """
    kin = forward_kinematics(motion) if kin is None else kin
    n = motion.n_frames
    pos = kin.positions
    out = []
    for leg in legs:
        mask = np.asarray(masks.get(leg.side, np.zeros(n, bool)), bool)
        if mask.shape != (n,):
            raise InputError(f"contact mask of foot {leg.side} must have {n} frames")
        points = [leg.foot] + ([leg.toe] if leg.toe is not None else [])
        ground = pos[:, points][:, :, _GROUND]                       # (F, P, 2)
        step = np.diff(ground, axis=0)                               # (F-1, P, 2)
        slowest = step[np.arange(n - 1), np.argmin(np.linalg.norm(step, axis=2), axis=1)]
        ankle, hip = pos[:, leg.foot], pos[:, leg.hip]
        toe = pos[:, leg.toe] if leg.toe is not None else None
        limit = np.maximum(np.linalg.norm(ankle - hip, axis=1),
                           REACH_FRACTION * _leg_reach(kin, leg))
        held = np.zeros((n, 3))      # the rigid move of the point the foot stands on
        offset = np.zeros((n, 3))    # the ankle's move
        rotation = np.tile(_IDENTITY, (n, 1))
        pinned = np.zeros(n, bool)
        runs = intervals(mask)
        for k, (s, e) in enumerate(runs):
            for f in range(s, e):
                w = min(1.0, (f - s + 1) / (ease + 1)) if ease > 0 else 1.0
                nxt = held[f].copy()
                nxt[_GROUND] -= w * slowest[f]
                held[f + 1], offset[f + 1], rotation[f + 1] = _place(
                    nxt, ankle[f + 1], None if toe is None else toe[f + 1], hip[f + 1],
                    float(limit[f + 1]))
                pinned[f + 1] = w == 1.0 and np.array_equal(held[f + 1], nxt)
            # the swing: ease out to nothing by the next contact, or hold after the last
            end = runs[k + 1][0] if k + 1 < len(runs) else None
            if end is None:
                offset[e + 1:] = offset[e]
                rotation[e + 1:] = rotation[e]
            elif end > e + 1:
                fade = 1.0 - _smoothstep((np.arange(e + 1, end) - e) / (end - e))
                offset[e + 1:end] = fade[:, None] * offset[e]
                rotation[e + 1:end] = slerp(np.broadcast_to(_IDENTITY, (len(fade), 4)),
                                            np.broadcast_to(rotation[e], (len(fade), 4)),
                                            fade)
        pivoted = np.abs(rotation[:, 0]) < 1.0
        free = ~pivoted  # a pivoted ankle is within reach by construction
        offset[free] = _within_reach(offset[free], ankle[free], hip[free], limit[free])
        out.append(FootCorrection(leg, offset, rotation, pinned & mask))
    return out


def _arc(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(N, 4) the smallest rotations taking directions ``u`` (N, 3) to ``v`` (N, 3)."""
    u = u / np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-12)
    v = v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)
    dot = np.einsum("ij,ij->i", u, v)
    q = np.concatenate([(1.0 + dot)[:, None], np.cross(u, v)], axis=1)
    opposite = dot < -1 + 1e-9
    if opposite.any():  # half a turn about any perpendicular axis
        axis = np.cross(u[opposite], [1.0, 0.0, 0.0])
        weak = np.linalg.norm(axis, axis=1) < 1e-6
        axis[weak] = np.cross(u[opposite][weak], [0.0, 1.0, 0.0])
        q[opposite] = np.concatenate([np.zeros((len(axis), 1)), axis], axis=1)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


@dataclass(frozen=True, eq=False)
class _LegRotations:
    hip: np.ndarray   # (N, 4) world rotations
    knee: np.ndarray  # (N, 4)
    solved: np.ndarray  # (N,) bool: frames that were not degenerate


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def knee_hinges(pos: np.ndarray, world: np.ndarray, leg: Leg) -> np.ndarray:
    """(F, 3) unit normal of each frame's knee plane (hip, knee, ankle), pointing along
    thigh × shin.

    Where the leg is nearly straight that plane is numerically undefined, so each frame's
    normal is mixed with the clip's mean normal in the thigh's own frame (a knee's hinge
    axis barely moves against the thigh): a bent leg keeps its own plane, a straight one
    the hinge it has in the rest of the clip.

    ``pos`` (F, J, 3) positions, ``world`` (F, J, 4) world rotations.
    """
    thigh = pos[:, leg.knee] - pos[:, leg.hip]
    shin = pos[:, leg.foot] - pos[:, leg.knee]
    raw = np.cross(thigh, shin)                                   # |t||s| sin(flex)
    scale = np.linalg.norm(thigh, axis=1) * np.linalg.norm(shin, axis=1)
    in_thigh = quat_rotate(quat_conj(world[:, leg.hip]), raw)
    mean = in_thigh.sum(axis=0)
    if np.linalg.norm(mean) < 1e-12:  # never bent: the thigh's side axis
        mean = np.array([1.0, 0.0, 0.0])
    mean_world = quat_rotate(world[:, leg.hip], np.broadcast_to(_unit(mean), raw.shape))
    return _unit(raw + np.sin(np.deg2rad(10.0)) * scale[:, None] * mean_world)


def _frame(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(N, 3, 3) orthonormal frames with columns x̂, ŷ (made ⟂ x̂) and x̂ × ŷ."""
    x = _unit(x)
    y = _unit(y - np.einsum("ij,ij->i", y, x)[:, None] * x)
    return np.stack([x, y, np.cross(x, y)], axis=2)


def _solve_legs(pos: np.ndarray, world: np.ndarray, hinge: np.ndarray, leg: Leg,
                target: np.ndarray) -> _LegRotations:
    """World rotations of thigh and shin that put the ankle at ``target`` (N, 3) with the
    knee in the plane through the hip and the target that is closest to its own bending
    plane (``hinge`` (N, 3): that plane's normal, :func:`knee_hinges`).

    ``pos`` (N, J, 3) positions and ``world`` (N, J, 4) rotations of the frames. The thigh
    turns as the frame (thigh, hinge) turns, so the knee's own rotation changes only by
    bending about its hinge.
    """
    h, k, a = pos[:, leg.hip], pos[:, leg.knee], pos[:, leg.foot]
    thigh, shin = k - h, a - k
    la = np.linalg.norm(thigh, axis=1)
    lb = np.linalg.norm(shin, axis=1)
    reach = target - h
    d_raw = np.linalg.norm(reach, axis=1)
    ok = (la > 1e-9) & (lb > 1e-9) & (d_raw > 1e-9)
    d = np.clip(d_raw, np.abs(la - lb) + 1e-6, la + lb - 1e-6)
    u = reach / np.maximum(d_raw, 1e-12)[:, None]
    n_new = hinge - np.einsum("ij,ij->i", hinge, u)[:, None] * u
    ok &= np.linalg.norm(n_new, axis=1) > 1e-6
    n_new = _unit(n_new)
    v = np.cross(u, n_new)  # towards the knee, in the plane
    cos_a = np.clip((la * la + d * d - lb * lb) / (2 * np.maximum(la * d, 1e-12)), -1, 1)
    knee_new = h + la[:, None] * (cos_a[:, None] * u
                                  + np.sqrt(1 - cos_a * cos_a)[:, None] * v)
    turn = _frame(knee_new - h, n_new) @ np.swapaxes(_frame(thigh, hinge), 1, 2)
    r1 = matrix_to_quat(turn)
    r2 = _arc(quat_rotate(r1, shin), h + d[:, None] * u - knee_new)
    hip_w = quat_mul(r1, world[:, leg.hip])
    knee_w = quat_mul(r2, quat_mul(r1, world[:, leg.knee]))
    ok &= np.isfinite(hip_w).all(axis=1) & np.isfinite(knee_w).all(axis=1)
    return _LegRotations(hip_w, knee_w, ok)


def lock_feet(motion: Motion, contacts: Contacts | dict, feet=None,
              ease: int = EASE_FRAMES) -> Motion:
    """``motion`` with each foot held still on the ground during its contacts.

    Parameters
    ----------
    motion : Motion
    contacts : Contacts or {"L": (F,) bool, "R": (F,) bool}
        Which frames each foot is planted (e.g. carried over from a blend's inputs).
    feet : (left, right) or "LEFT,RIGHT", optional
        Ankle joints, for rigs whose feet are not recognised by name.
    ease : int
        Frames over which a lock takes hold at the start of a contact.

    Returns
    -------
    Motion
        Same skeleton, root motion, position channels and bone lengths; hip, knee and foot
        rotations changed where a foot is corrected (:func:`foot_corrections`), the foot's
        world orientation kept except where its heel lifts about the toe (a knee with
        fewer than three rotation channels keeps only its own axes).

    Raises
    ------
    InputError
        Where the motion's poses are not finite (e.g. an overflowing channel value).
    """
    masks = {c.side: c.mask for c in contacts} if isinstance(contacts, Contacts) \
        else dict(contacts)
    sk = motion.skeleton
    legs = find_legs(sk, feet)
    kin = forward_kinematics(motion)
    if not np.isfinite(kin.positions).all():
        raise InputError("cannot lock the feet: the motion's joint positions are not finite "
                         "(a channel value overflows)")
    track = pose_track(motion)
    local = track.rotations.copy()
    world = matrix_to_quat(kin.rotations)
    for corr in foot_corrections(motion, masks, legs, kin, ease):
        leg = corr.leg
        frames = np.flatnonzero((np.linalg.norm(corr.offset, axis=1) > 0)
                                | (np.abs(corr.rotation[:, 0]) < 1.0))
        if not len(frames):
            continue
        hinge = knee_hinges(kin.positions, world, leg)[frames]
        target = kin.positions[frames, leg.foot] + corr.offset[frames]
        solved = _solve_legs(kin.positions[frames], world[frames], hinge, leg, target)
        f = frames[solved.solved]
        hip_w, knee_w = solved.hip[solved.solved], solved.knee[solved.solved]
        parent = sk.joints[leg.hip].parent
        parent_q = world[f, parent] if parent >= 0 else np.tile([1.0, 0, 0, 0], (len(f), 1))
        local[f, leg.hip] = quat_mul(quat_conj(parent_q), hip_w)
        local[f, leg.knee] = quat_mul(quat_conj(hip_w), knee_w)
        foot_w = quat_mul(corr.rotation[f], world[f, leg.foot])
        local[f, leg.foot] = quat_mul(quat_conj(knee_w), foot_w)
    rows = channels_from_pose(sk, local, track.root_position, motion.channels,
                              reference=motion.channels[0], carrier=track.carrier)
    return motion.with_channels(rows)
