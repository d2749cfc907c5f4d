"""Optimal rotation in q-space (Procrustes / Kabsch with the determinant fixed), any d."""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm, logm

from .energy import merged_breakpoints
from .sampling import SampledCurve
from .warp import Warp

__all__ = ["kabsch", "optimal_rotation", "rotation_power"]


def kabsch(cross: np.ndarray) -> np.ndarray:
    """The rotation ``O`` (det +1) maximising ``trace(O @ cross)``.

    Parameters
    ----------
    cross : (d, d) array
        ``∫ q1 q0ᵀ``-type cross-covariance (target first, source second).
    """
    u, _, vt = np.linalg.svd(cross)
    # trace(O C) with C = U S Vᵀ is maximised by O = V Uᵀ (sign-fixed for det = +1)
    fix = np.eye(cross.shape[0])
    fix[-1, -1] = np.sign(np.linalg.det(vt.T @ u.T)) or 1.0
    return vt.T @ fix @ u.T


def optimal_rotation(source: SampledCurve, target: SampledCurve, warp: Warp) -> np.ndarray:
    """``O`` minimising ``∫ |q0 − √φ' O q1∘φ|²`` for a fixed warp."""
    grid = merged_breakpoints(source, target, warp)
    dt = np.diff(grid)
    ok = dt > 0
    mid = (0.5 * (grid[:-1] + grid[1:]))[ok]
    dt = dt[ok]
    slope = np.diff(warp(grid))[ok] / dt
    i0 = np.clip(np.searchsorted(source.params, mid, side="right") - 1, 0, len(source.q) - 1)
    u = warp(mid)
    if target.closed:
        u = np.mod(u, 1.0)
    i1 = np.clip(np.searchsorted(target.params, u, side="right") - 1, 0, len(target.q) - 1)
    w = (np.sqrt(np.maximum(slope, 0.0)) * dt)[:, None]
    cross = (target.q[i1] * w).T @ source.q[i0]
    return kabsch(cross)


def rotation_power(rot: np.ndarray, s: float) -> np.ndarray:
    """``rot ** s`` along the geodesic of SO(d) from the identity (s in [0, 1])."""
    d = rot.shape[0]
    if d == 1 or np.allclose(rot, np.eye(d)):
        return np.eye(d)
    if d == 2:
        ang = np.arctan2(rot[1, 0], rot[0, 0]) * s
        c, si = np.cos(ang), np.sin(ang)
        return np.array([[c, -si], [si, c]])
    gen = np.real(logm(rot))
    gen = 0.5 * (gen - gen.T)
    return np.real(expm(s * gen))
