"""Dynamic programming over a grid of both curves' parameters (paper §3.2, eqs. 27–30).

The cost of a linear piece from node (k, l) to (i, j) is the exact integral of the elastic
term for that piece (prefix sums for the squared terms, the cross term over merged
breakpoints) plus the landmark terms whose ``s0`` lies in ``(t_k, t_i]`` (the first piece also
takes ``s0 = 0``), evaluated at the exact φ(s0). Summed along a path this is exactly the
functional of ``energy.py``, so the DP optimum is the minimum of the reported number over all
piecewise-linear warps with vertices on the grid and slopes in the step set.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import gcd, sqrt

import numpy as np
from numba import njit

from .errors import InputError
from .landmarks import LandmarkKind, LandmarkTerm

__all__ = ["DPResult", "solve_dp", "step_set"]

_EPS = 1e-13
_INF = np.inf


def step_set(neighborhood: int) -> np.ndarray:
    """Coprime steps ``(a, b)`` with ``1 <= a, b <= neighborhood`` (the paper's Fig. 1)."""
    k = int(neighborhood)
    if k < 1:
        raise InputError(f"the DP neighbourhood must be at least 1, got {neighborhood}")
    return np.array([(a, b) for a in range(1, k + 1) for b in range(1, k + 1)
                     if gcd(a, b) == 1], dtype=np.int64)


@dataclass(frozen=True)
class DPResult:
    """Optimal grid path: node parameters and the minimum cost (the functional's value)."""

    t: np.ndarray       # (P,) source parameters of the path's vertices
    u: np.ndarray       # (P,) target parameters (relative to the target grid)
    cost: float


# -- kernels ---------------------------------------------------------------------------------
@njit(cache=True, nogil=True)
def _cross_term(t, u, gram, k, l, i, j, slope):
    """∫_{t_k}^{t_i} <q0(t), q1(φ(t))> dt for the linear φ from (t_k, u_l) to (t_i, u_j).

    ``gram[a, b] = <q0[a], q1[b]>``; the pieces are found by merging both grids.
    """
    inv = 1.0 / slope
    x = t[k]
    a = k
    b = l
    total = 0.0
    while a < i and b < j:
        ta = t[a + 1]
        tb = t[k] + (u[b + 1] - u[l]) * inv
        nxt = ta if ta < tb else tb
        total += (nxt - x) * gram[a, b]
        x = nxt
        if abs(ta - tb) <= _EPS:
            a += 1
            b += 1
        elif ta < tb:
            a += 1
        else:
            b += 1
    return total


@njit(cache=True, nogil=True)
def _position(nodes, pts, s, circular, out):
    """Point of the polyline (nodes, pts) at parameter s, written into ``out``."""
    if circular:
        s = s - np.floor(s)
    if s <= nodes[0]:
        out[:] = pts[0]
        return
    n = nodes.shape[0]
    if s >= nodes[n - 1]:
        out[:] = pts[n - 1]
        return
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if nodes[mid] <= s:
            lo = mid
        else:
            hi = mid
    w = (s - nodes[lo]) / (nodes[hi] - nodes[lo])
    for c in range(pts.shape[1]):
        out[c] = pts[lo, c] + w * (pts[hi, c] - pts[lo, c])


@njit(cache=True, nogil=True)
def _residual2(x, y, circular):
    r = x - y
    if circular:
        r = r + 0.5
        r = r - np.floor(r) - 0.5
    return r * r


@njit(cache=True, nogil=True)
def _landmark_cost(t, u, k, l, i, j, slope, lm_s0, lm_s1, lam, point_kind, symmetric,
                   circular, p0, p1, ref0, ref1, buf):
    """λ Σ FM for the landmarks whose s0 lies in this piece (and s1, when symmetric)."""
    cost = 0.0
    for m in range(lm_s0.shape[0]):
        s0 = lm_s0[m]
        if (s0 > t[k] and s0 <= t[i]) or (k == 0 and s0 <= t[0]):
            ph = u[l] + slope * (s0 - t[k])
            if point_kind:
                _position(u, p1, ph, circular, buf)
                r2 = 0.0
                for c in range(buf.shape[0]):
                    r2 += (buf[c] - ref1[m, c]) ** 2
                cost += lam * r2
            else:
                cost += lam * _residual2(ph, lm_s1[m], circular)
        if symmetric:
            s1 = lm_s1[m]
            if (s1 > u[l] and s1 <= u[j]) or (l == 0 and s1 <= u[0]):
                back = t[k] + (s1 - u[l]) / slope
                if point_kind:
                    _position(t, p0, back, circular, buf)
                    r2 = 0.0
                    for c in range(buf.shape[0]):
                        r2 += (buf[c] - ref0[m, c]) ** 2
                    cost += lam * r2
                else:
                    cost += lam * _residual2(back, lm_s0[m], circular)
    return cost


@njit(cache=True, nogil=True)
def _dp_fill(t, u, gram, a_sum, b_sum, steps, lm_s0, lm_s1, lam, point_kind, symmetric,
             circular, p0, p1, ref0, ref1, row_forced, col_forced, row_bar, col_bar, H, pred):
    """Fill the value table H and predecessor steps (eq. 29) on any grids, with hard
    constraints; the pieces of each step are found by merging the grids."""
    m_nodes = t.shape[0]
    n_nodes = u.shape[0]
    buf = np.zeros(p0.shape[1])
    use_lm = lam > 0.0 and lm_s0.shape[0] > 0
    n_steps = steps.shape[0]
    H[:, :] = _INF
    pred[:, :] = -1
    H[0, 0] = 0.0
    for i in range(1, m_nodes):
        rf = row_forced[i]
        for j in range(1, n_nodes):
            if rf >= 0 and rf != j:
                continue
            cf = col_forced[j]
            if cf >= 0 and cf != i:
                continue
            best = _INF
            arg = -1
            for s_idx in range(n_steps):
                k = i - steps[s_idx, 0]
                l = j - steps[s_idx, 1]
                if k < 0 or l < 0:
                    continue
                h_prev = H[k, l]
                if h_prev == _INF:
                    continue
                # a piece may not jump over a hard landmark's row or column
                if row_bar[i - 1] - row_bar[k] != 0 or col_bar[j - 1] - col_bar[l] != 0:
                    continue
                cost = h_prev + (a_sum[i] - a_sum[k]) + (b_sum[j] - b_sum[l])
                slope = (u[j] - u[l]) / (t[i] - t[k])
                cost -= 2.0 * sqrt(slope) * _cross_term(t, u, gram, k, l, i, j, slope)
                if use_lm:
                    cost += _landmark_cost(t, u, k, l, i, j, slope, lm_s0, lm_s1, lam,
                                           point_kind, symmetric, circular, p0, p1, ref0,
                                           ref1, buf)
                if cost < best:
                    best = cost
                    arg = s_idx
            H[i, j] = best
            pred[i, j] = arg


@njit(cache=True, nogil=True)
def _dp_fill_rows(t, u, gram, a_sum, b_sum, steps, st_start, st_alpha, st_beta, st_w,
                  lm_s0, lm_s1, lam, point_kind, symmetric, circular, p0, p1, ref0, ref1,
                  col_hit, band_lo, band_hi, H, pred):
    """Uniform grids without hard constraints: row ``i`` depends only on earlier rows, so
    each step's cross terms for a whole row are shifted rows of ``gram`` (contiguous,
    vectorized) and the minimum over steps is taken row-wide. Row ``i`` is filled only for
    columns ``band_lo[i] <= j <= band_hi[i]``."""
    m_nodes = t.shape[0]
    n_nodes = u.shape[0]
    buf = np.zeros(p0.shape[1])
    use_lm = lam > 0.0 and lm_s0.shape[0] > 0
    H[:, :] = _INF
    pred[:, :] = -1
    H[0, 0] = 0.0
    cross = np.zeros(n_nodes)
    for i in range(1, m_nodes):
        best = H[i]
        arg = pred[i]
        for s_idx in range(steps.shape[0]):
            a = steps[s_idx, 0]
            b = steps[s_idx, 1]
            k = i - a
            if k < 0 or b >= n_nodes:
                continue
            prev = H[k]
            j_lo = max(b, band_lo[i])
            j_hi = min(n_nodes, band_hi[i] + 1)
            base = a_sum[i] - a_sum[k]
            for j in range(j_lo, j_hi):
                cross[j] = base + (b_sum[j] - b_sum[j - b])
            for p in range(st_start[s_idx], st_start[s_idx + 1]):
                w = st_w[p]
                g_row = gram[k + st_alpha[p]]
                off = st_beta[p] - b
                for j in range(j_lo, j_hi):
                    cross[j] += w * g_row[j + off]
            if use_lm:
                row_hit = False
                for m in range(lm_s0.shape[0]):
                    s0 = lm_s0[m]
                    if (s0 > t[k] and s0 <= t[i]) or (k == 0 and s0 <= t[0]):
                        row_hit = True
                if row_hit or symmetric:
                    for j in range(j_lo, j_hi):
                        if row_hit or col_hit[s_idx, j]:
                            l = j - b
                            slope = (u[j] - u[l]) / (t[i] - t[k])
                            cross[j] += _landmark_cost(t, u, k, l, i, j, slope, lm_s0, lm_s1,
                                                       lam, point_kind, symmetric, circular,
                                                       p0, p1, ref0, ref1, buf)
            for j in range(j_lo, j_hi):
                c = prev[j - b] + cross[j]
                if c < best[j]:
                    best[j] = c
                    arg[j] = s_idx


def _band(t: np.ndarray, u: np.ndarray, guide, width: int):
    """Per-row column limits within ``width`` target samples of the guide warp."""
    gt, gu = (np.asarray(g, dtype=float) for g in guide)
    centre = np.interp(np.interp(t, gt, gu), u, np.arange(len(u)))
    lo = np.clip(np.floor(centre) - width, 0, len(u) - 1).astype(np.int64)
    hi = np.clip(np.ceil(centre) + width, 0, len(u) - 1).astype(np.int64)
    lo[0], hi[-1] = 0, len(u) - 1
    return lo, hi


def _touches_band(pred, steps, lo, hi, n_cols) -> bool:
    """Whether the optimal path has an interior vertex on an edge of the band."""
    ii, jj = _backtrack(pred, steps)
    if len(ii) == 0:
        return True
    inner = slice(1, len(ii) - 1)
    i, j = ii[inner], jj[inner]
    return bool(np.any(((j <= lo[i]) & (lo[i] > 0)) | ((j >= hi[i]) & (hi[i] < n_cols - 1))))


def _column_hits(steps: np.ndarray, u: np.ndarray, s1: np.ndarray) -> np.ndarray:
    """``hit[s, j]``: some target landmark lies in the piece ``(u[j - b_s], u[j]]``."""
    hit = np.zeros((len(steps), len(u)), dtype=np.bool_)
    for s_idx, (_, b) in enumerate(steps):
        for j in range(b, len(u)):
            lo, hi = u[j - b], u[j]
            hit[s_idx, j] = bool(np.any(((s1 > lo) & (s1 <= hi)) | ((j - b == 0) & (s1 <= lo))))
    return hit


@lru_cache(maxsize=64)
def _stencils_cached(neighborhood: int, ht: float, hu: float):
    # the stencils depend only on the step set and grid spacings: reuse them across solves
    return _stencils(step_set(neighborhood), ht, hu)


def _stencils(steps: np.ndarray, ht: float, hu: float):
    """Fixed pieces of each step on uniform grids: offsets and weights ``-2 √slope · length``."""
    starts, alphas, betas, weights = [0], [], [], []
    for a, b in steps:
        x = np.unique(np.concatenate([np.arange(a + 1) / a, np.arange(b + 1) / b]))
        mid = 0.5 * (x[1:] + x[:-1])
        alphas.extend(np.floor(mid * a).astype(np.int64))
        betas.extend(np.floor(mid * b).astype(np.int64))
        slope = (b * hu) / (a * ht)
        weights.extend(-2.0 * np.sqrt(slope) * np.diff(x) * a * ht)
        starts.append(len(alphas))
    return (np.array(starts, dtype=np.int64), np.array(alphas, dtype=np.int64),
            np.array(betas, dtype=np.int64), np.array(weights, dtype=float))


def _is_uniform(grid: np.ndarray) -> bool:
    h = np.diff(grid)
    return bool(np.all(np.abs(h - h.mean()) <= 1e-12))


@njit(cache=True, nogil=True)
def _backtrack(pred, steps):
    i = pred.shape[0] - 1
    j = pred.shape[1] - 1
    out_i = np.empty(i + j + 2, dtype=np.int64)
    out_j = np.empty(i + j + 2, dtype=np.int64)
    n = 0
    out_i[n] = i
    out_j[n] = j
    n += 1
    while i > 0 or j > 0:
        s_idx = pred[i, j]
        if s_idx < 0:
            return out_i[:0], out_j[:0]
        i -= steps[s_idx, 0]
        j -= steps[s_idx, 1]
        out_i[n] = i
        out_j[n] = j
        n += 1
    return out_i[:n][::-1].copy(), out_j[:n][::-1].copy()


# -- wrapper ---------------------------------------------------------------------------------
def _forced_nodes(grid: np.ndarray, values: np.ndarray) -> np.ndarray:
    idx = np.searchsorted(grid, values)
    idx = np.clip(idx, 0, len(grid) - 1)
    lower = np.clip(idx - 1, 0, len(grid) - 1)
    idx = np.where(np.abs(grid[lower] - values) < np.abs(grid[idx] - values), lower, idx)
    if np.any(np.abs(grid[idx] - values) > 1e-9):
        raise InputError("internal: a hard landmark is not a grid node")
    return idx


def solve_dp(t: np.ndarray, u: np.ndarray, q0: np.ndarray, q1: np.ndarray, *,
             neighborhood: int = 7, landmarks: LandmarkTerm | None = None,
             hard_pairs: np.ndarray | None = None,
             p0: np.ndarray | None = None, p1: np.ndarray | None = None,
             guide: tuple[np.ndarray, np.ndarray] | None = None,
             band: int = 0) -> DPResult:
    """Minimise the functional over grid paths from (0, 0) to (1, 1).

    Parameters
    ----------
    t : (M + 1,) array
        Source grid from 0 to 1; ``q0`` : (M, d) its SRV segments.
    u : (N + 1,) array
        Target grid from 0 to 1; ``q1`` : (N, d) its (rotated) SRV segments.
    neighborhood : int
        Largest step in either direction; steps are the coprime pairs up to it.
    landmarks : LandmarkTerm, optional
        Soft feature term, parameters relative to these grids.
    hard_pairs : (H, 2) array, optional
        Pairs ``(s0, s1)`` that must be path vertices; both must be grid nodes and in order.
    p0, p1 : (M + 1, d), (N + 1, d) arrays, optional
        Unit-length node positions, needed for point-distance landmark terms.
    guide : ((P,) array, (P,) array), optional
        A nearby warp ``(t, u)`` (e.g. the optimum of a coarser grid or a neighbouring seed).
        With ``band > 0`` only columns within ``band`` target samples of it are searched;
        if the optimum touches the band's edge the full grid is solved instead, so the
        answer is the banded one only where the band did not bind.
    band : int
        Half-width of that band in target samples (0: the full grid).

    Returns
    -------
    DPResult
    """
    t = np.ascontiguousarray(t, dtype=float)
    u = np.ascontiguousarray(u, dtype=float)
    q0 = np.ascontiguousarray(q0, dtype=float)
    q1 = np.ascontiguousarray(q1, dtype=float)
    d = q0.shape[1]
    steps = step_set(neighborhood)
    term = landmarks if landmarks is not None and landmarks.active else None
    if term is not None:
        lm_s0 = np.ascontiguousarray(term.s0, dtype=float)
        lm_s1 = np.ascontiguousarray(term.s1, dtype=float)
        lam, point_kind = float(term.lam), term.kind is LandmarkKind.POINT
        symmetric, circular = bool(term.symmetric), bool(term.circular)
    else:
        lm_s0 = lm_s1 = np.zeros(0)
        lam, point_kind, symmetric, circular = 0.0, False, False, False
    if point_kind and (p0 is None or p1 is None):
        raise InputError("internal: point-distance landmarks need node positions")
    p0 = np.zeros((len(t), d)) if p0 is None else np.ascontiguousarray(p0, dtype=float)
    p1 = np.zeros((len(u), d)) if p1 is None else np.ascontiguousarray(p1, dtype=float)
    ref0 = np.zeros((len(lm_s0), d))
    ref1 = np.zeros((len(lm_s0), d))
    if point_kind:
        for m in range(len(lm_s0)):
            ref0[m] = [np.interp(lm_s0[m] % 1.0 if circular else lm_s0[m], t, p0[:, c])
                       for c in range(d)]
            ref1[m] = [np.interp(lm_s1[m] % 1.0 if circular else lm_s1[m], u, p1[:, c])
                       for c in range(d)]
    row_forced = np.full(len(t), -1, dtype=np.int64)
    col_forced = np.full(len(u), -1, dtype=np.int64)
    if hard_pairs is not None and len(hard_pairs):
        rows = _forced_nodes(t, hard_pairs[:, 0])
        cols = _forced_nodes(u, hard_pairs[:, 1])
        for r, c in zip(rows, cols, strict=True):
            if r in (0, len(t) - 1) or c in (0, len(u) - 1):
                if not ((r == 0 and c == 0) or (r == len(t) - 1 and c == len(u) - 1)):
                    raise InputError("a hard landmark pairs an end point with an interior point")
                continue
            row_forced[r] = c
            col_forced[c] = r
    row_bar = np.cumsum(row_forced >= 0).astype(np.int64)
    col_bar = np.cumsum(col_forced >= 0).astype(np.int64)
    gram = np.ascontiguousarray(q0 @ q1.T)
    a_sum = np.concatenate([[0.0], np.cumsum(np.sum(q0 * q0, axis=1) * np.diff(t))])
    b_sum = np.concatenate([[0.0], np.cumsum(np.sum(q1 * q1, axis=1) * np.diff(u))])
    H = np.empty((len(t), len(u)))
    pred = np.empty((len(t), len(u)), dtype=np.int64)
    if _is_uniform(t) and _is_uniform(u) and not np.any(row_forced >= 0):
        stencil = _stencils_cached(int(neighborhood), float(t[1] - t[0]), float(u[1] - u[0]))
        col_hit = (_column_hits(steps, u, lm_s1) if symmetric
                   else np.zeros((len(steps), len(u)), dtype=np.bool_))
        args = (t, u, gram, a_sum, b_sum, steps, *stencil, lm_s0, lm_s1, lam, point_kind,
                symmetric, circular, p0, p1, ref0, ref1, col_hit)
        full = (np.zeros(len(t), dtype=np.int64), np.full(len(t), len(u) - 1, dtype=np.int64))
        lo, hi = _band(t, u, guide, band) if guide is not None and band > 0 else full
        _dp_fill_rows(*args, lo, hi, H, pred)
        if lo is not full[0] and _touches_band(pred, steps, lo, hi, len(u)):
            _dp_fill_rows(*args, *full, H, pred)
    else:
        _dp_fill(t, u, gram, a_sum, b_sum, steps, lm_s0, lm_s1, lam, point_kind,
                 symmetric, circular, p0, p1, ref0, ref1, row_forced, col_forced, row_bar,
                 col_bar, H, pred)
    ii, jj = _backtrack(pred, steps)
    if len(ii) == 0:
        raise InputError(
            "no admissible warp: the hard landmarks cannot be honoured with this neighbourhood "
            "(try a larger neighbourhood or more samples)"
        )
    return DPResult(t=t[ii], u=u[jj], cost=float(H[-1, -1]))
