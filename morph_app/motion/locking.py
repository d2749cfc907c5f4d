"""Foot locking: pin each planted foot, with two-bone IK of the leg and a pelvis drop.

What an animator's "foot lock" does after a blend: while a foot is in contact it stands
still on the ground — on its heel, then on its ball as it rolls (:func:`_pivot_goal`: one
anchor each, the median of where the blend put it, heights as blended) — the knee stays in
its own bending plane, the thigh and shin turn just enough (law of cosines), and the foot
keeps its world orientation. A planted leg is nearly straight, so where the pin needs a
longer leg the body comes down a little, smoothly (:func:`_pelvis_drop`); beyond that the
pin gives way only as far as the leg cannot reach. The lock eases in and out over a few
frames at each end of a contact so the leg does not pop.
"""

from __future__ import annotations

import numpy as np

from .contacts import Contacts, intervals
from .kinematics import forward_kinematics
from .pose import channels_from_pose, pose_track
from .rig import Leg, find_legs
from .rotations import matrix_to_quat, quat_conj, quat_mul, quat_rotate
from .skeleton import Motion

__all__ = ["lock_feet", "EASE_FRAMES"]

EASE_FRAMES = 3


def _arc(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(4,) the smallest rotation taking direction ``u`` to direction ``v``."""
    u = u / max(np.linalg.norm(u), 1e-12)
    v = v / max(np.linalg.norm(v), 1e-12)
    dot = float(np.dot(u, v))
    if dot < -1 + 1e-9:  # opposite: any perpendicular axis
        axis = np.cross(u, [1.0, 0.0, 0.0])
        if np.linalg.norm(axis) < 1e-6:
            axis = np.cross(u, [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        return np.array([0.0, *axis])
    q = np.array([1.0 + dot, *np.cross(u, v)])
    return q / np.linalg.norm(q)


def _solve_leg(pos, wq, leg: Leg, target):
    """New world rotations (hip, knee) putting the ankle at ``target``; None if degenerate."""
    h, k, a = pos[leg.hip], pos[leg.knee], pos[leg.foot]
    la, lb = np.linalg.norm(k - h), np.linalg.norm(a - k)
    reach = target - h
    d_raw = np.linalg.norm(reach)
    if la < 1e-9 or lb < 1e-9 or d_raw < 1e-9:
        return None
    d = np.clip(d_raw, abs(la - lb) + 1e-6, la + lb - 1e-6)
    u = reach / d_raw
    bend = (k - h) - np.dot(k - h, u) * u
    if np.linalg.norm(bend) < 1e-9:  # straight leg: bend towards where the knee points
        bend = np.cross(u, np.cross(quat_rotate(wq[leg.knee], [0.0, 0.0, 1.0]), u))
        if np.linalg.norm(bend) < 1e-9:
            return None
    v = bend / np.linalg.norm(bend)
    cos_a = np.clip((la * la + d * d - lb * lb) / (2 * la * d), -1.0, 1.0)
    knee_new = h + la * (cos_a * u + np.sqrt(1 - cos_a * cos_a) * v)
    r1 = _arc(k - h, knee_new - h)
    ankle_after = h + quat_rotate(r1, a - h)
    r2 = _arc(ankle_after - knee_new, h + d * u - knee_new)
    hip_w = quat_mul(r1, wq[leg.hip])
    knee_w = quat_mul(r2, quat_mul(r1, wq[leg.knee]))
    return hip_w, knee_w


def _pivot_goal(pos: np.ndarray, leg: Leg, s: int, e: int) -> np.ndarray:
    """(e − s + 1, 2) where the ankle should stand (ground x, z) in contact ``s .. e``.

    A planted foot rolls: it stands on the heel, then on the ball. Each of the two points
    (the ankle, and the toe joint where the rig has one) gets one anchor, its median
    ground position over the frames it is the lower point (the blend carries the body on,
    so a contact's first position is often out of reach at its end); in each frame the
    ankle goes where it keeps the lower point on its anchor, the foot's own vector kept,
    blended smoothly between the two by their height difference.
    """
    ankle = pos[s:e + 1, leg.foot]
    anchor_ankle = np.median(ankle[:, [0, 2]], axis=0)
    if leg.toe is None:
        return np.broadcast_to(anchor_ankle, (len(ankle), 2))
    toe = pos[s:e + 1, leg.toe]
    foot_len = max(float(np.median(np.linalg.norm(toe - ankle, axis=1))), 1e-9)
    # weight of the toe as the pivot: 0 while the heel is down (the ankle at its lowest
    # over the toe in this contact), 1 once it has risen a third of the foot's length
    # more (heel off), smooth in between
    rise = ankle[:, 1] - toe[:, 1]
    lift = np.clip((rise - rise.min()) / (foot_len / 3.0), 0.0, 1.0)
    w_toe = lift * lift * (3 - 2 * lift)
    on_heel, on_toe = w_toe < 0.5, w_toe >= 0.5
    if on_heel.any():
        anchor_ankle = np.median(ankle[on_heel][:, [0, 2]], axis=0)
    anchor_toe = np.median(toe[on_toe][:, [0, 2]], axis=0) if on_toe.any() \
        else np.median(toe[:, [0, 2]], axis=0)
    via_toe = anchor_toe - (toe - ankle)[:, [0, 2]]
    return (1 - w_toe)[:, None] * anchor_ankle + w_toe[:, None] * via_toe


MAX_DROP = 0.06       # the body comes down at most this share of the leg's length
REACH_MARGIN = 0.995  # a leg locked no straighter than this share of its length


def _leg_reach(pos: np.ndarray, leg: Leg) -> float:
    """Thigh plus shin length (from the first frame's joint positions)."""
    return float(np.linalg.norm(pos[0, leg.knee] - pos[0, leg.hip])
                 + np.linalg.norm(pos[0, leg.foot] - pos[0, leg.knee]))


def _reachable_weight(cur: np.ndarray, anchor: np.ndarray, hip: np.ndarray, reach: float,
                      w: float) -> float:
    """The largest weight ≤ ``w`` of the pin towards ``anchor`` (ground x, z) that the leg
    can reach from ``hip``: the ankle target ``cur + λ (anchor − cur)`` (horizontally)
    within ``REACH_MARGIN`` of the leg's length. Continuous in the frame, so a pin that
    gives way does so smoothly."""
    limit = REACH_MARGIN * reach
    base = cur - hip
    delta = np.array([anchor[0] - cur[0], 0.0, anchor[1] - cur[2]])

    def dist(lam):
        return float(np.linalg.norm(base + lam * delta))

    if dist(w) <= limit:
        return w
    if dist(0.0) > limit:
        return 0.0
    # |base + λ delta|² = limit² : the root of the quadratic between 0 and w
    a = float(delta @ delta)
    b = 2.0 * float(base @ delta)
    c = float(base @ base) - limit * limit
    disc = max(b * b - 4 * a * c, 0.0)
    lam = (-b + np.sqrt(disc)) / (2 * a) if a > 0 else 0.0
    return float(np.clip(lam, 0.0, w))


def _targets(pos: np.ndarray, legs, masks: dict, ease: int) -> dict:
    """Per leg, ``(frames, weights, goals)``: the contact frames, the pin's ease-in/out
    weight and the ankle's ground goal (x, z) in each (:func:`_pivot_goal`)."""
    out = {}
    for leg in legs:
        mask = np.asarray(masks.get(leg.side, np.zeros(len(pos), bool)), bool)
        frames, weights, goals = [], [], []
        for s, e in intervals(mask):
            goal = _pivot_goal(pos, leg, s, e)
            for f in range(s, e + 1):
                frames.append(f)
                weights.append(min(1.0, (f - s + 1) / (ease + 1), (e - f + 1) / (ease + 1))
                               if ease > 0 else 1.0)
                goals.append(goal[f - s])
        out[leg.side] = (np.asarray(frames, int), np.asarray(weights, float),
                         np.asarray(goals, float).reshape(-1, 2))
    return out


def _pelvis_drop(pos: np.ndarray, legs, targets: dict, ease: int) -> np.ndarray:
    """(F,) how far to lower the body so every pinned ankle is within reach, smooth.

    A planted leg is nearly straight; pinning its foot where the blend's body has moved
    on needs a longer leg, so the pelvis comes down (as an animator's foot-lock rig does)
    by the least amount that lets the leg reach (at most ``MAX_DROP`` of the leg: beyond,
    the pin gives way instead), spread over the neighbouring frames
    (a running maximum, then a moving average) so the body does not bob.
    """
    n = len(pos)
    need = np.zeros(n)
    cap = MAX_DROP * min(_leg_reach(pos, leg) for leg in legs)
    for leg in legs:
        frames, weights, goals = targets[leg.side]
        limit = REACH_MARGIN * _leg_reach(pos, leg)
        for f, w, g in zip(frames, weights, goals, strict=True):
            hip, cur = pos[f, leg.hip], pos[f, leg.foot]
            t = (1 - w) * cur[[0, 2]] + w * g
            dxz = float(np.hypot(t[0] - hip[0], t[1] - hip[2]))
            if dxz < limit:
                need[f] = max(need[f], min(cap, (hip[1] - cur[1])
                                           - np.sqrt(limit ** 2 - dxz ** 2)))
    k = max(ease, 1)
    grown = np.array([need[max(0, f - k):f + k + 1].max() for f in range(n)])
    kernel = np.ones(2 * k + 1) / (2 * k + 1)
    padded = np.pad(grown, k, mode="edge")
    return np.maximum(np.convolve(padded, kernel, mode="valid"), 0.0)


def lock_feet(motion: Motion, contacts: Contacts | dict, feet=None,
              ease: int = EASE_FRAMES) -> Motion:
    """``motion`` with each foot pinned during its contacts.

    Parameters
    ----------
    motion : Motion
    contacts : Contacts or {"L": mask, "R": mask}
        Which frames each foot is planted (e.g. carried over from a blend's inputs).
    feet : (left, right) or "LEFT,RIGHT", optional
        Ankle joints, for rigs whose feet are not recognised by name.
    ease : int
        Frames over which a lock fades in and out at the ends of a contact.

    Returns
    -------
    Motion
        Same skeleton; the body's carrier lowered where a pinned leg could not reach
        (smoothly, :func:`_pelvis_drop`), hip, knee and foot rotations changed while
        planted (a knee with fewer than three rotation channels keeps only its own
        axes); the feet's heights are the blend's. Where a leg still cannot reach, the
        pin gives way only as far as needed.
    """
    masks = {c.side: c.mask for c in contacts} if isinstance(contacts, Contacts) \
        else dict(contacts)
    sk = motion.skeleton
    legs = find_legs(sk, feet)
    kin0 = forward_kinematics(motion)
    targets = _targets(kin0.positions, legs, masks, ease)
    drop = _pelvis_drop(kin0.positions, legs, targets, ease)
    track = pose_track(motion)
    root = track.root_position.copy()
    root[:, 1] -= drop
    lowered = motion.with_channels(channels_from_pose(
        sk, track.rotations, root, motion.channels, reference=motion.channels[0],
        carrier=track.carrier))
    kin = forward_kinematics(lowered)
    local = track.rotations.copy()
    world = matrix_to_quat(kin.rotations)
    for leg in legs:
        reach = _leg_reach(kin.positions, leg)
        parent = sk.joints[leg.hip].parent
        frames, weights, goals = targets[leg.side]
        pin = {int(f): (w, g) for f, w, g in zip(frames, weights, goals, strict=True)}
        # every frame the body was lowered in, or a pin holds: a free foot is put back
        # where the blend had it (the leg bends more), so lowering never moves a foot
        for f in np.flatnonzero((drop > 1e-9) | np.isin(np.arange(len(drop)), frames)):
            orig = kin0.positions[f, leg.foot]  # the blend's ankle: on its floor
            w, goal = pin.get(int(f), (0.0, orig[[0, 2]]))
            w = _reachable_weight(orig, goal, kin.positions[f, leg.hip], reach, w)
            target = orig.copy()
            target[[0, 2]] = (1 - w) * orig[[0, 2]] + w * goal
            parent_q = world[f, parent] if parent >= 0 else np.array([1.0, 0, 0, 0])
            solved = _solve_leg(kin.positions[f], world[f], leg, target)
            if solved is None:
                continue
            hip_w, knee_w = solved
            local[f, leg.hip] = quat_mul(quat_conj(parent_q), hip_w)
            local[f, leg.knee] = quat_mul(quat_conj(hip_w), knee_w)
            local[f, leg.foot] = quat_mul(quat_conj(knee_w), world[f, leg.foot])
    rows = channels_from_pose(sk, local, root, motion.channels,
                              reference=motion.channels[0], carrier=track.carrier)
    return motion.with_channels(rows)
