"""A motion as rotations: per-joint unit quaternions, the body's heading, and root motion.

This is what matching and blending work on (never Euler components): every joint's local
rotation (the root's included) as a hemisphere-continuous quaternion track, and the
body's *carrier* — the root, or the hips below a static reference root
(:func:`.rig.find_carrier`) — split as an animator does in MotionBuilder or Blender:
*heading* (rotation about the up axis, unwrapped, in radians), *tilt* (the rest of its
world rotation) and *root position* (its world position).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.errors import InputError
from .rotations import (
    euler_to_quat,
    hemisphere_continuous,
    quat_conj,
    quat_mul,
    quat_rotate,
    quat_to_euler,
    slerp,
    yaw_quat,
)
from .skeleton import Motion, PositionChannels, Skeleton

__all__ = ["PoseTrack", "Carrier", "pose_track", "channels_from_pose", "sample_quats",
           "sample_rows", "root_rotation", "align_to", "retime", "UP"]

UP = 1  # BVH convention: Y is up, so the ground plane is X–Z


@dataclass(frozen=True, eq=False)
class Carrier:
    """The joint that moves the body, and the static frame it moves in.

    Attributes
    ----------
    joint : int
        Its index (0: the root).
    parent_rotation : (4,) array
        World rotation of its parent (identity for the root); the joints above a carrier
        do not move, so this is one rotation for the whole clip.
    parent_position : (3,) array
        World position of its parent (zero for the root).
    """

    joint: int = 0
    parent_rotation: np.ndarray = field(default_factory=lambda: np.array([1.0, 0, 0, 0]))
    parent_position: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def world_rotation(self, local: np.ndarray) -> np.ndarray:
        """(F, 4) the carrier's world rotation from its local rotation (F, 4)."""
        return quat_mul(np.broadcast_to(self.parent_rotation, local.shape), local)

    def local_rotation(self, world: np.ndarray) -> np.ndarray:
        """(F, 4) the carrier's local rotation from its world rotation (F, 4)."""
        return quat_mul(np.broadcast_to(quat_conj(self.parent_rotation), world.shape), world)

    def world_position(self, local: np.ndarray) -> np.ndarray:
        """(F, 3) world positions of points (F, 3) given in the parent's frame."""
        return self.parent_position + quat_rotate(
            np.broadcast_to(self.parent_rotation, (len(local), 4)), local)

    def local_position(self, world: np.ndarray) -> np.ndarray:
        """(F, 3) points (F, 3) in world space, in the parent's frame."""
        return quat_rotate(np.broadcast_to(quat_conj(self.parent_rotation), (len(world), 4)),
                           np.asarray(world, float) - self.parent_position)


@dataclass(frozen=True, eq=False)
class PoseTrack:
    """The rotations and root motion of a motion.

    Attributes
    ----------
    skeleton : Skeleton
    frame_time : float
    rotations : (F, J, 4) array
        Local rotation of every joint (root: its full rotation), continuous in time.
    heading : (F,) array
        The carrier's heading in radians about the up axis, unwrapped (no ±2π jumps).
    tilt : (F, 4) array
        The carrier's world rotation with the heading taken out:
        ``world = yaw(heading) · tilt``.
    root_position : (F, 3) array
        World position of the carrier (the root: its OFFSET plus its position channels).
    channels : (F, C) array
        The motion's channel rows (for position channels of the other joints).
    carrier : Carrier
        Which joint carries the body (:func:`.rig.find_carrier`).
    """

    skeleton: Skeleton
    frame_time: float
    rotations: np.ndarray
    heading: np.ndarray
    tilt: np.ndarray
    root_position: np.ndarray
    channels: np.ndarray
    carrier: Carrier = field(default_factory=Carrier)

    @property
    def n_frames(self) -> int:
        return len(self.rotations)

    def with_tilt(self) -> np.ndarray:
        """(F, J, 4) local rotations with the carrier's replaced by its tilt."""
        q = self.rotations.copy()
        q[:, self.carrier.joint] = self.tilt
        return q

    def matching_features(self) -> np.ndarray:
        """(F, 4J) the curve that time alignment matches: the carrier's tilt (heading left
        out, so clips facing different ways still match) and every other joint's rotation,
        as quaternion components."""
        q = self.with_tilt()
        return q.reshape(len(q), -1)


def _joint_columns(sk: Skeleton, k: int) -> tuple[list[int], str, list[tuple[int, int]]]:
    """Rotation columns and order, and ``(column, axis)`` position columns of joint ``k``."""
    start = sk.channel_start[k]
    rot, order, pos = [], "", []
    for c, name in enumerate(sk.joints[k].channels):
        if name.endswith("rotation"):
            rot.append(start + c)
            order += name[0]
        else:
            pos.append((start + c, "XYZ".index(name[0])))
    return rot, order, pos


def _heading(q_root: np.ndarray) -> np.ndarray:
    """Unwrapped heading of root rotations: of the root's forward (+Z) axis, or of its
    lateral (+X) axis turned by 90° when forward points mostly up or down in this rig."""
    f = quat_rotate(q_root, np.array([0.0, 0.0, 1.0]))
    if float(np.mean(np.hypot(f[:, 0], f[:, 2]))) >= 0.5:
        return np.unwrap(np.arctan2(f[:, 0], f[:, 2]))
    x = quat_rotate(q_root, np.array([1.0, 0.0, 0.0]))
    return np.unwrap(np.arctan2(x[:, 0], x[:, 2]) - np.pi / 2)


def _adds_offset(sk: Skeleton, k: int) -> bool:
    """Whether joint ``k``'s position channels are added to its OFFSET (else replace it)."""
    return k == 0 or sk.position_channels is PositionChannels.ADDED


def _local_translation(sk: Skeleton, k: int, ch: np.ndarray) -> np.ndarray:
    """(F, 3) joint ``k``'s translation in its parent's frame (as forward kinematics)."""
    out = np.broadcast_to(sk.joints[k].offset, (len(ch), 3)).copy()
    for c, axis in _joint_columns(sk, k)[2]:
        out[:, axis] = out[:, axis] + ch[:, c] if _adds_offset(sk, k) else ch[:, c]
    return out


def _carrier_frame(motion: Motion, joint: int) -> Carrier:
    """The static world frame of ``joint``'s parent, from the clip's first frame."""
    if joint == 0:
        return Carrier()
    from .kinematics import forward_kinematics
    from .rotations import matrix_to_quat

    parent = motion.skeleton.joints[joint].parent
    kin = forward_kinematics(motion.skeleton, motion.channels[:1])
    return Carrier(joint, matrix_to_quat(kin.rotations[0, parent]), kin.positions[0, parent])


def pose_track(motion: Motion, carrier: int | None = None) -> PoseTrack:
    """The :class:`PoseTrack` of ``motion`` (Euler channels → quaternions, carrier split).

    Parameters
    ----------
    motion : Motion
    carrier : int, optional
        The joint that carries the body; found by :func:`.rig.find_carrier` by default
        (two clips that are blended share one, :func:`.rig.common_carrier`).
    """
    from .rig import find_carrier

    sk = motion.skeleton
    ch = motion.channels
    n, n_j = motion.n_frames, len(sk.joints)
    rot = np.empty((n, n_j, 4))
    for k in range(n_j):
        cols, order, _ = _joint_columns(sk, k)
        rot[:, k] = euler_to_quat(order, ch[:, cols]) if order else np.array([1.0, 0, 0, 0])
    rot = hemisphere_continuous(rot, axis=0)
    frame = _carrier_frame(motion, find_carrier(motion) if carrier is None else int(carrier))
    c = frame.joint
    root_pos = frame.world_position(_local_translation(sk, c, ch))
    world = frame.world_rotation(rot[:, c])
    heading = _heading(world)
    tilt = hemisphere_continuous(quat_mul(quat_conj(yaw_quat(heading, UP)), world))
    return PoseTrack(sk, motion.frame_time, rot, heading, tilt, root_pos, ch.copy(), frame)


@dataclass(frozen=True)
class _Between:
    """Fractional frame indices as the frames either side and the weight of the later one."""

    i0: np.ndarray  # (K,) int
    i1: np.ndarray  # (K,) int
    w: np.ndarray   # (K,) in [0, 1]


def _between(n: int, x, cyclic: bool) -> _Between:
    """Where fractional indices ``x`` fall among ``n`` frames (cyclic: frame n is frame 0)."""
    x = np.asarray(x, float)
    if cyclic:
        x = np.mod(x, n)
        i0 = np.floor(x).astype(int) % n
        return _Between(i0, (i0 + 1) % n, x - np.floor(x))
    x = np.clip(x, 0.0, n - 1)
    i0 = np.minimum(np.floor(x).astype(int), max(n - 2, 0))
    return _Between(i0, np.minimum(i0 + 1, n - 1), x - i0)


def sample_rows(values: np.ndarray, x: np.ndarray, cyclic: bool = False) -> np.ndarray:
    """Rows of ``values`` (F, ...) at fractional frame indices ``x`` (linear between frames).

    With ``cyclic``, frame ``F`` is frame 0 again (a loop without its closing duplicate).
    """
    at = _between(len(values), x, cyclic)
    w = at.w.reshape((-1,) + (1,) * (values.ndim - 1))
    return (1 - w) * values[at.i0] + w * values[at.i1]


def sample_quats(q: np.ndarray, x: np.ndarray, cyclic: bool = False) -> np.ndarray:
    """Quaternions (F, ..., 4) at fractional frame indices ``x``: slerp between frames."""
    at = _between(len(q), x, cyclic)
    return slerp(q[at.i0], q[at.i1], at.w.reshape((-1,) + (1,) * (q.ndim - 2)))


def channels_from_pose(skeleton: Skeleton, rotations: np.ndarray, root_position: np.ndarray,
                       positions: np.ndarray, reference: np.ndarray | None = None,
                       carrier: Carrier | None = None) -> np.ndarray:
    """BVH channel rows from local rotations, in each joint's own channel order.

    Parameters
    ----------
    skeleton : Skeleton
    rotations : (F, J, 4) array
        Local joint rotations (root: full rotation).
    root_position : (F, 3) array
        World position of the carrier; its position channels get its translation in its
        parent's frame (less the OFFSET for the root, or where channels add to it).
    positions : (F, C) array
        Channel rows supplying the position channels of the other joints.
    reference : (C,) array, optional
        A channel row whose angles the first frame's Euler solution should be nearest to
        (the input clip's first frame), so a blend at t = 0 writes the input's angles.
    carrier : Carrier, optional
        The joint ``root_position`` belongs to (default: the root).

    Returns
    -------
    (F, C) array
        Angles continuous over time (nearest Euler solution frame to frame).
    """
    sk = skeleton
    n = len(rotations)
    if rotations.shape[1:] != (len(sk.joints), 4):
        raise InputError(f"rotations must be (frames, {len(sk.joints)}, 4)")
    carrier = Carrier() if carrier is None else carrier
    rows = np.array(positions, dtype=float, copy=True).reshape(n, sk.n_channels)
    local_root = carrier.local_position(root_position)
    for k in range(len(sk.joints)):
        cols, order, pos = _joint_columns(sk, k)
        if order:
            ref = None if reference is None else np.asarray(reference)[cols]
            rows[:, cols] = quat_to_euler(rotations[:, k], order, ref)
        if k == carrier.joint:
            offset = sk.joints[k].offset if _adds_offset(sk, k) else np.zeros(3)
            for c, axis in pos:
                rows[:, c] = local_root[:, axis] - offset[axis]
    return rows


def root_rotation(heading: np.ndarray, tilt: np.ndarray) -> np.ndarray:
    """(F, 4) the root rotation ``yaw(heading) · tilt``."""
    return quat_mul(yaw_quat(heading, UP), tilt)


def align_to(q: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """``q`` (F, J, 4) with each joint's track negated where needed so that it lies in the
    hemisphere of ``ref`` (F', J, 4): B's tracks put on A's side before they are matched.

    The side is read frame by frame, not from mean quaternions (which vanish on a joint
    that turns a full circle): each frame of ``q`` is compared with the frame of ``ref`` at
    the same fraction of the clip, and the sign that agrees over most of the clip wins.
    Continuity within each track is kept (one sign per joint)."""
    q = np.asarray(q, float)
    ref = np.asarray(ref, float)
    idx = np.round(np.linspace(0.0, len(ref) - 1, len(q))).astype(int)
    agree = np.sum(np.sum(ref[idx] * q, axis=-1), axis=0)  # (J,)
    sign = np.where(agree < 0, -1.0, 1.0)
    return q * sign[None, :, None]


def retime(motion: Motion, params: np.ndarray, frame_time: float | None = None) -> Motion:
    """``motion`` shown at reference parameters ``params`` (time / duration, one per output
    frame): the same poses on a new timing, rotations slerped between frames."""
    tr = pose_track(motion)
    x = np.clip(np.asarray(params, float), 0.0, 1.0) * (motion.n_frames - 1)
    rows = channels_from_pose(motion.skeleton, sample_quats(tr.rotations, x),
                              sample_rows(tr.root_position, x), sample_rows(motion.channels, x),
                              reference=motion.channels[0], carrier=tr.carrier)
    return Motion(motion.skeleton, rows, frame_time or motion.frame_time)
