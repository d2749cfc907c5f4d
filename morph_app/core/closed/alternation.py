"""Procrustes and DP alternated in one compiled call (uniform grids, plane curves).

:meth:`~morph_app.core.closed.search.Level.alternate` improves a solved seed by turning the
target to the path's Procrustes rotation and solving the DP again in a band around the path,
while a round gains. From Python each round is about ten numpy and numba calls around a
banded fill of a few tenths of a millisecond (on a closed MPEG-7 pair at N = 100 that
overhead was about as long as the fills); :func:`alternate_lean` runs the whole loop in one
kernel: the path's cross-covariance (:func:`~morph_app.core.dp.pieces.path_cross`), its
rotation, the turned target, the band around the path and the lean DP's own compiled solve
(:func:`~morph_app.core.dp.lean.band_solve`: Gram matrix, prefix sums, fused fill, path
and, where the path touches the band, the full grid).

The target is turned by :func:`~morph_app.core.rotation.rotate_rows`, as the search's
Python side turns it (:func:`~morph_app.core.rotation.turned`), so both routes compute the
same numbers.

It serves plane curves (``d = 2``: the rotation in closed form, as
:func:`~morph_app.core.rotation.kabsch`) without a landmark term, on grids whose full fill
the lean DP takes itself; everything else alternates in Python.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..dp.band import band_rows
from ..dp.kernel_tier import links_fused_fill, quick
from ..dp.lean import LeanDP, band_solve
from ..dp.multires import MULTIRES_MIN_NODES
from ..dp.pieces import path_cross
from ..errors import InternalError
from ..kernel_cache import njit
from ..rotation import plane_rotation, rotate_rows
from ..tolerances import COST_TIE, ROTATION_SAME

__all__ = ["ENDED_ABOVE", "ENDED_ROUNDS", "ENDED_SETTLED", "ENDED_STILL", "Alternated",
           "PlaneSolve", "alternate_lean", "alternate_plane", "alternate_rounds",
           "plane_alternation_fits", "solve_plane", "solve_plane_many", "solve_then_alternate"]

#: how an alternation ended: no round gained (or the rotation stood still)
ENDED_STILL = 0
#: the last round gained less than ``settle`` of the value
ENDED_SETTLED = 1
#: the rounds ran out while it still gained
ENDED_ROUNDS = 2
#: no round ran: the first DP's value was above the target's ``tops`` limit
ENDED_ABOVE = 3


@links_fused_fill
@njit(cache=True, nogil=True)
def alternate_lean(t, u, q0, a_sum, du, q1, stencil, marks, flags, band_width, rows, cols,
                   rot, cost, rounds, settle, cost_tie, rot_same, flag, gram, H, pred):
    """:func:`alternate_rounds` called from Python (kernels call that one: see
    :func:`~morph_app.core.dp.lean.solve_in_band` on why a kernel is not both)."""
    return alternate_rounds(t, u, q0, a_sum, du, q1, stencil, marks, flags, band_width, rows,
                            cols, rot, cost, rounds, settle, cost_tie, rot_same, flag, gram, H,
                            pred)


@njit(cache=True, nogil=True)
def alternate_rounds(t, u, q0, a_sum, du, q1, stencil, marks, flags, band_width, rows, cols,
                     rot, cost, rounds, settle, cost_tie, rot_same, flag, gram, H, pred):
    """Alternate Procrustes and DP from the solved path ``rows``, ``cols`` (node indices).

    Each round: the path's rotation of the target; nothing more when it equals ``rot`` to
    ``rot_same``; else the DP of the turned target in a band of ``band_width`` samples
    around the path (the full grid where its path touches the band, or where ``band_width``
    is 0); nothing more unless it beats ``cost`` by ``cost_tie``; it ends once a round gains
    at most ``settle`` of the value.

    Parameters
    ----------
    t, u : (M + 1,), (N + 1,) arrays
        Uniform grids; ``q0`` (M, 2) the source SRV, ``a_sum`` (M + 1,) its prefix sums,
        ``du`` (N,) the target spacings, ``q1`` (N, 2) the unturned target SRV.
    stencil, marks, flags
        The lean DP's stencil and its (empty) landmark arrays.
    rows, cols : (P,) int arrays
        The solved path; ``rot`` (2, 2) its rotation, ``cost`` its value.
    gram, H, pred
        Work tables (M, N), (M + 1, N + 1), (M + 1, N + 1).

    Returns
    -------
    rows, cols : (P',) int arrays
    rot : (2, 2) array
    cost : float
    ended : int
        ``ENDED_STILL``, ``ENDED_SETTLED`` or ``ENDED_ROUNDS``.
    solves : int
        DPs run.
    """
    m_nodes = t.shape[0]
    n_nodes = u.shape[0]
    cur_rot = rot.copy()
    new_rot = np.empty((2, 2))
    cross = np.empty((2, 2))
    q1r = np.empty_like(q1)
    lo = np.empty(m_nodes, dtype=np.int64)
    hi = np.empty(m_nodes, dtype=np.int64)
    full_lo = np.zeros(m_nodes, dtype=np.int64)
    full_hi = np.full(m_nodes, n_nodes - 1, dtype=np.int64)
    ended = ENDED_ROUNDS
    solves = 0
    for _ in range(rounds):
        path_cross(t, u, q0, q1, rows, cols, cross)
        plane_rotation(cross, new_rot)
        moved = 0.0
        for a in range(2):
            for c in range(2):
                moved = max(moved, abs(new_rot[a, c] - cur_rot[a, c]))
        if moved <= rot_same:
            return rows, cols, cur_rot, cost, ENDED_STILL, solves
        rotate_rows(q1, new_rot, q1r)
        solves += 1
        if band_width > 0:
            band_rows(t, u, t[rows], u[cols], band_width, lo, hi)
            new_cost, new_rows, new_cols, _ = band_solve(
                t, u, q0, a_sum, du, q1r, stencil, marks, flags, lo, hi, True, flag, gram, H,
                pred)
        else:
            new_cost, new_rows, new_cols, _ = band_solve(
                t, u, q0, a_sum, du, q1r, stencil, marks, flags, full_lo, full_hi, False, flag,
                gram, H, pred)
        if new_rows.shape[0] == 0 or new_cost >= cost - cost_tie:
            return rows, cols, cur_rot, cost, ENDED_STILL, solves
        settled = cost - new_cost <= settle * max(new_cost, 1e-12)
        rows, cols, cost = new_rows, new_cols, new_cost
        cur_rot[:, :] = new_rot
        if settled:
            ended = ENDED_SETTLED
            break
    return rows, cols, cur_rot, cost, ended, solves


# -- the Python side ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Alternated:
    """Where :func:`alternate_plane` ended.

    Attributes
    ----------
    rows, cols : (P,) int arrays
        The path's node indices on the lean DP's grids.
    rotation : (2, 2) array
    cost : float
    ended : int
        ``ENDED_STILL`` (no round gained, or the rotation stood still), ``ENDED_SETTLED``
        (the last round gained less than ``settle``) or ``ENDED_ROUNDS``.
    solves : int
        DPs run.
    """

    rows: np.ndarray
    cols: np.ndarray
    rotation: np.ndarray
    cost: float
    ended: int
    solves: int


def plane_alternation_fits(lean: LeanDP | None, dim: int, banded: bool, exact: bool) -> bool:
    """Whether :func:`alternate_plane` solves what the lean DP would: plane curves, the fused
    fill (not the first run's quick tier), and every DP of the loop a lean one (a band, or
    the full grid where the lean DP fills it in full rather than coarse to fine)."""
    if lean is None or dim != 2 or quick() or not lean.fills_full_grid():
        return False
    return banded or exact or min(len(lean.t), len(lean.u)) < MULTIRES_MIN_NODES


def alternate_plane(lean: LeanDP, q1: np.ndarray, rows: np.ndarray, cols: np.ndarray,
                    rot: np.ndarray, cost: float, rounds: int, settle: float,
                    band_width: int) -> Alternated:
    """:func:`alternate_lean` on the lean DP's grids and tables.

    Parameters
    ----------
    lean : LeanDP
        The level's prepared DP (source side, stencil, tables).
    q1 : (N, 2) array
        The unturned target SRV on ``lean.u``.
    rows, cols : (P,) int arrays
        The solved path's node indices; ``rot`` (2, 2) its rotation, ``cost`` its value.
    rounds : int
        Alternations at most.
    settle : float
        A round gaining at most this share of the value ends the loop.
    band_width : int
        Band half-width around the path (0: the full grid).

    Returns
    -------
    Alternated
    """
    gram, table, pred = lean.gram, lean.H, lean.pred
    marks = lean.no_marks
    got = alternate_lean(lean.t, lean.u, lean.q0, lean.a_sum, lean.du,
                         np.ascontiguousarray(q1, dtype=float), lean.stencil, marks.marks,
                         marks.flags, int(band_width), np.ascontiguousarray(rows, dtype=np.int64),
                         np.ascontiguousarray(cols, dtype=np.int64),
                         np.ascontiguousarray(rot, dtype=float), float(cost), int(rounds),
                         float(settle), COST_TIE, ROTATION_SAME, lean.flag, gram, table, pred)
    out_rows, out_cols, out_rot, out_cost, ended, solves = got
    return Alternated(rows=out_rows, cols=out_cols, rotation=out_rot, cost=float(out_cost),
                      ended=int(ended), solves=int(solves))


@links_fused_fill
@njit(cache=True, nogil=True)
def solve_then_alternate(t, u, q0, a_sum, du, q1s, stencil, marks, flags, los, his, banded,
                         band_width, rots, tops, rounds, settle, cost_tie, rot_same, flag,
                         gram, H, pred):
    """For each target ``b`` of ``q1s`` (B, N, 2): the DP of it turned by ``rots[b]`` within
    ``los[b]``/``his[b]`` (the full grid where its path touches a ``banded[b]`` limit), then
    :func:`alternate_rounds` from it where its value is at most ``tops[b]`` (else no round,
    ``ENDED_ABOVE``). One compiled call for a whole
    :meth:`~morph_app.core.closed.search.Level.solve` (B = 1), or for every seed of a
    screen's round.

    Returns per target, paths padded to ``M + N + 1`` nodes: the first DP's ``rows0``,
    ``cols0``, ``len0``, ``cost0``, ``bound0``, and :func:`alternate_rounds`'s ``rows``,
    ``cols``, ``lens``, ``rot``, ``cost``, ``ended``, ``solves`` (the first DP included).
    Targets after a set ``flag`` are left with ``len0`` 0.
    """
    count = q1s.shape[0]
    width = t.shape[0] + u.shape[0] - 1
    rows0 = np.zeros((count, width), dtype=np.int64)
    cols0 = np.zeros((count, width), dtype=np.int64)
    len0 = np.zeros(count, dtype=np.int64)
    cost0 = np.full(count, np.inf)
    bound0 = np.zeros(count, dtype=np.bool_)
    rows_out = np.zeros((count, width), dtype=np.int64)
    cols_out = np.zeros((count, width), dtype=np.int64)
    lens = np.zeros(count, dtype=np.int64)
    rot_out = np.zeros((count, 2, 2))
    cost_out = np.full(count, np.inf)
    ended_out = np.zeros(count, dtype=np.int64)
    solves_out = np.zeros(count, dtype=np.int64)
    q1r = np.empty_like(q1s[0])
    for b in range(count):
        if flag[0] != 0:
            break
        rotate_rows(q1s[b], rots[b], q1r)
        cost, rows, cols, bound = band_solve(t, u, q0, a_sum, du, q1r, stencil, marks, flags,
                                             los[b], his[b], banded[b], flag, gram, H, pred)
        cost0[b] = cost
        bound0[b] = bound
        len0[b] = rows.shape[0]
        # element by element: a slice assignment compiles numba's shape-error formatting
        for k in range(rows.shape[0]):
            rows0[b, k] = rows[k]
            cols0[b, k] = cols[k]
        if cost > tops[b]:
            rot = rots[b]
            ended = ENDED_ABOVE
            solves = 0
        else:
            rows, cols, rot, cost, ended, solves = alternate_rounds(
                t, u, q0, a_sum, du, q1s[b], stencil, marks, flags, band_width, rows, cols,
                rots[b], cost, rounds, settle, cost_tie, rot_same, flag, gram, H, pred)
        lens[b] = rows.shape[0]
        for k in range(rows.shape[0]):
            rows_out[b, k] = rows[k]
            cols_out[b, k] = cols[k]
        for a in range(2):
            for c in range(2):
                rot_out[b, a, c] = rot[a, c]
        cost_out[b] = cost
        ended_out[b] = ended
        solves_out[b] = solves + 1
    return (rows0, cols0, len0, cost0, bound0, rows_out, cols_out, lens, rot_out, cost_out,
            ended_out, solves_out)


@dataclass(frozen=True)
class PlaneSolve:
    """What :func:`solve_plane` found: the first DP and the alternation after it.

    Attributes
    ----------
    rows, cols : (P,) int arrays
        The first DP's path (node indices); ``cost`` its value, ``band_bound`` whether its
        path touched the band (and the full grid was solved).
    alternated : Alternated
        Where the alternation from it ended (``solves`` counts the first DP too).
    """

    rows: np.ndarray
    cols: np.ndarray
    cost: float
    band_bound: bool
    alternated: Alternated


def solve_plane(lean: LeanDP, q1: np.ndarray, rot: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                banded: bool, rounds: int, settle: float, band_width: int) -> PlaneSolve:
    """:func:`solve_then_alternate` on the lean DP's grids and tables, for one target.

    Parameters
    ----------
    lean : LeanDP
    q1 : (N, 2) array
        The unturned target SRV on ``lean.u``; ``rot`` (2, 2) the first DP's rotation.
    lo, hi : (M + 1,) int arrays
        The first DP's column limits per row; ``banded`` whether they are a band (else the
        full grid).
    rounds, settle, band_width
        As for :func:`alternate_plane`.

    Returns
    -------
    PlaneSolve
    """
    return solve_plane_many(lean, np.asarray(q1)[None], np.asarray(rot)[None],
                            np.asarray(lo)[None], np.asarray(hi)[None], [banded], rounds,
                            settle, band_width)[0]


def solve_plane_many(lean: LeanDP, q1s: np.ndarray, rots: np.ndarray, los: np.ndarray,
                     his: np.ndarray, banded, rounds: int, settle: float,
                     band_width: int, tops=None) -> list[PlaneSolve]:
    """:func:`solve_plane` for ``B`` targets in one kernel call.

    Parameters
    ----------
    lean : LeanDP
    q1s : (B, N, 2) array
        Unturned target SRVs on ``lean.u``; ``rots`` (B, 2, 2) their first DPs' rotations.
    los, his : (B, M + 1) int arrays
        The first DPs' column limits; ``banded`` (B,) whether each is a band.
    rounds, settle, band_width
        As for :func:`alternate_plane`.
    tops : (B,) array, optional
        A target whose first DP's value is above its limit runs no round (``ENDED_ABOVE``;
        none: every target alternates).

    Returns
    -------
    list of PlaneSolve
    """
    marks = lean.no_marks
    tops = (np.full(len(q1s), np.inf) if tops is None
            else np.ascontiguousarray(tops, dtype=float))
    got = solve_then_alternate(
        lean.t, lean.u, lean.q0, lean.a_sum, lean.du, np.ascontiguousarray(q1s, dtype=float),
        lean.stencil, marks.marks, marks.flags, np.ascontiguousarray(los, dtype=np.int64),
        np.ascontiguousarray(his, dtype=np.int64), np.asarray(banded, dtype=np.bool_),
        int(band_width), np.ascontiguousarray(rots, dtype=float), tops, int(rounds),
        float(settle), COST_TIE, ROTATION_SAME, lean.flag, lean.gram, lean.H, lean.pred)
    rows0, cols0, len0, cost0, bound0, rows, cols, lens, rot, cost, ended, solves = got
    if np.any(len0 == 0):  # the lean DP's flag is its own: never set, so no path at all
        raise InternalError("no grid path on uniform grids without hard landmarks")
    # the scalars as Python numbers in one conversion each (a batch's results are read
    # dozens of times a pair)
    return [PlaneSolve(rows=rows0[b, :n0], cols=cols0[b, :n0], cost=c0, band_bound=b0,
                       alternated=Alternated(rows=rows[b, :n], cols=cols[b, :n], rotation=rot[b],
                                             cost=c, ended=e, solves=k))
            for b, (n0, c0, b0, n, c, e, k) in enumerate(zip(
                len0.tolist(), cost0.tolist(), bound0.tolist(), lens.tolist(), cost.tolist(),
                ended.tolist(), solves.tolist(), strict=True))]
