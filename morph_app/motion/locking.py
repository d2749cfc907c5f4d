"""Foot locking: pin each planted foot where it landed, with two-bone IK of the leg.

What an animator's "foot lock" does after a blend: while a foot is in contact its ankle
keeps the ground position it had when the contact began (height as blended), the knee
stays in its own bending plane, the thigh and shin turn just enough (law of cosines), and
the foot keeps its world orientation. The lock eases in and out over a few frames at each
end of a contact so the leg does not pop. A lock ends early where the leg can no longer
reach the planted position (the blended body has moved on, as when a walk's stance is
carried into a run's stride): holding it there would stretch the leg straight and snap
it back at the release.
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


def _reachable_end(pos: np.ndarray, leg: Leg, s: int, e: int) -> int:
    """The last frame of contact ``s .. e`` before the ankle's planted ground position
    (at its blended height) is out of the leg's reach; ``s − 1`` if it never is in reach.

    ``pos`` is (F, J, 3) joint positions.
    """
    anchor = pos[s, leg.foot, [0, 2]]
    reach = np.linalg.norm(pos[s, leg.knee] - pos[s, leg.hip]) \
        + np.linalg.norm(pos[s, leg.foot] - pos[s, leg.knee])
    target = pos[s:e + 1, leg.foot].copy()
    target[:, [0, 2]] = anchor
    out = np.linalg.norm(target - pos[s:e + 1, leg.hip], axis=1) > reach
    return s + int(np.argmax(out)) - 1 if out.any() else e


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
        Same skeleton and root motion; hip, knee and foot rotations changed while planted
        (a knee with fewer than three rotation channels keeps only its own axes). A lock
        ends (eased out) before the frame where the leg could not reach its anchor.
    """
    masks = {c.side: c.mask for c in contacts} if isinstance(contacts, Contacts) \
        else dict(contacts)
    sk = motion.skeleton
    legs = find_legs(sk, feet)
    kin = forward_kinematics(motion)
    track = pose_track(motion)
    local = track.rotations.copy()
    world = matrix_to_quat(kin.rotations)
    for leg in legs:
        mask = np.asarray(masks.get(leg.side, np.zeros(motion.n_frames, bool)), bool)
        for s, e in intervals(mask):
            e = _reachable_end(kin.positions, leg, s, e)
            anchor = kin.positions[s, leg.foot, [0, 2]]
            for f in range(s, e + 1):
                w = min(1.0, (f - s + 1) / (ease + 1), (e - f + 1) / (ease + 1)) \
                    if ease > 0 else 1.0
                cur = kin.positions[f, leg.foot]
                target = cur.copy()
                target[[0, 2]] = (1 - w) * cur[[0, 2]] + w * anchor
                parent = sk.joints[leg.hip].parent
                parent_q = world[f, parent] if parent >= 0 else np.array([1.0, 0, 0, 0])
                solved = _solve_leg(kin.positions[f], world[f], leg, target)
                if solved is None:
                    continue
                hip_w, knee_w = solved
                local[f, leg.hip] = quat_mul(quat_conj(parent_q), hip_w)
                local[f, leg.knee] = quat_mul(quat_conj(hip_w), knee_w)
                local[f, leg.foot] = quat_mul(quat_conj(knee_w), world[f, leg.foot])
    rows = channels_from_pose(sk, local, track.root_position, motion.channels,
                              reference=motion.channels[0], carrier=track.carrier)
    return motion.with_channels(rows)
