"""Coarse to fine on uniform grids: a band from a coarse solve's through-costs.

The same functional is solved on both curves resampled ``MULTIRES_FACTOR`` times coarser,
forwards (``F[i, j]``: least cost from the start to node (i, j)) and backwards (``B``: from
(i, j) to the end, a forward solve of both curves reversed). ``F + B`` is the least cost of a
path through (i, j); the fine search keeps, in each row, the columns of the coarse nodes
whose through-cost is within ``SLACK_REL`` (plus ``SLACK_ABS``) of the coarse optimum, with
one coarse node and ``MARGIN`` fine samples around them. Unlike a band around the coarse
optimum alone, this keeps every near-optimal basin, which is where the fine optimum moves
when the coarse and fine problems rank two basins differently (seen in 4 of 50 random pairs
with a 16-sample band around the coarse warp). The caller still checks the fine path
against the band's edges and solves the full grid where it binds. A coarse grid that is
itself large (from ``4 · MULTIRES_MIN_NODES`` fine nodes) is solved the same way, so the
coarse tables are ∞ outside a still coarser band.

This is a heuristic, not a certificate: a fine optimum in a basin whose coarse through-cost
is more than the slack above the coarse optimum, and whose banded stand-in never reaches the
band's edge, would be missed. On 150 random pairs (N = 400–1000, with and without landmark
terms) and 18 at N = 1600–4200 every result equalled the full grid's to 1e-9 and the band
never bound; ``exact=True`` is the way to rule it out. The band holds about 12–25 % of the
grid's cells.
"""

from __future__ import annotations

import dataclasses
from concurrent.futures import ThreadPoolExecutor
from functools import partial

import numpy as np

from ..landmarks import LandmarkTerm
from .band import Band, coarse_grid
from .band_fill import BandedTable, fill_band_table
from .cancel import CancelFlag
from .fill import workers
from .prepare import prepare_curves, prepare_landmarks, stencils, step_set

__all__ = ["MULTIRES_FACTOR", "MULTIRES_MIN_NODES", "coarse_band"]

MULTIRES_MIN_NODES = 400   # on both grids; below it the full grid is cheap
MULTIRES_FACTOR = 4
# The through-cost along the fine optimum exceeded the coarse optimum by up to 2.3 % on 60
# random pairs (N = 400–1000): keep 5 %.
SLACK_REL = 0.05
SLACK_ABS = 1e-3           # energies of unit-length curves are O(1)
MARGIN = MULTIRES_FACTOR   # fine samples beyond the kept coarse nodes


def _table(t, u, q0, q1, p0, p1, neighborhood, term, have_points, cancel, parallel):
    """The value table of the coarse grid, stored within the band of a still coarser pass
    where the coarse grid is itself large (the cells outside are ∞, so never kept)."""
    CancelFlag(cancel, watch=False).check()
    g = prepare_curves(t, u, q0, q1, p0, p1)
    lm = prepare_landmarks(term, g, step_set(neighborhood), have_points)
    st = stencils(int(neighborhood), float(g.t[1] - g.t[0]), float(g.u[1] - g.u[0]))
    band = Band.full(len(g.t), len(g.u))
    if min(len(t), len(u)) >= MULTIRES_MIN_NODES:
        band = coarse_band(g.t, g.u, g.q0, g.q1, g.p0, g.p1, neighborhood=neighborhood,
                           term=term, have_points=have_points, cancel=cancel,
                           parallel=parallel)
    return fill_band_table(g, st, lm, band, parallel, cancel)


def _near_optimal(forward: BandedTable, backward: BandedTable, bound: float) -> np.ndarray:
    """``keep[i, j]``: the least cost of a path through node (i, j), forwards to it plus
    backwards from it (``backward`` is the table of the reversed problem), is at most
    ``bound``; (M + 1, N + 1) bool, False outside either band."""
    n_rows, n_cols = len(forward.band.lo), forward.n_cols
    keep = np.zeros((n_rows, n_cols), dtype=np.bool_)
    for i in range(n_rows):
        f_lo, f_vals = forward.row(i)
        b_first, b_vals = backward.row(n_rows - 1 - i)
        # the reversed row's columns c are the forward columns N - c, in reverse order
        b_lo = (n_cols - 1) - (b_first + len(b_vals) - 1)
        b_vals = b_vals[::-1]
        lo = max(f_lo, b_lo)
        hi = min(f_lo + len(f_vals), b_lo + len(b_vals))
        if lo < hi:
            keep[i, lo:hi] = f_vals[lo - f_lo:hi - f_lo] + b_vals[lo - b_lo:hi - b_lo] <= bound
    return keep


def _dilate(keep: np.ndarray) -> np.ndarray:
    """``keep`` grown by one node in every direction (3 × 3)."""
    rows = keep.copy()
    rows[1:] |= keep[:-1]
    rows[:-1] |= keep[1:]
    out = rows.copy()
    out[:, 1:] |= rows[:, :-1]
    out[:, :-1] |= rows[:, 1:]
    return out


def _row_hull(keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and last kept column of each row; a row without one (skipped by every
    near-optimal path's steps) takes the hull of the nearest kept rows above and below."""
    n_rows, n_cols = keep.shape
    has = keep.any(axis=1)
    lo = np.where(has, keep.argmax(axis=1), n_cols)
    hi = np.where(has, n_cols - 1 - keep[:, ::-1].argmax(axis=1), -1)
    idx = np.arange(n_rows)
    before = np.maximum.accumulate(np.where(has, idx, 0))
    after = np.minimum.accumulate(np.where(has, idx, n_rows - 1)[::-1])[::-1]
    lo = np.where(has, lo, np.minimum(lo[before], lo[after]))
    hi = np.where(has, hi, np.maximum(hi[before], hi[after]))
    return lo, hi


def coarse_band(t: np.ndarray, u: np.ndarray, q0: np.ndarray, q1: np.ndarray,
                p0: np.ndarray, p1: np.ndarray, *, neighborhood: int,
                term: LandmarkTerm | None, have_points: bool, cancel=None,
                parallel: bool | None = None) -> Band:
    """The fine band for uniform grids ``t`` (M + 1,), ``u`` (N + 1,) with SRVs ``q0`` (M, d),
    ``q1`` (N, d) and node positions ``p0``, ``p1`` (zeros unless ``have_points``)."""
    c = coarse_grid(t, u, q0, q1, p0, p1, MULTIRES_FACTOR)
    common = dict(neighborhood=neighborhood, have_points=have_points, cancel=cancel,
                  parallel=parallel)
    back_term = (None if term is None
                 else dataclasses.replace(term, s0=1.0 - np.asarray(term.s0),
                                          s1=1.0 - np.asarray(term.s1)))
    forwards = partial(_table, c.t, c.u, c.q0, c.q1, c.p0, c.p1, term=term, **common)
    backwards = partial(_table, c.t, c.u, -c.q0[::-1], -c.q1[::-1], c.p0[::-1], c.p1[::-1],
                        term=back_term, **common)
    if parallel is not False and workers() > 1:
        with ThreadPoolExecutor(max_workers=1) as pool:  # independent: a second core
            later = pool.submit(backwards)
            forward = forwards()
            backward = later.result()
    else:
        forward, backward = forwards(), backwards()
    best = forward.cost
    keep = _dilate(_near_optimal(forward, backward, best * (1.0 + SLACK_REL) + SLACK_ABS))
    del forward, backward
    lo_c, hi_c = _row_hull(keep)
    n_rows_c, n_cols_c = keep.shape
    x = t * (n_rows_c - 1)                      # each fine row between coarse rows r0, r1
    r0 = np.clip(np.floor(x).astype(np.int64), 0, n_rows_c - 1)
    r1 = np.clip(np.ceil(x).astype(np.int64), 0, n_rows_c - 1)
    scale = (len(u) - 1) / (n_cols_c - 1)
    lo = np.floor(np.minimum(lo_c[r0], lo_c[r1]) * scale) - MARGIN
    hi = np.ceil(np.maximum(hi_c[r0], hi_c[r1]) * scale) + MARGIN
    lo = np.clip(lo, 0, len(u) - 1).astype(np.int64)
    hi = np.clip(hi, 0, len(u) - 1).astype(np.int64)
    lo[0], hi[-1] = 0, len(u) - 1
    return Band(lo, hi)
