"""A motion as rotations: per-joint unit quaternions, the root's heading, and root motion.

This is what matching and blending work on (never Euler components): every joint's local
rotation (the root's included) as a hemisphere-continuous quaternion track, and the root
split as an animator does in MotionBuilder or Blender — *heading* (rotation about the up
axis, unwrapped, in radians), *tilt* (the rest of the root rotation) and *root position*.
"""

from __future__ import annotations

from dataclasses import dataclass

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
from .skeleton import Motion, Skeleton

__all__ = ["PoseTrack", "pose_track", "channels_from_pose", "sample_quats", "sample_rows",
           "root_rotation", "align_to", "retime", "UP"]

UP = 1  # BVH convention: Y is up, so the ground plane is X–Z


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
        Root heading in radians about the up axis, unwrapped (no ±2π jumps).
    tilt : (F, 4) array
        Root rotation with the heading taken out: ``root = yaw(heading) · tilt``.
    root_position : (F, 3) array
        World position of the root joint (its OFFSET plus its position channels).
    channels : (F, C) array
        The motion's channel rows (for position channels below the root).
    """

    skeleton: Skeleton
    frame_time: float
    rotations: np.ndarray
    heading: np.ndarray
    tilt: np.ndarray
    root_position: np.ndarray
    channels: np.ndarray

    @property
    def n_frames(self) -> int:
        return len(self.rotations)

    def matching_features(self) -> np.ndarray:
        """(F, 4J) the curve that time alignment matches: the root's tilt (heading left
        out, so clips facing different ways still match) and every other joint's rotation,
        as quaternion components."""
        q = self.rotations.copy()
        q[:, 0] = self.tilt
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


def pose_track(motion: Motion) -> PoseTrack:
    """The :class:`PoseTrack` of ``motion`` (Euler channels → quaternions, root split)."""
    sk = motion.skeleton
    ch = motion.channels
    n, n_j = motion.n_frames, len(sk.joints)
    rot = np.empty((n, n_j, 4))
    for k in range(n_j):
        cols, order, _ = _joint_columns(sk, k)
        rot[:, k] = euler_to_quat(order, ch[:, cols]) if order else np.array([1.0, 0, 0, 0])
    rot = hemisphere_continuous(rot, axis=0)
    root_pos = np.broadcast_to(sk.joints[0].offset, (n, 3)).copy()
    for c, axis in _joint_columns(sk, 0)[2]:
        root_pos[:, axis] += ch[:, c]
    heading = _heading(rot[:, 0])
    tilt = hemisphere_continuous(quat_mul(quat_conj(yaw_quat(heading, UP)), rot[:, 0]))
    return PoseTrack(sk, motion.frame_time, rot, heading, tilt, root_pos, ch.copy())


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
                       positions: np.ndarray, reference: np.ndarray | None = None
                       ) -> np.ndarray:
    """BVH channel rows from local rotations, in each joint's own channel order.

    Parameters
    ----------
    skeleton : Skeleton
    rotations : (F, J, 4) array
        Local joint rotations (root: full rotation).
    root_position : (F, 3) array
        World position of the root; its position channels get ``root_position − OFFSET``.
    positions : (F, C) array
        Channel rows supplying the position channels of joints below the root.
    reference : (C,) array, optional
        A channel row whose angles the first frame's Euler solution should be nearest to
        (the input clip's first frame), so a blend at t = 0 writes the input's angles.

    Returns
    -------
    (F, C) array
        Angles continuous over time (nearest Euler solution frame to frame).
    """
    sk = skeleton
    n = len(rotations)
    if rotations.shape[1:] != (len(sk.joints), 4):
        raise InputError(f"rotations must be (frames, {len(sk.joints)}, 4)")
    rows = np.array(positions, dtype=float, copy=True).reshape(n, sk.n_channels)
    for k in range(len(sk.joints)):
        cols, order, pos = _joint_columns(sk, k)
        if order:
            ref = None if reference is None else np.asarray(reference)[cols]
            rows[:, cols] = quat_to_euler(rotations[:, k], order, ref)
        if k == 0:
            for c, axis in pos:
                rows[:, c] = root_position[:, axis] - sk.joints[0].offset[axis]
    return rows


def root_rotation(heading: np.ndarray, tilt: np.ndarray) -> np.ndarray:
    """(F, 4) the root rotation ``yaw(heading) · tilt``."""
    return quat_mul(yaw_quat(heading, UP), tilt)


def align_to(q: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """``q`` (F, J, 4) with each joint's track negated where needed so that on average it
    lies in the hemisphere of ``ref`` (F', J, 4): B's tracks put on A's side before they
    are matched (continuity within each track is kept)."""
    qa = np.asarray(ref, float).mean(axis=0)
    qb = np.asarray(q, float).mean(axis=0)
    sign = np.where(np.sum(qa * qb, axis=-1) < 0, -1.0, 1.0)
    return np.asarray(q, float) * sign[None, :, None]


def retime(motion: Motion, params: np.ndarray, frame_time: float | None = None) -> Motion:
    """``motion`` shown at reference parameters ``params`` (time / duration, one per output
    frame): the same poses on a new timing, rotations slerped between frames."""
    tr = pose_track(motion)
    x = np.clip(np.asarray(params, float), 0.0, 1.0) * (motion.n_frames - 1)
    rows = channels_from_pose(motion.skeleton, sample_quats(tr.rotations, x),
                              sample_rows(tr.root_position, x), sample_rows(motion.channels, x),
                              reference=motion.channels[0])
    return Motion(motion.skeleton, rows, frame_time or motion.frame_time)
