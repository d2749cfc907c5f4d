"""Preparing a DP solve: step set, uniform-grid stencils, prefix sums, landmark arrays, tables.

Everything here is plain NumPy run once per solve; the kernels in :mod:`kernels` take the
arrays it builds.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import lru_cache
from math import gcd

import numpy as np

from ..errors import InputError, InternalError
from ..landmarks import LandmarkKind, LandmarkTerm
from .kernels import gram_rows

_BLOCK = 1 << 18  # cells per block of the big arrays (a cancel is honoured between blocks)

__all__ = ["Grids", "KernelLandmarks", "common_spacing", "forced_limits", "hard_nodes",
           "is_uniform", "new_tables", "prepare_curves", "prepare_grids", "prepare_landmarks",
           "stencils", "step_set"]


def step_set(neighborhood: int) -> np.ndarray:
    """Coprime steps ``(a, b)`` with ``1 <= a, b <= neighborhood`` (the paper's Fig. 1)."""
    k = int(neighborhood)
    if k < 1:
        raise InputError(f"the DP neighbourhood must be at least 1, got {neighborhood}")
    return np.array([(a, b) for a in range(1, k + 1) for b in range(1, k + 1)
                     if gcd(a, b) == 1], dtype=np.int64)


@dataclass(frozen=True)
class KernelLandmarks:
    """The landmark arrays and flags in the form the kernels take."""

    marks: tuple        # (s0, s1, p0, p1, ref0, ref1, col_hit)
    flags: tuple        # (lam, point_kind, symmetric, circular)


@dataclass(frozen=True)
class Grids:
    """A prepared problem: grids, SRVs, prefix sums of the squared terms and the Gram matrix."""

    t: np.ndarray       # (M + 1,)
    u: np.ndarray       # (N + 1,)
    q0: np.ndarray      # (M, d)
    q1: np.ndarray      # (N, d)
    p0: np.ndarray      # (M + 1, d)
    p1: np.ndarray      # (N + 1, d)
    gram: np.ndarray    # (M, N)
    a_sum: np.ndarray   # (M + 1,)
    b_sum: np.ndarray   # (N + 1,)


def column_hits(steps: np.ndarray, u: np.ndarray, s1: np.ndarray) -> np.ndarray:
    """``hit[s, j]``: some target landmark lies in the piece ``(u[j - b_s], u[j]]``, (S, N + 1)."""
    hit = np.zeros((len(steps), len(u)), dtype=np.bool_)
    s1 = np.sort(np.asarray(s1, dtype=float))
    below = np.searchsorted(s1, u, side="right")  # landmarks <= u[j]
    for s_idx, (_, b) in enumerate(steps):
        if b >= len(u):
            continue
        hit[s_idx, b:] = below[b:] > below[:-b]
        hit[s_idx, b] |= below[0] > 0  # the first piece also takes s1 <= u[0]
    return hit


@lru_cache(maxsize=64)
def stencils(neighborhood: int, ht: float, hu: float) -> tuple:
    """``(steps, start, alpha, beta, weight)`` for uniform grids of spacings ``ht``, ``hu``."""
    # they depend only on the step set and grid spacings: reuse them across solves
    steps = step_set(neighborhood)
    return (steps, *_stencil_arrays(steps, ht, hu))


def _stencil_arrays(steps: np.ndarray, ht: float, hu: float):
    """Fixed pieces of each step on uniform grids: offsets and weights ``-2 √slope · length``.

    Returns ``start`` (S + 1,) and ``alpha``, ``beta``, ``weight`` (P,): step ``s`` has pieces
    ``start[s] <= p < start[s + 1]``, on the segments ``k + alpha[p]`` and ``l + beta[p]``.
    """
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


def is_uniform(grid: np.ndarray) -> bool:
    """Evenly spaced to 1e-12."""
    h = np.diff(grid)
    return bool(np.all(np.abs(h - h.mean()) <= 1e-12))


def forced_nodes(grid: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Indices of the grid nodes equal to ``values`` (hard landmarks are always nodes)."""
    idx = np.searchsorted(grid, values)
    idx = np.clip(idx, 0, len(grid) - 1)
    lower = np.clip(idx - 1, 0, len(grid) - 1)
    idx = np.where(np.abs(grid[lower] - values) < np.abs(grid[idx] - values), lower, idx)
    if np.any(np.abs(grid[idx] - values) > 1e-9):
        raise InternalError("a hard landmark is not a grid node")
    return idx


def _row_blocks(n_rows: int, n_cols: int, check):
    """Row ranges of about ``_BLOCK`` cells each, calling ``check()`` before each one."""
    step = max(1, _BLOCK // max(n_cols, 1))
    for r0 in range(0, n_rows, step):
        if check is not None:
            check()
        yield r0, min(n_rows, r0 + step)


def prepare_curves(t, u, q0, q1, p0, p1) -> Grids:
    """Contiguous float arrays, positions (zeros where not given) and prefix sums; the Gram
    matrix left empty (0, 0): the banded fill (:mod:`band_fill`) computes it per tile."""
    t = np.ascontiguousarray(t, dtype=float)
    u = np.ascontiguousarray(u, dtype=float)
    q0 = np.ascontiguousarray(q0, dtype=float)
    q1 = np.ascontiguousarray(q1, dtype=float)
    if q0.ndim != 2 or q1.ndim != 2 or len(q0) != len(t) - 1 or len(q1) != len(u) - 1 \
            or q0.shape[1] != q1.shape[1]:
        raise InternalError(f"DP shapes do not fit: t {t.shape}, q0 {q0.shape}, u {u.shape}, "
                            f"q1 {q1.shape}")
    d = q0.shape[1]
    p0 = np.zeros((len(t), d)) if p0 is None else np.ascontiguousarray(p0, dtype=float)
    p1 = np.zeros((len(u), d)) if p1 is None else np.ascontiguousarray(p1, dtype=float)
    return Grids(t=t, u=u, q0=q0, q1=q1, p0=p0, p1=p1, gram=np.zeros((0, 0)),
                 a_sum=np.concatenate([[0.0], np.cumsum(np.sum(q0 * q0, axis=1) * np.diff(t))]),
                 b_sum=np.concatenate([[0.0], np.cumsum(np.sum(q1 * q1, axis=1) * np.diff(u))]))


def prepare_grids(t, u, q0, q1, p0, p1, check=None) -> Grids:
    """:func:`prepare_curves` and the full Gram matrix (M, N).

    ``check()``, if given, is called between blocks of the Gram matrix (it raises to stop).
    """
    g = prepare_curves(t, u, q0, q1, p0, p1)
    gram = np.empty((len(g.q0), len(g.q1)))
    for r0, r1 in _row_blocks(len(g.q0), len(g.q1), check):
        gram_rows(g.q0, g.q1, r0, r1, gram)
    return dataclasses.replace(g, gram=gram)


def prepare_landmarks(term: LandmarkTerm | None, g: Grids, steps: np.ndarray,
                      have_points: bool) -> KernelLandmarks:
    """The active landmark term's arrays (empty ones for none) in the kernels' form."""
    d = g.q0.shape[1]
    if term is None:
        empty = np.zeros(0)
        return KernelLandmarks((empty, empty, g.p0, g.p1, np.zeros((0, d)), np.zeros((0, d)),
                           np.zeros((len(steps), len(g.u)), dtype=np.bool_)),
                          (0.0, False, False, False))
    s0 = np.ascontiguousarray(term.s0, dtype=float)
    s1 = np.ascontiguousarray(term.s1, dtype=float)
    point_kind = term.kind is LandmarkKind.POINT
    symmetric, circular = bool(term.symmetric), bool(term.circular)
    if point_kind and not have_points:
        raise InternalError("point-distance landmarks need node positions")
    ref0 = np.zeros((len(s0), d))
    ref1 = np.zeros((len(s0), d))
    if point_kind:
        for m in range(len(s0)):
            ref0[m] = [np.interp(s0[m] % 1.0 if circular else s0[m], g.t, g.p0[:, c])
                       for c in range(d)]
            ref1[m] = [np.interp(s1[m] % 1.0 if circular else s1[m], g.u, g.p1[:, c])
                       for c in range(d)]
    col_hit = (column_hits(steps, g.u, s1) if symmetric
               else np.zeros((len(steps), len(g.u)), dtype=np.bool_))
    return KernelLandmarks((s0, s1, g.p0, g.p1, ref0, ref1, col_hit),
                      (float(term.lam), point_kind, symmetric, circular))


def hard_nodes(g: Grids, hard_pairs):
    """``row_forced``, ``col_forced`` (-1: free) for the hard pairs that are interior nodes."""
    row_forced = np.full(len(g.t), -1, dtype=np.int64)
    col_forced = np.full(len(g.u), -1, dtype=np.int64)
    if hard_pairs is None or not len(hard_pairs):
        return row_forced, col_forced
    hard_pairs = np.asarray(hard_pairs, dtype=float)
    rows = forced_nodes(g.t, hard_pairs[:, 0])
    cols = forced_nodes(g.u, hard_pairs[:, 1])
    last_r, last_c = len(g.t) - 1, len(g.u) - 1
    for r, c in zip(rows, cols, strict=True):
        if r in (0, last_r) or c in (0, last_c):
            if not ((r == 0 and c == 0) or (r == last_r and c == last_c)):
                raise InputError("a hard landmark pairs an end point with an interior point")
            continue
        row_forced[r] = c
        col_forced[c] = r
    return row_forced, col_forced


def forced_limits(row_forced: np.ndarray, col_forced: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-row column limits ``lo``, ``hi`` (each (M + 1,)) that a path through the forced
    nodes can use: between consecutive forced nodes (and the ends) a monotone path stays in
    their rectangle, so the cells outside are ∞ whatever is filled. Forced nodes out of
    order (no path at all) leave every row its full range.
    """
    m, n = len(row_forced), len(col_forced)
    rows = np.flatnonzero(row_forced >= 0)
    cols = row_forced[rows]
    lo = np.zeros(m, dtype=np.int64)
    hi = np.full(m, n - 1, dtype=np.int64)
    if len(rows) == 0 or np.any(np.diff(cols) <= 0):
        return lo, hi
    # row i after forced row r_k (up to and including r_{k+1}) uses columns c_k + 1 .. c_{k+1}
    r_ends = np.concatenate([[0], rows, [m - 1]])
    c_ends = np.concatenate([[0], cols, [n - 1]])
    arc = np.searchsorted(r_ends, np.arange(m), side="left") - 1   # r_ends[arc] < i <= next
    arc = np.clip(arc, 0, len(r_ends) - 2)
    lo[1:] = c_ends[arc[1:]] + 1
    hi[1:] = c_ends[arc[1:] + 1]
    return lo, hi


def common_spacing(grid: np.ndarray) -> tuple[float, np.ndarray]:
    """The common segment width of ``grid`` (M + 1,) and the running count (M + 1,) of
    segments of another width (beyond 1e-12, as :func:`is_uniform`): a piece from node
    ``k`` to node ``i`` covers only common segments where the counts at ``k`` and ``i``
    agree."""
    h = np.diff(grid)
    # the middle width: the common one wherever more than half the segments share it (any
    # width is correct, another one only makes more pieces merged)
    common = float(np.partition(h, len(h) // 2)[len(h) // 2])
    odd = np.abs(h - common) > 1e-12
    return common, np.concatenate([[0], np.cumsum(odd)]).astype(np.int64)


def new_tables(g: Grids, check=None) -> tuple[np.ndarray, np.ndarray]:
    """``H`` (M + 1, N + 1) of ∞ but ``H[0, 0] = 0``, and ``pred`` of -1 (int16: S < 2¹⁵).

    Filled in blocks with ``check()`` between them: at 6000 samples the tables take 360 MB.
    """
    H = np.empty((len(g.t), len(g.u)))
    pred = np.empty((len(g.t), len(g.u)), dtype=np.int16)
    for r0, r1 in _row_blocks(len(g.t), len(g.u), check):
        H[r0:r1] = np.inf
        pred[r0:r1] = -1
    H[0, 0] = 0.0
    return H, pred
