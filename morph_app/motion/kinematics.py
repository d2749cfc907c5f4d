"""Forward kinematics: channel rows to joint positions, honouring each joint's Euler order."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .skeleton import Motion, PositionChannels, Skeleton

__all__ = ["Kinematics", "forward_kinematics", "axis_rotation", "euler_matrices"]


@dataclass(frozen=True, eq=False)
class Kinematics:
    """World-space pose of every joint in every frame.

    Attributes
    ----------
    positions : (F, J, 3) array
        Joint positions.
    rotations : (F, J, 3, 3) array
        Joint orientations (columns: the joint's local axes in world coordinates).
    end_sites : (F, J, 3) array
        Position of each joint's End Site, NaN for joints without one.
    """

    positions: np.ndarray
    rotations: np.ndarray
    end_sites: np.ndarray


def axis_rotation(axis: str, angle: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices about ``axis`` ("X", "Y" or "Z") by ``angle`` radians."""
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(c), np.zeros_like(c)
    if axis == "X":
        rows = [[one, zero, zero], [zero, c, -s], [zero, s, c]]
    elif axis == "Y":
        rows = [[c, zero, s], [zero, one, zero], [-s, zero, c]]
    else:
        rows = [[c, -s, zero], [s, c, zero], [zero, zero, one]]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def euler_matrices(order: str, angles_deg: np.ndarray) -> np.ndarray:
    """Rotation matrices for Euler angles in BVH channel order.

    Parameters
    ----------
    order : str
        Axes in channel order, e.g. ``"ZYX"`` for ``Zrotation Yrotation Xrotation``.
    angles_deg : (F, len(order)) array
        Angles in degrees, one column per axis in ``order``.

    Returns
    -------
    (F, 3, 3) array
        ``R = R_order[0] @ R_order[1] @ ...``: BVH composes rotations in the order the
        channels are listed (the first listed is the outermost).
    """
    n = len(angles_deg)
    out = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    rad = np.deg2rad(angles_deg)
    for k, axis in enumerate(order):
        out = out @ axis_rotation(axis, rad[:, k])
    return out


def forward_kinematics(motion: Motion | Skeleton, channels: np.ndarray | None = None
                       ) -> Kinematics:
    """Joint positions of every frame.

    Parameters
    ----------
    motion : Motion or Skeleton
        A motion, or a skeleton together with ``channels``.
    channels : (F, C) array, optional
        Channel rows (degrees) when ``motion`` is a Skeleton.

    Returns
    -------
    Kinematics

    Notes
    -----
    A joint's local transform translates and then rotates by its rotation channels composed
    in listed order; a child sits at ``p_parent + R_parent @ translation``. The translation
    is the OFFSET plus the root's position channels; below the root, position channels are
    the local translation itself (each present axis replaces the OFFSET's), or are added to
    the OFFSET when the skeleton says so (:class:`.skeleton.PositionChannels`).
    """
    if isinstance(motion, Motion):
        sk, ch = motion.skeleton, motion.channels
    else:
        sk, ch = motion, np.asarray(channels, dtype=float)
    n = len(ch)
    n_j = len(sk.joints)
    pos = np.zeros((n, n_j, 3))
    rot = np.zeros((n, n_j, 3, 3))
    ends = np.full((n, n_j, 3), np.nan)
    replace = sk.position_channels is PositionChannels.TRANSLATION
    for k, j in enumerate(sk.joints):
        start = sk.channel_start[k]
        cols = ch[:, start:start + len(j.channels)]
        trans = np.broadcast_to(j.offset, (n, 3)).copy()
        rot_cols, order = [], ""
        for c_idx, name in enumerate(j.channels):
            if name.endswith("position"):
                axis = "XYZ".index(name[0])
                if replace and j.parent >= 0:
                    trans[:, axis] = cols[:, c_idx]
                else:
                    trans[:, axis] += cols[:, c_idx]
            else:
                rot_cols.append(c_idx)
                order += name[0]
        local = euler_matrices(order, cols[:, rot_cols])
        if j.parent < 0:
            pos[:, k] = trans
            rot[:, k] = local
        else:
            pr = rot[:, j.parent]
            pos[:, k] = pos[:, j.parent] + np.einsum("fab,fb->fa", pr, trans)
            rot[:, k] = pr @ local
        if j.end_site is not None:
            ends[:, k] = pos[:, k] + rot[:, k] @ j.end_site
    return Kinematics(pos, rot, ends)
