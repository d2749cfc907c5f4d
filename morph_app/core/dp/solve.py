"""Dynamic programming over a grid of both curves' parameters (paper §3.2, eqs. 27–30).

The cost of a linear piece from node (k, l) to (i, j) is the exact integral of the elastic
term for that piece (prefix sums for the squared terms, the cross term over merged
breakpoints) plus the landmark terms whose ``s0`` lies in ``(t_k, t_i]`` (the first piece also
takes ``s0 = 0``), evaluated at the exact φ(s0). Summed along a path this is exactly the
functional of ``energy.py``, so the DP optimum is the minimum of the reported number over all
piecewise-linear warps with vertices on the grid and slopes in the step set.

This module chooses the path of a solve; the arrays are built in :mod:`prepare`, the
tables filled in :mod:`kernels` (through :mod:`fill` on uniform grids), bands and the
coarse-to-fine pass are in :mod:`band` and :mod:`multires`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..errors import InputError, InternalError
from ..landmarks import LandmarkTerm
from .band import Band, band_around, path_touches_band, touches_band
from .band_fill import BandedTable, check_fits, fill_band_table
from .cancel import CancelFlag
from .fill import WATCH_MIN_WORK
from .kernels import backtrack, fill_forced
from .multires import MULTIRES_MIN_NODES, coarse_band
from .prepare import (
    common_spacing,
    forced_limits,
    hard_nodes,
    is_uniform,
    new_tables,
    prepare_curves,
    prepare_grids,
    prepare_landmarks,
    stencils,
    step_set,
)

__all__ = ["DPResult", "solve_dp", "step_set"]


@dataclass(frozen=True)
class DPResult:
    """Optimal grid path: node parameters and the minimum cost (the functional's value).

    ``band_bound`` is True where a banded search (a guide, or the coarse-to-fine pass) found
    its optimum on the band's edge, so that the full grid was solved instead.
    """

    t: np.ndarray       # (P,) source parameters of the path's vertices
    u: np.ndarray       # (P,) target parameters (relative to the target grid)
    cost: float
    band_bound: bool = False


def _fill_uniform(g, neighborhood, lm, limits: Band, parallel, cancel) -> BandedTable:
    st = stencils(int(neighborhood), float(g.t[1] - g.t[0]), float(g.u[1] - g.u[0]))
    return fill_band_table(g, st, lm, limits, parallel, cancel)


# the stencils of the grids' common spacings (hard-landmark grids of one size share them)
_common_stencils = lru_cache(maxsize=64)(stencils)


def _fill_general(g, neighborhood, steps, lm, row_forced, col_forced, limits: Band, cancel,
                  check):
    H, pred = new_tables(g, check)
    ht, odd_t = common_spacing(g.t)
    hu, odd_u = common_spacing(g.u)
    stencil = _common_stencils(int(neighborhood), ht, hu)
    row_bar = np.cumsum(row_forced >= 0).astype(np.int64)
    col_bar = np.cumsum(col_forced >= 0).astype(np.int64)
    work = len(g.t) * len(g.u) * len(steps) * 2 * steps[-1, 0]  # ~2·neighbourhood pieces
    with CancelFlag(cancel, watch=work >= WATCH_MIN_WORK) as flag:
        fill_forced(g.t, g.u, g.gram, g.a_sum, g.b_sum, stencil, odd_t, odd_u, lm.marks,
                    lm.flags, row_forced, col_forced, row_bar, col_bar, limits.lo, limits.hi,
                    flag.array, H, pred)
        flag.check()
    return H, pred


def solve_dp(t: np.ndarray, u: np.ndarray, q0: np.ndarray, q1: np.ndarray, *,
             neighborhood: int = 7, landmarks: LandmarkTerm | None = None,
             hard_pairs: np.ndarray | None = None,
             p0: np.ndarray | None = None, p1: np.ndarray | None = None,
             guide: tuple[np.ndarray, np.ndarray] | None = None,
             band: int = 0, cancel=None, exact: bool = False,
             parallel: bool | None = None) -> DPResult:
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
    cancel : object with ``is_set()``, optional
        Polled while the grid is filled (a fill stops within about 0.02 s of it being set);
        when set, :class:`~morph_app.core.errors.Cancelled` is raised.
    exact : bool
        Always search the full grid (no band, even with a guide). Otherwise uniform grids of
        at least ``MULTIRES_MIN_NODES`` nodes each, without hard pairs or a guide, are solved
        coarse to fine (:mod:`multires`), with the full grid as the fallback where the
        band binds.
    parallel : bool, optional
        Fill full uniform grids on all cores (True), on the calling thread only (False, for
        previews and work already spread over processes), or by size (None: from about
        10 ms of work).

    Returns
    -------
    DPResult
    """
    check = CancelFlag(cancel, watch=False).check
    check()
    g = prepare_curves(t, u, q0, q1, p0, p1)
    steps = step_set(neighborhood)
    if len(steps) > np.iinfo(np.int16).max:
        raise InternalError(f"{len(steps)} steps do not fit the int16 predecessor table")
    term = landmarks if landmarks is not None and landmarks.active else None
    have_points = p0 is not None and p1 is not None
    lm = prepare_landmarks(term, g, steps, have_points)
    row_forced, col_forced = hard_nodes(g, hard_pairs)
    band_bound = False
    if is_uniform(g.t) and is_uniform(g.u) and not np.any(row_forced >= 0):
        full = Band.full(len(g.t), len(g.u))
        limits = full
        if exact:
            pass  # the full grid, whatever else was asked
        elif guide is not None and band > 0:
            limits = band_around(g.t, g.u, guide, int(band))
        elif guide is None and min(len(g.t), len(g.u)) >= MULTIRES_MIN_NODES:
            limits = coarse_band(g.t, g.u, g.q0, g.q1, g.p0, g.p1, neighborhood=neighborhood,
                                 term=term, have_points=have_points, cancel=cancel,
                                 parallel=parallel)
        if limits is full:
            check_fits(full, "full DP grid" + (" (exact=True)" if exact else ""))
        table = _fill_uniform(g, neighborhood, lm, limits, parallel, cancel)
        ii, jj = table.path(steps)
        if limits is not full and path_touches_band(ii, jj, limits, len(g.u)):
            band_bound = True
            check_fits(full, "full DP grid (the band bound)")
            del table  # its memory back before the full grid's
            table = _fill_uniform(g, neighborhood, lm, full, parallel, cancel)
            ii, jj = table.path(steps)
        cost = table.cost
    else:
        g = prepare_grids(g.t, g.u, g.q0, g.q1, g.p0, g.p1, check)
        # hard pairs: only the rectangles between consecutive forced nodes hold finite cells
        forced = Band(*forced_limits(row_forced, col_forced))
        limits = forced
        guided = None
        if guide is not None and band > 0 and not exact:
            guided = band_around(g.t, g.u, guide, int(band))
            limits = Band(np.maximum(forced.lo, guided.lo), np.minimum(forced.hi, guided.hi))
        H, pred = _fill_general(g, neighborhood, steps, lm, row_forced, col_forced, limits,
                                cancel, check)
        # the guide's edges bind, not the rectangles' (those are the hard constraints)
        if guided is not None and touches_band(pred, steps, guided):
            band_bound = True
            H, pred = _fill_general(g, neighborhood, steps, lm, row_forced, col_forced,
                                    forced, cancel, check)
        ii, jj = backtrack(pred, steps)
        cost = float(H[-1, -1])
    if len(ii) == 0:
        raise InputError(
            "no admissible warp: the hard landmarks cannot be honoured with this neighbourhood "
            "(try a larger neighbourhood or more samples)"
        )
    return DPResult(t=g.t[ii], u=g.u[jj], cost=cost, band_bound=band_bound)
