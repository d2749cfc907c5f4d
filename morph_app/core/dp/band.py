"""Bands around a guide warp and the coarse grid that supplies one (coarse-to-fine DP).

A banded fill searches, in row ``i``, only the columns within ``width`` target samples of the
guide warp; it equals the full-grid optimum when the full optimum lies inside the band. The
caller checks the banded path against the band's edges (:func:`touches_band`) and solves the
full grid where it binds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernel_cache import njit
from .kernels import backtrack
from .pieces import segment_of

__all__ = ["VECTOR_CELLS", "Band", "CoarseGrid", "band_around", "band_around_shifted",
           "band_rows", "coarse_grid", "on_band_edge", "path_touches_band", "touches_band"]


@dataclass(frozen=True)
class Band:
    """Per-row column limits: row ``i`` searches ``lo[i] <= j <= hi[i]``; each (M + 1,)."""

    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def full(cls, n_rows: int, n_cols: int) -> Band:
        return cls(np.zeros(n_rows, dtype=np.int64), np.full(n_rows, n_cols - 1, dtype=np.int64))

    def cells(self) -> int:
        return int(np.sum(self.hi - self.lo + 1))


def band_around(t: np.ndarray, u: np.ndarray, guide, width: int) -> Band:
    """The columns within ``width`` target samples of the guide warp ``(gt, gu)`` in each row."""
    gt, gu = (np.ascontiguousarray(g, dtype=float) for g in guide)
    lo = np.empty(len(t), dtype=np.int64)
    hi = np.empty(len(t), dtype=np.int64)
    band_rows(np.ascontiguousarray(t, dtype=float), np.ascontiguousarray(u, dtype=float),
               gt, gu, int(width), lo, hi)
    return Band(lo, hi)


def band_around_shifted(t: np.ndarray, u: np.ndarray, gt: np.ndarray, gu: np.ndarray,
                        shift: float, width: int) -> Band:
    """:func:`band_around` the guide ``(gt, running max of clip(gu + shift, 0, 1))``: a
    neighbouring seed's warp re-expressed relative to this one, in one compiled pass (the
    closed search asks for one before most of its solves; the same arrays as building the
    guide with numpy first, bit for bit)."""
    lo = np.empty(len(t), dtype=np.int64)
    hi = np.empty(len(t), dtype=np.int64)
    shifted_band_rows(t, u, np.ascontiguousarray(gt, dtype=float),
                      np.ascontiguousarray(gu, dtype=float), float(shift), int(width), lo, hi)
    return Band(lo, hi)


@njit(cache=True, nogil=True)
def shifted_band_rows(t, u, gt, gu, shift, width, lo, hi):
    """:func:`band_rows` of the guide ``gt``, ``gu + shift`` clipped to [0, 1] and made
    non-decreasing (``np.maximum.accumulate(np.clip(gu + shift, 0, 1))``)."""
    g = np.empty(gu.shape[0])
    top = -np.inf
    for k in range(gu.shape[0]):
        top = max(top, min(max(gu[k] + shift, 0.0), 1.0))
        g[k] = top
    band_rows(t, u, gt, g, width, lo, hi)


#: a band row's width is rounded up to a multiple of this (the fills' vector length)
VECTOR_CELLS = 4


@njit(cache=True, nogil=True)
def band_rows(t, u, gt, gu, width, lo, hi):
    """Row ``i``'s band: the guide's target column at ``t[i]`` (as a fractional index of
    ``u``), ``width`` columns either side, clipped to the grid, then widened (up, else down)
    to a multiple of ``VECTOR_CELLS`` columns where the grid has them; the first row starts
    and the last ends at the grid's corner (one compiled pass: the closed search asks for a
    band before most of its solves)."""
    n = u.shape[0]
    for i in range(t.shape[0]):
        centre = _interp_index(_interp(t[i], gt, gu), u)
        lo[i] = min(max(np.floor(centre) - width, 0.0), n - 1.0)
        hi[i] = min(max(np.ceil(centre) + width, 0.0), n - 1.0)
    lo[0] = 0
    hi[t.shape[0] - 1] = n - 1
    for i in range(t.shape[0]):
        # widened to whole vectors: a run of a row whose length is not a multiple of four
        # ends in scalar iterations, each dearer than a vector of four (measured at N = 100,
        # neighbourhood 7: a band solve 27 columns wide took 213 µs, one 28 wide 175)
        extra = (-(hi[i] - lo[i] + 1)) % VECTOR_CELLS
        up = min(extra, n - 1 - hi[i])
        hi[i] += up
        lo[i] = max(lo[i] - (extra - up), 0)


@njit(cache=True, nogil=True)
def _interp(x, xp, fp):
    """``np.interp(x, xp, fp)`` for one ``x`` (the same formula, bit for bit): numba's
    ``np.interp`` is two seconds of an empty cache's compiling."""
    n = xp.shape[0]
    if x <= xp[0]:
        return fp[0]
    if x >= xp[n - 1]:
        return fp[n - 1]
    k = segment_of(x, xp)
    slope = (fp[k + 1] - fp[k]) / (xp[k + 1] - xp[k])
    return slope * (x - xp[k]) + fp[k]


@njit(cache=True, nogil=True)
def _interp_index(x, xp):
    """``np.interp(x, xp, arange(len(xp)))``: ``x`` as a fractional index of ``xp``."""
    n = xp.shape[0]
    if x <= xp[0]:
        return 0.0
    if x >= xp[n - 1]:
        return n - 1.0
    k = segment_of(x, xp)
    slope = 1.0 / (xp[k + 1] - xp[k])  # np.interp's (fp[k + 1] - fp[k]) / Δxp, fp = k
    return slope * (x - xp[k]) + k


def touches_band(pred: np.ndarray, steps: np.ndarray, band: Band) -> bool:
    """Whether the banded optimal path has an interior vertex on an edge of the band
    (or no path exists), so that the full grid might hold a better one."""
    ii, jj = backtrack(pred, steps)
    return path_touches_band(ii, jj, band, pred.shape[1])


def path_touches_band(ii: np.ndarray, jj: np.ndarray, band: Band, n_cols: int) -> bool:
    """Whether the path of node indices ``ii``, ``jj`` (each (P,); empty: no path) has an
    interior vertex on an edge of ``band`` that is not the grid's edge (``n_cols`` columns)."""
    if len(ii) == 0:
        return True
    as_int = lambda a: np.ascontiguousarray(a, dtype=np.int64)  # noqa: E731
    return bool(on_band_edge(as_int(ii), as_int(jj), as_int(band.lo), as_int(band.hi),
                              n_cols))


@njit(cache=True, nogil=True)
def on_band_edge(ii, jj, lo, hi, n_cols):
    """Whether an interior vertex ``(ii[p], jj[p])`` lies on an edge of the band ``lo``,
    ``hi`` (per row) that is not the grid's edge."""
    for p in range(1, ii.shape[0] - 1):
        i = ii[p]
        j = jj[p]
        if (j <= lo[i] and lo[i] > 0) or (j >= hi[i] and hi[i] < n_cols - 1):
            return True
    return False


@dataclass(frozen=True)
class CoarseGrid:
    """A uniform grid ``factor`` times coarser, with both curves' SRVs on it."""

    t: np.ndarray    # (Mc + 1,)
    u: np.ndarray    # (Nc + 1,)
    q0: np.ndarray   # (Mc, d)
    q1: np.ndarray   # (Nc, d)
    p0: np.ndarray   # (Mc + 1, d) node positions (for point-distance landmarks)
    p1: np.ndarray   # (Nc + 1, d)


def _nodes_from_srv(grid: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Polyline nodes (P + 1, d) from its SRV segments (P, d): velocity ``v = q |q|``."""
    v = q * np.linalg.norm(q, axis=1)[:, None]
    steps = v * np.diff(grid)[:, None]
    return np.vstack([np.zeros((1, q.shape[1])), np.cumsum(steps, axis=0)])


def _srv_of_nodes(grid: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    v = np.diff(nodes, axis=0) / np.diff(grid)[:, None]
    speed = np.linalg.norm(v, axis=1)
    scale = np.zeros_like(speed)
    moving = speed > 0
    scale[moving] = 1.0 / np.sqrt(speed[moving])
    return v * scale[:, None]


def _resample(grid: np.ndarray, pts: np.ndarray, coarse: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(coarse, grid, pts[:, c]) for c in range(pts.shape[1])])


def coarse_grid(t, u, q0, q1, p0, p1, factor: int) -> CoarseGrid:
    """Both polylines resampled at ``factor`` times fewer uniform nodes.

    The SRVs are rebuilt from the resampled polylines (the fine polylines are recovered from
    ``q0``, ``q1`` up to translation), so the coarse problem is the same functional on the
    coarser curves; ``p0``, ``p1`` (node positions, or zeros) are resampled alike.
    """
    tc = np.linspace(0.0, 1.0, max(2, (len(t) - 1) // factor + 1))
    uc = np.linspace(0.0, 1.0, max(2, (len(u) - 1) // factor + 1))
    nodes0 = _resample(t, _nodes_from_srv(t, q0), tc)
    nodes1 = _resample(u, _nodes_from_srv(u, q1), uc)
    return CoarseGrid(t=tc, u=uc, q0=_srv_of_nodes(tc, nodes0), q1=_srv_of_nodes(uc, nodes1),
                      p0=_resample(t, p0, tc), p1=_resample(u, p1, uc))
