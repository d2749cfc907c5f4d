"""Optimal rotation in q-space (Procrustes / Kabsch with the determinant fixed), any d."""

from __future__ import annotations

import numpy as np

from .dp.pieces import path_cross, path_cross_many
from .energy import merged_breakpoints
from .kernel_cache import njit
from .sampling import SampledCurve
from .warp import Warp

__all__ = ["kabsch", "optimal_rotation", "path_nodes", "path_rotation", "path_rotations",
           "plane_rotation", "plane_rotations", "rotate_rows", "rotation_power", "turned"]


def kabsch(cross: np.ndarray, proper: bool = True) -> np.ndarray:
    """The orthogonal ``O`` maximising ``trace(O @ cross)``: a rotation (det +1) when
    ``proper``, else a rotation or a reflection. The one Procrustes solver of the package
    (the closed search, the seed scores' every shift at once, the collection map's
    alignment).

    Parameters
    ----------
    cross : (..., d, d) array
        ``∫ q1 q0ᵀ``-type cross-covariance (target first, source second), or a batch of them.
    proper : bool
        Fix the determinant to +1 (the shapes' rotations); False also allows a reflection.

    Returns
    -------
    (..., d, d) array
    """
    cross = np.asarray(cross, dtype=float)
    d = cross.shape[-1]
    if proper and d == 2:
        flat = np.ascontiguousarray(cross.reshape(-1, 2, 2))
        out = np.empty_like(flat)
        plane_rotations(flat, out)
        return out.reshape(cross.shape)
    u, _, vt = np.linalg.svd(cross)
    # trace(O C) with C = U S Vᵀ is maximised by O = V Uᵀ (sign-fixed for det = +1)
    v, ut = np.swapaxes(vt, -1, -2), np.swapaxes(u, -1, -2)
    if proper:
        sign = np.sign(np.linalg.det(v @ ut))
        v = v.copy()
        v[..., :, -1] *= np.where(sign == 0, 1.0, sign)[..., None]
    return v @ ut


@njit(cache=True, nogil=True)
def plane_rotation(cross, out):
    """``out`` (2, 2): the rotation maximising ``trace(out @ cross)`` for ``cross`` (2, 2).

    trace(R(θ) C) = cos θ (C00 + C11) + sin θ (C01 − C10): the maximiser in closed form. The
    one 2-D Procrustes step of the package, compiled: the kernels' alternations call it, and
    :func:`kabsch` through :func:`plane_rotations`, so a rotation is the same to the last bit
    whichever tier computed it (NumPy's own SIMD ``arctan2``/``cos``/``sin`` differ from the
    kernels' in the last bit on some CPUs).
    """
    ang = np.arctan2(cross[0, 1] - cross[1, 0], cross[0, 0] + cross[1, 1])
    c = np.cos(ang)
    s = np.sin(ang)
    out[0, 0] = c
    out[0, 1] = -s
    out[1, 0] = s
    out[1, 1] = c


@njit(cache=True, nogil=True)
def plane_rotations(cross, out):
    """:func:`plane_rotation` of each ``cross[b]`` (B, 2, 2) into ``out[b]`` (B, 2, 2)."""
    for b in range(cross.shape[0]):
        plane_rotation(cross[b], out[b])


@njit(cache=True, nogil=True)
def rotate_rows(q, rot, out):
    """``out[j] = rot @ q[j]`` for the rows of ``q`` (N, d) (``q @ rot.T``, summed in order)."""
    n, d = q.shape
    for j in range(n):
        for a in range(d):
            s = 0.0
            for c in range(d):
                s += rot[a, c] * q[j, c]
            out[j, a] = s


def turned(q: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """``q @ rot.T`` for SRV rows ``q`` (N, d) through :func:`rotate_rows`: the closed search
    turns its targets this one way, in Python and in its compiled alternation alike."""
    q = np.ascontiguousarray(q, dtype=float)
    out = np.empty_like(q)
    rotate_rows(q, np.ascontiguousarray(rot, dtype=float), out)
    return out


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


@njit(cache=True, nogil=True)
def _grid_indices(t_grid, u_grid, t, u, rows, cols):
    """Fill ``rows``, ``cols`` (P,) with the grid nodes equal to ``t``, ``u`` (P,); False
    where a vertex is off the grids or the indices do not strictly increase."""
    for p in range(t.shape[0]):
        r = np.searchsorted(t_grid, t[p])
        c = np.searchsorted(u_grid, u[p])
        if r >= t_grid.shape[0] or c >= u_grid.shape[0]:
            return False
        if t_grid[r] != t[p] or u_grid[c] != u[p]:
            return False
        if p > 0 and (r <= rows[p - 1] or c <= cols[p - 1]):
            return False
        rows[p] = r
        cols[p] = c
    return True


def path_nodes(t_grid: np.ndarray, u_grid: np.ndarray, t: np.ndarray,
               u: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Node indices (P,) of a path's vertices on the grids; None when one is off them or
    the path does not strictly increase in both (one compiled pass: the closed search asks
    for this before every Procrustes step)."""
    t = np.ascontiguousarray(t, dtype=float)
    u = np.ascontiguousarray(u, dtype=float)
    if t.shape != u.shape or t.ndim != 1:
        return None
    rows = np.empty(len(t), dtype=np.int64)
    cols = np.empty(len(t), dtype=np.int64)
    if not _grid_indices(np.ascontiguousarray(t_grid, dtype=float),
                         np.ascontiguousarray(u_grid, dtype=float), t, u, rows, cols):
        return None
    return rows, cols


def path_rotation(source: SampledCurve, target: SampledCurve, t: np.ndarray,
                  u: np.ndarray) -> np.ndarray:
    """:func:`optimal_rotation` for a DP path: vertices ``(t, u)`` (P,) on grid nodes.

    The same integral, summed link by link in a kernel (the closed-curve search runs it
    hundreds of times per match); a path off the grids takes :func:`optimal_rotation`.
    """
    nodes = path_nodes(source.params, target.params, t, u)
    if nodes is None:
        return optimal_rotation(source, target, Warp(t, u))
    d = source.q.shape[1]
    cross = np.empty((d, d))
    path_cross(source.params, target.params, np.ascontiguousarray(source.q),
               np.ascontiguousarray(target.q), nodes[0], nodes[1], cross)
    return kabsch(cross)


def path_rotations(source: SampledCurve, targets: list[SampledCurve], paths: list) -> list:
    """:func:`path_rotation` for many targets on one grid, the integrals in one kernel call.

    ``targets``: sampled on one grid; ``paths``: one ``(t, u)`` pair of (P,) arrays each.
    Returns a list of (d, d) rotations.
    """
    if not targets:
        return []
    grid = targets[0].params
    found = [path_nodes(source.params, grid, t, u) for t, u in paths]
    nodes = [n for n in found if n is not None]
    if len(nodes) < len(found) or any(not np.array_equal(tgt.params, grid)
                                      for tgt in targets[1:]):
        return [path_rotation(source, tgt, t, u)
                for tgt, (t, u) in zip(targets, paths, strict=True)]
    lengths = np.array([len(r) for r, _ in nodes], dtype=np.int64)
    rows = np.zeros((len(nodes), lengths.max()), dtype=np.int64)
    cols = np.zeros_like(rows)
    for b, (r, c) in enumerate(nodes):
        rows[b, :len(r)] = r
        cols[b, :len(c)] = c
    d = source.q.shape[1]
    cross = np.empty((len(nodes), d, d))
    path_cross_many(source.params, grid, np.ascontiguousarray(source.q),
                    np.ascontiguousarray(np.stack([tgt.q for tgt in targets])), rows, cols,
                    lengths, cross)
    return list(kabsch(cross))


def rotation_power(rot: np.ndarray, s: float) -> np.ndarray:
    """``rot ** s`` along the geodesic of SO(d) from the identity (s in [0, 1]).

    Uses the real Schur form ``rot = Z T Zᵀ`` (T block diagonal: plane rotations and ±1),
    which, unlike a matrix logarithm, stays valid for rotations by π.
    """
    rot = np.asarray(rot, dtype=float)
    d = rot.shape[0]
    if d == 1 or np.allclose(rot, np.eye(d)):
        return np.eye(d)
    if d == 2:
        ang = np.arctan2(rot[1, 0], rot[0, 0]) * s
        c, si = np.cos(ang), np.sin(ang)
        return np.array([[c, -si], [si, c]])
    # scipy.linalg costs a quarter of the package's import time: load it only here
    from scipy.linalg import schur

    T, Z = schur(rot, output="real")
    out = np.eye(d)
    minus = []  # -1 eigenvalues come in pairs (det = +1): each pair is a half turn
    i = 0
    while i < d:
        if i + 1 < d and abs(T[i + 1, i]) > 1e-12:
            ang = np.arctan2(T[i + 1, i], T[i, i]) * s
            out[i:i + 2, i:i + 2] = [[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]]
            i += 2
            continue
        if T[i, i] < 0:
            minus.append(i)
        i += 1
    for a, b in zip(minus[0::2], minus[1::2], strict=False):
        c, si = np.cos(np.pi * s), np.sin(np.pi * s)
        out[a, a], out[a, b], out[b, a], out[b, b] = c, -si, si, c
    return Z @ out @ Z.T
