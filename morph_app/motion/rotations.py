"""Rotations as rotations: unit quaternions, Euler angles in any BVH order, slerp.

Quaternions are ``(w, x, y, z)`` arrays (scalar first), rotation matrices act on column
vectors, and Euler angles follow the BVH convention of :mod:`.kinematics`: channels listed
``A B C`` compose as ``R = R_A(a) R_B(b) R_C(c)``.

pybvh 0.9 has the same building blocks (Shepperd's matrix → quaternion, a hemisphere
"unwrap", slerp); we keep ours because pybvh requires matplotlib at install time and its
Euler extraction returns principal angles only, while a BVH writer needs the Euler solution
*nearest the previous frame* (:func:`quat_to_euler`), which is what keeps written angles
continuous through gimbal lock and ±180°.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.errors import InputError

__all__ = ["euler_to_quat", "quat_to_euler", "quat_to_matrix", "matrix_to_quat", "quat_mul",
           "quat_conj", "quat_rotate", "hemisphere_continuous", "align_hemisphere", "slerp",
           "quat_angle", "quat_log", "quat_exp", "yaw_angle", "yaw_quat"]

_AXES = "XYZ"


def _check_order(order: str) -> str:
    if not order or len(order) > 3 or len(set(order)) != len(order) or \
            any(a not in _AXES for a in order):
        raise InputError(f"Euler order must be 1 to 3 distinct axes of XYZ, got {order!r}")
    return order


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(..., 4) Hamilton product ``a b`` (apply ``b`` first, then ``a``)."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, float), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, float), -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quat_conj(q: np.ndarray) -> np.ndarray:
    """(..., 4) conjugate, the inverse of a unit quaternion."""
    q = np.asarray(q, float)
    return np.concatenate([q[..., :1], -q[..., 1:]], axis=-1)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(..., 3) vectors ``v`` rotated by unit quaternions ``q`` (broadcasting)."""
    q = np.asarray(q, float)
    v = np.asarray(v, float)
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def _axis_quat(axis: str, angle: np.ndarray) -> np.ndarray:
    half = 0.5 * np.asarray(angle, float)
    q = np.zeros(half.shape + (4,))
    q[..., 0] = np.cos(half)
    q[..., 1 + _AXES.index(axis)] = np.sin(half)
    return q


def euler_to_quat(order: str, angles_deg: np.ndarray) -> np.ndarray:
    """Unit quaternions of Euler angles in BVH channel order.

    Parameters
    ----------
    order : str
        Rotation axes in channel order, e.g. ``"ZYX"`` (1 to 3 axes; ``""`` gives identity).
    angles_deg : (F, len(order)) array
        Degrees, one column per axis of ``order``.

    Returns
    -------
    (F, 4) array
        ``q_A(a) q_B(b) q_C(c)``, the same rotation as :func:`.kinematics.euler_matrices`.
    """
    ang = np.deg2rad(np.asarray(angles_deg, float))
    n = ang.shape[0]
    q = np.zeros((n, 4))
    q[:, 0] = 1.0
    if order == "":
        return q
    _check_order(order)
    for k, axis in enumerate(order):
        q = quat_mul(q, _axis_quat(axis, ang[:, k]))
    return q


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices of unit quaternions (..., 4)."""
    q = np.asarray(q, float)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], axis=-2)


def matrix_to_quat(m: np.ndarray) -> np.ndarray:
    """(..., 4) unit quaternions (``w >= 0``) of rotation matrices (..., 3, 3), Shepperd."""
    m = np.asarray(m, float)
    shape = m.shape[:-2]
    r = m.reshape(-1, 3, 3)
    tr = np.trace(r, axis1=1, axis2=2)
    diag = np.stack([tr, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=1)
    pick = np.argmax(diag, axis=1)  # the largest of 4w², 4x², 4y², 4z² (up to offsets)
    q = np.empty((len(r), 4))
    for case in range(4):
        sel = pick == case
        if not np.any(sel):
            continue
        s = r[sel]
        if case == 0:
            t = 2.0 * np.sqrt(np.maximum(1.0 + tr[sel], 1e-300))
            q[sel] = np.stack([0.25 * t, (s[:, 2, 1] - s[:, 1, 2]) / t,
                               (s[:, 0, 2] - s[:, 2, 0]) / t, (s[:, 1, 0] - s[:, 0, 1]) / t], 1)
        else:
            i = case - 1
            j, k = (i + 1) % 3, (i + 2) % 3
            t = 2.0 * np.sqrt(np.maximum(1.0 + s[:, i, i] - s[:, j, j] - s[:, k, k], 1e-300))
            out = np.empty((len(s), 4))
            out[:, 0] = (s[:, k, j] - s[:, j, k]) / t
            out[:, 1 + i] = 0.25 * t
            out[:, 1 + j] = (s[:, j, i] + s[:, i, j]) / t
            out[:, 1 + k] = (s[:, k, i] + s[:, i, k]) / t
            q[sel] = out
    q *= np.where(q[:, :1] < 0, -1.0, 1.0)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return q.reshape(shape + (4,))


def hemisphere_continuous(q: np.ndarray, axis: int = 0) -> np.ndarray:
    """``q`` with signs flipped so neighbours along ``axis`` have a non-negative dot product.

    ``q`` and ``-q`` are one rotation; a sign flip between frames is a jump of the
    representation only, and would wreck any difference, distance or interpolation.
    """
    q = np.moveaxis(np.asarray(q, float), axis, 0)
    if len(q) < 2:
        return np.moveaxis(q.copy(), 0, axis)
    step = np.where(np.sum(q[1:] * q[:-1], axis=-1) < 0, -1.0, 1.0)
    sign = np.concatenate([np.ones((1,) + step.shape[1:]), np.cumprod(step, axis=0)])
    return np.moveaxis(q * sign[..., None], 0, axis)


def align_hemisphere(q: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """``q`` with each element's sign chosen to lie in ``ref``'s hemisphere (same shape)."""
    q = np.asarray(q, float)
    return q * np.where(np.sum(q * np.asarray(ref, float), axis=-1) < 0, -1.0, 1.0)[..., None]


def slerp(q0: np.ndarray, q1: np.ndarray, t) -> np.ndarray:
    """Spherical linear interpolation, element-wise along the shorter arc.

    Parameters
    ----------
    q0, q1 : (..., 4) arrays
        Unit quaternions (broadcasting).
    t : float or array broadcasting to ``(...)``

    Returns
    -------
    (..., 4) array
        Exactly ``q0`` at ``t = 0`` and a quaternion of the rotation ``q1`` at ``t = 1``;
        the geodesic of SO(3) between the two rotations.
    """
    q0 = np.asarray(q0, float)
    q1 = align_hemisphere(q1, q0)
    t = np.asarray(t, float)[..., None]
    dot = np.clip(np.sum(q0 * q1, axis=-1, keepdims=True), -1.0, 1.0)
    theta = np.arccos(dot)
    sin = np.sin(theta)
    small = sin < 1e-9
    safe = np.where(small, 1.0, sin)
    w0 = np.where(small, 1.0 - t, np.sin((1.0 - t) * theta) / safe)
    w1 = np.where(small, t, np.sin(t * theta) / safe)
    out = w0 * q0 + w1 * q1
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def quat_angle(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """(...) geodesic angle in radians between the rotations ``q0`` and ``q1`` (0 to π)."""
    d = quat_mul(quat_conj(q0), q1)
    return 2.0 * np.arctan2(np.linalg.norm(d[..., 1:], axis=-1), np.abs(d[..., 0]))


def quat_log(q: np.ndarray) -> np.ndarray:
    """(..., 3) rotation vectors (axis × angle, angle in [0, π]) of unit quaternions."""
    q = np.asarray(q, float)
    q = q * np.where(q[..., :1] < 0, -1.0, 1.0)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, q[..., :1])
    scale = np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1.0), 2.0)
    return v * scale


def quat_exp(r: np.ndarray) -> np.ndarray:
    """(..., 4) unit quaternions of rotation vectors (..., 3), the inverse of :func:`quat_log`."""
    r = np.asarray(r, float)
    angle = np.linalg.norm(r, axis=-1, keepdims=True)
    half = 0.5 * angle
    k = np.where(angle > 1e-12, np.sin(half) / np.where(angle > 1e-12, angle, 1.0), 0.5)
    return np.concatenate([np.cos(half), r * k], axis=-1)


def yaw_angle(q: np.ndarray, up: int = 1) -> np.ndarray:
    """(...) heading in radians: the angle about the up axis of the rotated forward axis.

    ``up`` is the index of the vertical axis (BVH: 1, Y up); forward is the next axis
    cyclically (Z for Y up), so a character facing +Z has heading 0.
    """
    fwd = np.zeros(3)
    fwd[(up + 1) % 3] = 1.0
    f = quat_rotate(q, fwd)
    a, b = (up + 1) % 3, (up + 2) % 3
    return np.arctan2(f[..., b], f[..., a])


def yaw_quat(angle: np.ndarray, up: int = 1) -> np.ndarray:
    """(..., 4) rotations by ``angle`` radians about the up axis (heading quaternions)."""
    return _axis_quat(_AXES[up], np.asarray(angle, float))


def _tait_bryan(order: str, m: np.ndarray) -> np.ndarray:
    """(F, 3) principal angles (radians) of ``R = R_i(a) R_j(b) R_k(c)`` for ``order = ijk``."""
    i, j, k = (_AXES.index(a) for a in order)
    s = 1.0 if (j - i) % 3 == 1 else -1.0  # even permutations: XYZ, YZX, ZXY
    b = np.arcsin(np.clip(s * m[:, i, k], -1.0, 1.0))
    a = np.arctan2(-s * m[:, j, k], m[:, k, k])
    c = np.arctan2(-s * m[:, i, j], m[:, i, i])
    return np.stack([a, b, c], axis=1)


# takes of this many frames choose their Euler branches in a compiled loop
# (:mod:`.euler_kernel`); shorter ones in Python, without loading numba
COMPILED_FROM = 1000


def _continuous_branch(sol1: list, sol2: list, n: int, prev: list | None) -> list:
    """Per frame, the Euler solution (of two, shifted by whole turns) nearest the previous
    frame's; plain floats, since the choice is sequential and the vectors are tiny."""
    two_pi = 2.0 * math.pi
    out = []
    for c1, c2 in zip(sol1, sol2, strict=True):
        cands = [c1, c2]
        if prev is not None:
            cands = [[x + two_pi * round((r - x) / two_pi) for x, r in zip(c, prev, strict=True)]
                     for c in cands]
        if n < 3:
            # a joint without all three axes can only write rotations whose missing
            # angles are (nearly) 0; of the two solutions keep the one that is closer
            r1 = sum(1.0 - math.cos(x) for x in cands[0][n:])
            r2 = sum(1.0 - math.cos(x) for x in cands[1][n:])
            if abs(r1 - r2) > 1e-9 or prev is None:
                prev = cands[0] if r1 <= r2 else cands[1]
                out.append(prev)
                continue
        if prev is None:
            prev = cands[0]
        else:
            d1 = sum(abs(x - r) for x, r in zip(cands[0][:n], prev[:n], strict=True))
            d2 = sum(abs(x - r) for x, r in zip(cands[1][:n], prev[:n], strict=True))
            prev = cands[0] if d1 <= d2 else cands[1]
        out.append(prev)
    return out


def quat_to_euler(q: np.ndarray, order: str, reference: np.ndarray | None = None
                  ) -> np.ndarray:
    """Euler angles (degrees) in channel order, continuous from frame to frame.

    Parameters
    ----------
    q : (F, 4) array
        Unit quaternions, one per frame.
    order : str
        Rotation axes in channel order, 1 to 3 of ``XYZ``.
    reference : (len(order),) array, optional
        Angles (degrees) that the first frame's solution should be nearest to (e.g. the
        input clip's first frame); default: the principal solution.

    Returns
    -------
    (F, len(order)) array
        Of the two Tait–Bryan solutions and their 2π shifts, each frame takes the one
        nearest the previous frame, so no ±360° wraps and no 180° flips near gimbal lock
        appear that the rotation does not make. A joint with fewer than three channels
        gets the angles of its own axes with the missing axes appended last; its rotation
        is exact when it lies in the span of its axes (one-axis joints always do).
    """
    order = _check_order(order)
    q = np.asarray(q, float)
    full = order + "".join(a for a in _AXES if a not in order)
    m = quat_to_matrix(q)
    sol1 = _tait_bryan(full, m)
    sol2 = np.stack([sol1[:, 0] + np.pi, np.pi - sol1[:, 1], sol1[:, 2] + np.pi], axis=1)
    n = len(order)
    ref = None
    if reference is not None:
        ref = [0.0, 0.0, 0.0]
        ref[:n] = np.deg2rad(np.asarray(reference, float).reshape(-1)[:n]).tolist()
    if len(q) >= COMPILED_FROM:
        from .euler_kernel import continuous_branch

        has = ref is not None
        out = continuous_branch(np.ascontiguousarray(sol1), np.ascontiguousarray(sol2), n,
                                np.asarray(ref if has else [0.0, 0.0, 0.0], float), has)
    else:
        out = np.asarray(_continuous_branch(sol1.tolist(), sol2.tolist(), n, ref))
    return np.rad2deg(out.reshape(len(q), 3)[:, :n])
