"""A lean forced-node DP for many solves of one source grid (closed curves, hard landmarks).

``solve_dp`` with ``hard_pairs`` prepares everything on every call (grids, forced nodes,
their rectangles, the common spacings, stencils, landmark arrays) and fills with
:func:`~morph_app.core.dp.kernels.fill_forced`; the closed search calls it hundreds of times
per match on small grids, where that preparation and the per-cell checks of the fill are
most of the time. :class:`ForcedDP` prepares the source once per grid and each roll of the
target once (:class:`ForcedTarget`: everything but the rotated SRV, which changes with each
Procrustes round), fills with :func:`~morph_app.core.dp.forced_fill.fill_forced_fast` (the
same table, bit for bit) and solves a batch of rolls in one kernel call
(:meth:`ForcedDP.solve_many`, :mod:`forced_many`). Each solve is ``solve_dp``'s forced
branch step by step: the same costs, paths and ``band_bound``
(``tests/core/test_closed_hard_batched.py``). A roll without interior forced nodes (pairs
only at the ends) goes to ``solve_dp`` itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import Cancelled, InputError, InternalError
from ..kernel_cache import njit
from ..landmarks import LandmarkTerm
from .band import Band, band_around, touches_band
from .cancel import CancelFlag
from .fill import WATCH_MIN_WORK
from .forced_fill import fill_forced_fast
from .forced_many import fill_forced_many
from .kernels import backtrack, gram_rows
from .prepare import (
    Grids,
    KernelLandmarks,
    common_spacing,
    forced_nodes,
    is_uniform,
    new_tables,
    prepare_grids,
    prepare_landmarks,
    stencils,
    step_set,
)
from .solve import DPResult, solve_dp

__all__ = ["ForcedDP", "ForcedTarget", "NO_WARP"]

#: solve_dp's message where the forced nodes leave no grid path
NO_WARP = ("no admissible warp: the hard landmarks cannot be honoured with this neighbourhood "
           "(try a larger neighbourhood or more samples)")
#: hard_nodes' message for a pair that joins an end to an interior node
END_TO_INTERIOR = "a hard landmark pairs an end point with an interior point"
#: Gram matrices up to this many cells are built in one piece (prepare_grids' block)
GRAM_BLOCK = 1 << 18
#: a batch is cut into chunks of about this much work (piece terms), cancel checked between
BATCH_WORK = WATCH_MIN_WORK


@njit(cache=True, nogil=True)
def forced_layout(rows, cols, m_nodes, u):
    """The forced nodes' arrays in one pass: ``hard_nodes``, ``forced_limits``, the running
    counts and ``common_spacing(u)``, the same values (integers, and ``u``'s middle segment
    width, an element of ``diff(u)``).

    Parameters
    ----------
    rows, cols : (H,) int64 arrays
        The pairs' node indices on the source grid (M + 1 nodes) and on ``u`` (N + 1,).
    m_nodes : int
    u : (N + 1,) array

    Returns
    -------
    ok : bool
        False where a pair joins an end of one grid to an interior node of the other.
    row_forced, row_bar, lo, hi : (M + 1,) int64 arrays
    col_forced, col_bar, odd_u : (N + 1,) int64 arrays
    hu : float
    """
    n_nodes = u.shape[0]
    row_forced = np.full(m_nodes, -1, dtype=np.int64)
    col_forced = np.full(n_nodes, -1, dtype=np.int64)
    lo = np.zeros(m_nodes, dtype=np.int64)
    hi = np.full(m_nodes, n_nodes - 1, dtype=np.int64)
    row_bar = np.zeros(m_nodes, dtype=np.int64)
    col_bar = np.zeros(n_nodes, dtype=np.int64)
    odd_u = np.zeros(n_nodes, dtype=np.int64)
    h = u[1:] - u[:-1]
    hu = np.partition(h, h.shape[0] // 2)[h.shape[0] // 2]
    for k in range(h.shape[0]):
        odd_u[k + 1] = odd_u[k] + (1 if abs(h[k] - hu) > 1e-12 else 0)
    last_r, last_c = m_nodes - 1, n_nodes - 1
    for p in range(rows.shape[0]):
        r, c = rows[p], cols[p]
        if r == 0 or r == last_r or c == 0 or c == last_c:
            if not ((r == 0 and c == 0) or (r == last_r and c == last_c)):
                return False, row_forced, row_bar, lo, hi, col_forced, col_bar, odd_u, hu
            continue
        row_forced[r] = c
        col_forced[c] = r
    count = 0
    for i in range(m_nodes):
        count += 1 if row_forced[i] >= 0 else 0
        row_bar[i] = count
    count = 0
    for j in range(n_nodes):
        count += 1 if col_forced[j] >= 0 else 0
        col_bar[j] = count
    # rectangles between consecutive forced nodes (forced_limits): row i after forced row
    # r_k, up to and including r_{k+1}, uses columns c_k + 1 .. c_{k+1}; none when out of order
    n_forced = row_bar[m_nodes - 1]
    r_ends = np.empty(n_forced + 2, dtype=np.int64)
    c_ends = np.empty(n_forced + 2, dtype=np.int64)
    r_ends[0], c_ends[0] = 0, 0
    q = 1
    for i in range(m_nodes):
        if row_forced[i] >= 0:
            r_ends[q], c_ends[q] = i, row_forced[i]
            if q > 1 and c_ends[q] <= c_ends[q - 1]:
                return True, row_forced, row_bar, lo, hi, col_forced, col_bar, odd_u, hu
            q += 1
    if n_forced == 0:
        return True, row_forced, row_bar, lo, hi, col_forced, col_bar, odd_u, hu
    r_ends[q], c_ends[q] = m_nodes - 1, n_nodes - 1
    arc = 0
    for i in range(1, m_nodes):
        while arc + 1 < n_forced + 1 and r_ends[arc + 1] < i:
            arc += 1
        lo[i] = c_ends[arc] + 1
        hi[i] = c_ends[arc + 1]
    return True, row_forced, row_bar, lo, hi, col_forced, col_bar, odd_u, hu


@dataclass(frozen=True)
class ForcedTarget:
    """One target grid's side of forced-node solves (fixed over the Procrustes rounds).

    Attributes
    ----------
    u : (N + 1,) array
        Target grid, the hard landmarks' targets among its nodes.
    p1 : (N + 1, d) array
        Unit-length target node positions.
    hard_pairs : (H, 2) array
        The pairs ``(s0, s1)`` relative to these grids.
    term : LandmarkTerm or None
        The active soft term relative to these grids.
    lm : KernelLandmarks
        Its arrays in the kernels' form.
    row_forced : (M + 1,) int array
        The column each row must use (-1: any); ``col_forced`` (N + 1,) likewise.
    col_forced : (N + 1,) int array
    row_bar, col_bar : (M + 1,), (N + 1,) int arrays
        Running counts of forced rows and columns.
    odd_u : (N + 1,) int array
        Running count of target segments off the common spacing.
    stencil : tuple
        The uniform stencil of the two common spacings.
    forced : Band
        The rectangles between consecutive forced nodes.
    plain : bool
        No interior forced node: ``solve_dp`` solves it (its uniform branch may apply).
    """

    u: np.ndarray
    p1: np.ndarray
    hard_pairs: np.ndarray
    term: LandmarkTerm | None
    lm: KernelLandmarks
    row_forced: np.ndarray
    col_forced: np.ndarray
    row_bar: np.ndarray
    col_bar: np.ndarray
    odd_u: np.ndarray
    stencil: tuple
    forced: Band
    plain: bool


class ForcedDP:
    """Repeated forced-node DP solves of one source against rolls of a target.

    Parameters
    ----------
    t : (M + 1,) array
        Source grid from 0 to 1 (the hard landmarks' sources among its nodes).
    q0 : (M, d) array
        Source SRV segments.
    p0 : (M + 1, d) array
        Unit-length source node positions.
    neighborhood : int
        Largest DP step.
    """

    def __init__(self, t: np.ndarray, q0: np.ndarray, p0: np.ndarray, neighborhood: int):
        self.t = np.ascontiguousarray(t, dtype=float)
        self.q0 = np.ascontiguousarray(q0, dtype=float)
        self.p0 = np.ascontiguousarray(p0, dtype=float)
        if self.q0.ndim != 2 or len(self.q0) != len(self.t) - 1 or self.p0.shape != (
                len(self.t), self.q0.shape[1]):
            raise InternalError(f"ForcedDP shapes do not fit: t {self.t.shape}, q0 "
                                f"{self.q0.shape}, p0 {self.p0.shape}")
        self.neighborhood = int(neighborhood)
        self.steps = step_set(self.neighborhood)
        if len(self.steps) > np.iinfo(np.int16).max:
            raise InternalError(f"{len(self.steps)} steps do not fit the int16 predecessor "
                                "table")
        # as prepare_grids computes it, so the sums are the same to the bit
        self.a_sum = np.concatenate([[0.0], np.cumsum(np.sum(self.q0 * self.q0, axis=1)
                                                      * np.diff(self.t))])
        self.ht, self.odd_t = common_spacing(self.t)
        self.t_uniform = is_uniform(self.t)
        self._row_cache: dict[bytes, np.ndarray] = {}

    def target(self, u: np.ndarray, p1: np.ndarray, hard_pairs: np.ndarray,
               term: LandmarkTerm | None = None) -> ForcedTarget:
        """Prepare the target side for solves against grid ``u``.

        Parameters
        ----------
        u : (N + 1,) array
            Target grid from 0 to 1.
        p1 : (N + 1, d) array
            Unit-length target node positions.
        hard_pairs : (H, 2) array
            Pairs ``(s0, s1)``, both grid nodes, in order.
        term : LandmarkTerm, optional
            Soft feature term relative to these grids.

        Returns
        -------
        ForcedTarget

        Raises
        ------
        InputError
            A pair joins an end of one grid to an interior node of the other.
        """
        u = np.ascontiguousarray(u, dtype=float)
        p1 = np.ascontiguousarray(p1, dtype=float)
        d = self.q0.shape[1]
        if p1.shape != (len(u), d):
            raise InternalError(f"target positions {p1.shape} do not fit a grid of {len(u)}")
        term = term if term is not None and term.active else None
        g = Grids(t=self.t, u=u, q0=self.q0, q1=np.zeros((len(u) - 1, d)), p0=self.p0, p1=p1,
                  gram=np.zeros((0, 0)), a_sum=self.a_sum, b_sum=self.a_sum)
        lm = prepare_landmarks(term, g, self.steps, True)
        hard_pairs = np.asarray(hard_pairs, dtype=float).reshape(-1, 2)
        ok, row_forced, row_bar, lo, hi, col_forced, col_bar, odd_u, hu = forced_layout(
            self._rows(hard_pairs[:, 0]), forced_nodes(u, hard_pairs[:, 1]), len(self.t), u)
        if not ok:
            raise InputError(END_TO_INTERIOR)
        plain = row_bar[-1] == 0 and self.t_uniform and is_uniform(u)
        return ForcedTarget(
            u=u, p1=p1, hard_pairs=hard_pairs, term=term, lm=lm, row_forced=row_forced,
            col_forced=col_forced, row_bar=row_bar, col_bar=col_bar, odd_u=odd_u,
            stencil=stencils(self.neighborhood, self.ht, float(hu)), forced=Band(lo, hi),
            plain=bool(plain))

    def _rows(self, s0: np.ndarray) -> np.ndarray:
        # the source nodes of the pairs: the same for every roll of one problem
        key = s0.tobytes()
        if key not in self._row_cache:
            self._row_cache = {key: forced_nodes(self.t, s0)}
        return self._row_cache[key]

    def _work(self, tgt: ForcedTarget) -> int:
        # solve_dp's estimate (about 2 · neighbourhood pieces per step), for its watcher
        return len(self.t) * len(tgt.u) * len(self.steps) * 2 * int(self.steps[-1, 0])

    def solve(self, tgt: ForcedTarget, q1: np.ndarray,
              guide: tuple[np.ndarray, np.ndarray] | None = None, band: int = 0,
              exact: bool = False, cancel=None) -> DPResult:
        """The optimal path through ``tgt``'s forced nodes, as ``solve_dp`` finds it.

        Parameters
        ----------
        tgt : ForcedTarget
        q1 : (N, d) array
            The (rotated) target SRV segments on ``tgt.u``.
        guide, band, exact, cancel
            As for :func:`~morph_app.core.dp.solve.solve_dp`.

        Returns
        -------
        DPResult
        """
        if tgt.plain:
            return solve_dp(self.t, tgt.u, self.q0, q1, neighborhood=self.neighborhood,
                            landmarks=tgt.term, hard_pairs=tgt.hard_pairs, p0=self.p0,
                            p1=tgt.p1, guide=guide, band=band, cancel=cancel, exact=exact)
        check = CancelFlag(cancel, watch=False).check
        check()
        g = self._grids(tgt, q1, check)
        limits = tgt.forced
        guided = None
        if guide is not None and band > 0 and not exact:
            guided = band_around(g.t, g.u, guide, int(band))
            limits = Band(np.maximum(tgt.forced.lo, guided.lo),
                          np.minimum(tgt.forced.hi, guided.hi))
        H, pred = self._fill(g, tgt, limits, cancel, check)
        band_bound = False
        # the guide's edges bind, not the rectangles' (those are the hard constraints)
        if guided is not None and touches_band(pred, self.steps, guided):
            band_bound = True
            H, pred = self._fill(g, tgt, tgt.forced, cancel, check)
        ii, jj = backtrack(pred, self.steps)
        if len(ii) == 0:
            raise InputError(NO_WARP)
        return DPResult(t=g.t[ii], u=g.u[jj], cost=float(H[-1, -1]), band_bound=band_bound)

    def _grids(self, tgt: ForcedTarget, q1: np.ndarray, check) -> Grids:
        """``prepare_grids`` with the source side kept: the same Gram matrix and sums."""
        q1 = np.ascontiguousarray(q1, dtype=float)
        n_seg = len(tgt.u) - 1
        if q1.shape != (n_seg, self.q0.shape[1]):
            raise InternalError(f"target SRV {q1.shape} does not fit a grid of {n_seg + 1}")
        if len(self.q0) * n_seg > GRAM_BLOCK:
            # large grids: built in blocks with a cancel check between them
            return prepare_grids(self.t, tgt.u, self.q0, q1, self.p0, tgt.p1, check)
        gram = np.empty((len(self.q0), n_seg))
        gram_rows(self.q0, q1, 0, len(self.q0), gram)
        b_sum = np.concatenate([[0.0], np.cumsum(np.sum(q1 * q1, axis=1) * np.diff(tgt.u))])
        return Grids(t=self.t, u=tgt.u, q0=self.q0, q1=q1, p0=self.p0, p1=tgt.p1, gram=gram,
                     a_sum=self.a_sum, b_sum=b_sum)

    def _fill(self, g: Grids, tgt: ForcedTarget, limits: Band, cancel, check):
        H, pred = new_tables(g, check)
        with CancelFlag(cancel, watch=self._work(tgt) >= WATCH_MIN_WORK) as flag:
            fill_forced_fast(g.t, g.u, g.gram, g.a_sum, g.b_sum, tgt.stencil, self.odd_t,
                             tgt.odd_u, tgt.lm.marks, tgt.lm.flags, tgt.row_forced,
                             tgt.col_forced, tgt.row_bar, tgt.col_bar, limits.lo, limits.hi,
                             flag.array, H, pred)
            flag.check()
        return H, pred

    def solve_many(self, tgts: list[ForcedTarget], q1s: list[np.ndarray],
                   cancel=None) -> list[DPResult]:
        """Solves without a guide against many targets, each as :meth:`solve` with
        ``exact=True``; the targets of one grid size in one kernel call.

        Parameters
        ----------
        tgts : list of ForcedTarget
            All with the same landmark kind and weight (one problem's rolls).
        q1s : list of (N_b, d) arrays
            The (rotated) target SRVs, one per target.
        cancel : object with ``is_set()``, optional
            Checked between chunks of about ``BATCH_WORK``.

        Returns
        -------
        list of DPResult, in the order of ``tgts``
        """
        if len(q1s) != len(tgts):
            raise InternalError(f"{len(tgts)} targets and {len(q1s)} SRVs")
        out: list[DPResult | None] = [None] * len(tgts)
        groups: dict[int, list[int]] = {}
        for b, tgt in enumerate(tgts):
            if tgt.plain or self._work(tgt) >= BATCH_WORK:
                out[b] = self.solve(tgt, q1s[b], exact=True, cancel=cancel)
            else:
                groups.setdefault(len(tgt.u), []).append(b)
        for members in groups.values():
            chunk = max(1, int(BATCH_WORK // self._work(tgts[members[0]])))
            for c0 in range(0, len(members), chunk):
                if cancel is not None and cancel.is_set():
                    raise Cancelled("the solve was cancelled")
                part = members[c0:c0 + chunk]
                for b, res in zip(part, self._many([tgts[b] for b in part],
                                                   [q1s[b] for b in part]), strict=True):
                    out[b] = res
        solved = [res for res in out if res is not None]
        if len(solved) != len(out):
            raise InternalError("a forced solve of the batch gave no result")
        return solved

    def _many(self, tgts: list[ForcedTarget], q1s: list[np.ndarray]) -> list[DPResult]:
        """One kernel call for targets on grids of one size."""
        count = len(tgts)
        n_nodes = len(tgts[0].u)
        m_nodes = len(self.t)
        d = self.q0.shape[1]
        stacked = np.ascontiguousarray(np.stack(q1s), dtype=float)
        if stacked.shape != (count, n_nodes - 1, d):
            raise InternalError(f"target SRVs {stacked.shape} do not fit grids of {n_nodes}")
        us = np.stack([tgt.u for tgt in tgts])
        # as prepare_grids computes them (LeanDP.solve_many stacks them the same way)
        b_sums = np.zeros((count, n_nodes))
        b_sums[:, 1:] = np.cumsum(np.sum(stacked * stacked, axis=2) * np.diff(us, axis=1), axis=1)
        first = tgts[0]
        steps, st_start, st_alpha, st_beta, _ = first.stencil
        marks = [tgt.lm.marks for tgt in tgts]
        flags = first.lm.flags
        if any(tgt.lm.flags != flags or len(tgt.lm.marks[0]) != len(first.lm.marks[0])
               for tgt in tgts):
            raise InternalError("a batch mixes landmark terms of different pairs or kinds")
        flag = np.zeros(1, dtype=np.uint8)
        costs = np.full(count, np.inf)
        path_i = np.zeros((count, m_nodes + n_nodes), dtype=np.int64)
        path_j = np.zeros((count, m_nodes + n_nodes), dtype=np.int64)
        lengths = np.zeros(count, dtype=np.int64)
        fill_forced_many(
            self.t, self.q0, self.a_sum, self.p0, self.odd_t, steps, st_start, st_alpha,
            st_beta, np.stack([tgt.stencil[4] for tgt in tgts]), us, stacked, b_sums,
            np.stack([tgt.p1 for tgt in tgts]), np.stack([tgt.odd_u for tgt in tgts]),
            first.lm.marks[0], np.stack([mk[1] for mk in marks]), first.lm.marks[4],
            np.stack([mk[5] for mk in marks]), np.stack([mk[6] for mk in marks]), flags,
            np.stack([tgt.row_forced for tgt in tgts]),
            np.stack([tgt.col_forced for tgt in tgts]),
            np.stack([tgt.row_bar for tgt in tgts]), np.stack([tgt.col_bar for tgt in tgts]),
            np.stack([tgt.forced.lo for tgt in tgts]), np.stack([tgt.forced.hi for tgt in tgts]),
            flag, np.empty((m_nodes - 1, n_nodes - 1)), np.empty((m_nodes, n_nodes)),
            np.empty((m_nodes, n_nodes), dtype=np.int16), costs, path_i, path_j, lengths)
        if np.any(lengths == 0):
            raise InputError(NO_WARP)
        return [DPResult(t=self.t[path_i[b, :lengths[b]]], u=us[b, path_j[b, :lengths[b]]],
                         cost=float(costs[b])) for b in range(count)]
