"""A lean DP entry for many small solves on one pair of uniform grids (the closed search).

:func:`dp.solve_dp` validates and prepares everything on every call (grids, stencils, tables,
a cancel watcher); on the grids of the closed-curve search (32–400 samples, hundreds of
solves per match) that overhead is most of the time. :class:`LeanDP` prepares once per
source grid — stencil, prefix sums, tables and Gram buffers reused — and fills only the
target's part per solve. It is the same solve: the same kernels in the same order, so the
same cost and path as ``solve_dp`` (``tests/core/test_dp_lean.py``). :meth:`LeanDP.solve_many`
solves a batch of targets on the full grid in one kernel call (:mod:`many`).

It runs the serial fill without a cancel watcher, so it takes only solves below
``WATCH_MIN_WORK`` (about 10 ms; the caller checks the cancel event between solves) and
hands anything larger, and unguided grids large enough for the coarse-to-fine pass, to
``solve_dp``.
"""

from __future__ import annotations

import numpy as np

from ..errors import Cancelled, InternalError
from ..kernel_cache import njit
from ..landmarks import LandmarkTerm
from .band import Band, band_around, band_around_shifted, on_band_edge, path_touches_band
from .fill import PARALLEL_MIN_WORK, WATCH_MIN_WORK
from .kernel_tier import quick, uniform_fill
from .kernels import backtrack, gram_rows, prefix_norms
from .kernels_narrow import fill_narrow
from .many import fill_many
from .multires import MULTIRES_MIN_NODES
from .prepare import Grids, is_uniform, prepare_landmarks, stencils
from .solve import DPResult, solve_dp

__all__ = ["LeanDP", "band_solve", "solve_in_band"]

#: above this work (piece terms summed) a solve goes to ``solve_dp`` (watcher, all cores)
LEAN_MAX_WORK = min(WATCH_MIN_WORK, PARALLEL_MIN_WORK)


# not among the kernels the quick tier waits for (kernel_tier.links_fused_fill): plane closed
# solves call it inlined in the compiled alternation; alone it serves rarer ones (no free
# rotation, 3-D curves), whose first call off the quick tier may compile it
@njit(cache=True, nogil=True)
def solve_in_band(t, u, q0, a_sum, du, q1, stencil, marks, flags, lo, hi, banded, flag, gram,
                  H, pred):
    """One lean solve without a landmark term: the Gram matrix and prefix sums of ``q1``
    (N, d), the fused fill within ``lo``/``hi`` and its path; where ``banded`` and that
    path touches the band, the full grid. Returns ``(cost, rows, cols, band_bound)``.

    Called from Python only; kernels call :func:`band_solve`. (Once, with a numba cache
    that held this kernel compiled as the alternation's callee, boxing its returned arrays
    for Python failed with "'descr' is NULL"; a kernel that is never both cannot.)
    """
    return band_solve(t, u, q0, a_sum, du, q1, stencil, marks, flags, lo, hi, banded, flag,
                      gram, H, pred)


@njit(cache=True, nogil=True)
def band_solve(t, u, q0, a_sum, du, q1, stencil, marks, flags, lo, hi, banded, flag, gram, H,
               pred):
    """:func:`solve_in_band` for kernels to call."""
    n_nodes = u.shape[0]
    gram_rows(q0, q1, np.int64(0), q0.shape[0], gram)
    b_sum = np.empty(n_nodes)
    prefix_norms(q1, du, b_sum)
    cost, rows, cols = _fill_path(t, u, gram, a_sum, b_sum, stencil, marks, flags, lo, hi,
                                  flag, H, pred)
    if not banded or (rows.shape[0] > 0 and not on_band_edge(rows, cols, lo, hi, n_nodes)):
        return cost, rows, cols, False
    full_lo = np.zeros(t.shape[0], dtype=np.int64)
    full_hi = np.full(t.shape[0], n_nodes - 1, dtype=np.int64)
    cost, rows, cols = _fill_path(t, u, gram, a_sum, b_sum, stencil, marks, flags, full_lo,
                                  full_hi, flag, H, pred)
    return cost, rows, cols, True


@njit(cache=True, nogil=True)
def _fill_path(t, u, gram, a_sum, b_sum, stencil, marks, flags, lo, hi, flag, H, pred):
    """One fill within ``lo``/``hi`` and its path: ``(cost, rows, cols)``; the straight-line
    narrow fill (:mod:`kernels_narrow`: ``fill_uniform``'s table bit for bit)."""
    H[:, :] = np.inf
    pred[:, :] = -1
    H[0, 0] = 0.0
    # typed constants, as in many.fill_many: literal ones would compile the fill again
    fill_narrow(t, u, gram, a_sum, b_sum, stencil, marks, flags, lo, hi, np.bool_(True), flag,
                H, pred, np.int64(1), t.shape[0], np.int64(0), u.shape[0])
    rows, cols = backtrack(pred, stencil[0])
    return H[t.shape[0] - 1, u.shape[0] - 1], rows, cols


class LeanDP:
    """Repeated DP solves of one source against targets on one uniform grid.

    Parameters
    ----------
    t : (M + 1,) array
        Uniform source grid from 0 to 1.
    q0 : (M, d) array
        Source SRV segments.
    p0 : (M + 1, d) array
        Unit-length source node positions.
    u : (N + 1,) array
        Uniform target grid from 0 to 1 (every target of :meth:`solve` lies on it).
    neighborhood : int
        Largest DP step.
    """

    def __init__(self, t: np.ndarray, q0: np.ndarray, p0: np.ndarray, u: np.ndarray,
                 neighborhood: int):
        self.t = np.ascontiguousarray(t, dtype=float)
        self.u = np.ascontiguousarray(u, dtype=float)
        self.q0 = np.ascontiguousarray(q0, dtype=float)
        self.p0 = np.ascontiguousarray(p0, dtype=float)
        if not (is_uniform(self.t) and is_uniform(self.u)) or len(self.q0) != len(self.t) - 1:
            raise InternalError("LeanDP needs uniform grids and one SRV row per segment")
        m, n = len(self.t), len(self.u)
        self.a_sum = np.concatenate([[0.0], np.cumsum(np.sum(self.q0 * self.q0, axis=1)
                                                      * np.diff(self.t))])
        self.du = np.diff(self.u)
        self.full = Band.full(m, n)
        self._set_steps(neighborhood)

    def with_steps(self, neighborhood: int) -> LeanDP:
        """The same grids and source with steps up to ``neighborhood``: the grids' checks
        and the source's sums are this one's (the closed search's proxy level beside its
        fine one)."""
        other = object.__new__(LeanDP)
        other.t, other.u, other.q0, other.p0 = self.t, self.u, self.q0, self.p0
        other.a_sum, other.du, other.full = self.a_sum, self.du, self.full
        other._set_steps(neighborhood)
        return other

    def _set_steps(self, neighborhood: int) -> None:
        """The stencil of steps up to ``neighborhood`` and what depends on it."""
        m, n = len(self.t), len(self.u)
        self.neighborhood = int(neighborhood)
        self.stencil = stencils(self.neighborhood, float(self.t[1] - self.t[0]),
                                float(self.u[1] - self.u[0]))
        self.steps = self.stencil[0]
        self.piece_work = len(self.stencil[2]) + 2 * len(self.steps)
        self.full_work = m * n * self.piece_work  # the full grid's cells times pieces
        self.flag = np.zeros(1, dtype=np.uint8)
        # Gram matrix and tables, allocated on the first lean solve and dropped before a
        # solve goes to solve_dp (which allocates its own: no doubled peak on large grids)
        self._buffers: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        d = self.q0.shape[1]
        self._no_marks = prepare_landmarks(None, Grids(
            t=self.t, u=self.u, q0=self.q0, q1=np.zeros((n - 1, d)), p0=self.p0,
            p1=np.zeros((n, d)), gram=np.zeros((0, 0)), a_sum=self.a_sum, b_sum=self.a_sum),
            self.steps, True)

    @property
    def no_marks(self):
        """The kernels' (empty) landmark arrays of a solve without a landmark term."""
        return self._no_marks

    def limits(self, guide: tuple[np.ndarray, np.ndarray] | None, band: int,
               exact: bool) -> Band | None:
        """The cells a solve with these arguments fills: the full grid when ``exact``, the
        band around ``guide`` when one is given with ``band > 0``, else the full grid, or
        None where ``solve_dp``'s coarse-to-fine pass takes the solve (large grids)."""
        if exact:
            return self.full  # whatever else was asked
        if guide is not None and band > 0:
            return band_around(self.t, self.u, guide, int(band))
        if min(len(self.t), len(self.u)) >= MULTIRES_MIN_NODES:
            return None
        return self.full

    def limits_near(self, gt: np.ndarray, gu: np.ndarray, shift: float, band: int,
                    exact: bool) -> Band:
        """:meth:`limits` for the guide ``(gt, running max of clip(gu + shift, 0, 1))``
        and ``band > 0`` (a neighbouring seed's warp, :func:`band_around_shifted`)."""
        if exact:
            return self.full
        return band_around_shifted(self.t, self.u, gt, gu, shift, int(band))

    def _work(self, limits: Band) -> int:
        # the full band's count is known (summing a band costs as much as a small solve's
        # Python)
        return self.full_work if limits is self.full else limits.cells() * self.piece_work

    def fills_full_grid(self) -> bool:
        """Whether a full-grid solve stays lean (below ``LEAN_MAX_WORK``; larger ones go to
        ``solve_dp``)."""
        return self.full_work < LEAN_MAX_WORK

    @property
    def gram(self) -> np.ndarray:
        return self._tables()[0]

    @property
    def H(self) -> np.ndarray:  # noqa: N802 - the paper's name for the value table
        return self._tables()[1]

    @property
    def pred(self) -> np.ndarray:
        return self._tables()[2]

    def _tables(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._buffers is None:
            m, n = len(self.t), len(self.u)
            self._buffers = (np.empty((m - 1, n - 1)), np.empty((m, n)),
                             np.empty((m, n), dtype=np.int16))
        return self._buffers

    def _grids(self, q1: np.ndarray, p1: np.ndarray) -> Grids:
        gram_rows(self.q0, q1, 0, len(self.q0), self.gram)
        b_sum = np.empty(len(self.u))
        prefix_norms(q1, self.du, b_sum)
        return Grids(t=self.t, u=self.u, q0=self.q0, q1=q1, p0=self.p0, p1=p1,
                     gram=self.gram, a_sum=self.a_sum, b_sum=b_sum)

    def _marks(self, term: LandmarkTerm | None, g: Grids):
        if term is not None:
            return prepare_landmarks(term, g, self.steps, True)
        return self._no_marks  # no term: the kernels read none of the landmark arrays

    def _fill(self, g: Grids, lm, band: Band) -> float:
        self.H.fill(np.inf)
        self.pred.fill(-1)
        self.H[0, 0] = 0.0
        kernel = uniform_fill()
        kernel(g.t, g.u, g.gram, g.a_sum, g.b_sum, self.stencil, lm.marks, lm.flags,
               band.lo, band.hi, True, self.flag, self.H, self.pred, 1, len(g.t), 0,
               len(g.u))
        return float(self.H[-1, -1])

    def solve(self, q1: np.ndarray, p1: np.ndarray, term: LandmarkTerm | None = None,
              guide: tuple[np.ndarray, np.ndarray] | None = None, band: int = 0,
              exact: bool = False, cancel=None) -> DPResult:
        """The optimal path against one target, as ``solve_dp`` with the same arguments.

        Parameters
        ----------
        q1 : (N, d) array
            The (rotated) target SRV segments on ``u``.
        p1 : (N + 1, d) array
            Unit-length target node positions.
        term : LandmarkTerm, optional
            Soft feature term relative to these grids.
        guide, band, exact
            As for :func:`~morph_app.core.dp.solve.solve_dp`.
        cancel : object with ``is_set()``, optional
            Passed on where the solve goes to ``solve_dp``; the lean fill itself is short
            and checks nothing (the caller checks between solves).

        Returns
        -------
        DPResult
        """
        q1 = np.ascontiguousarray(q1, dtype=float)
        p1 = np.ascontiguousarray(p1, dtype=float)
        term = term if term is not None and term.active else None
        limits = self.limits(guide, band, exact)
        if limits is None or self._work(limits) >= LEAN_MAX_WORK:
            return self._delegate(q1, p1, term, guide, band, exact, cancel)
        if term is None and not quick() and self.fills_full_grid():
            # one compiled call: Gram, prefix sums, the banded fill, its path and, where the
            # path touches the band, the full grid (the same kernels in the same order)
            cost, ii, jj, band_bound = solve_in_band(
                self.t, self.u, self.q0, self.a_sum, self.du, q1, self.stencil,
                self._no_marks.marks, self._no_marks.flags, limits.lo, limits.hi,
                limits is not self.full, self.flag, self.gram, self.H, self.pred)
            if len(ii) == 0:
                raise InternalError("no grid path on uniform grids without hard landmarks")
            return DPResult(t=self.t[ii], u=self.u[jj], cost=float(cost), band_bound=band_bound)
        g = self._grids(q1, p1)
        lm = self._marks(term, g)
        cost = self._fill(g, lm, limits)
        band_bound = False
        ii, jj = backtrack(self.pred, self.steps)
        if limits is not self.full and path_touches_band(ii, jj, limits, len(self.u)):
            band_bound = True
            if self.full_work >= LEAN_MAX_WORK:
                return self._delegate(q1, p1, term, None, 0, True, cancel, band_bound=True)
            cost = self._fill(g, lm, self.full)
            ii, jj = backtrack(self.pred, self.steps)
        if len(ii) == 0:
            raise InternalError("no grid path on uniform grids without hard landmarks")
        return DPResult(t=self.t[ii], u=self.u[jj], cost=cost, band_bound=band_bound)

    def _delegate(self, q1, p1, term, guide, band, exact, cancel,
                  band_bound: bool = False) -> DPResult:
        self._buffers = None
        res = solve_dp(self.t, self.u, self.q0, q1, neighborhood=self.neighborhood,
                       landmarks=term, p0=self.p0, p1=p1, guide=guide, band=band,
                       cancel=cancel, exact=exact)
        if band_bound and not res.band_bound:
            res = DPResult(t=res.t, u=res.u, cost=res.cost, band_bound=True)
        return res

    def solve_many(self, q1s: np.ndarray, p1s: np.ndarray,
                   terms: list[LandmarkTerm | None] | None = None, cancel=None) -> list[DPResult]:
        """Full-grid solves against ``B`` targets, each as :meth:`solve` with ``exact=True``.

        Parameters
        ----------
        q1s : (B, N, d) array
            The (rotated) target SRVs on ``u``.
        p1s : (B, N + 1, d) array
            Their unit-length node positions.
        terms : list of LandmarkTerm or None, optional
            One soft term per target (relative to its grid), all with the same ``s0``,
            weight and kind; None for none.
        cancel : object with ``is_set()``, optional
            Checked between chunks of at most ``LEAN_MAX_WORK`` of work.

        Returns
        -------
        list of DPResult
        """
        q1s = np.ascontiguousarray(q1s, dtype=float)
        p1s = np.ascontiguousarray(p1s, dtype=float)
        count = len(q1s)
        terms = [None] * count if terms is None else list(terms)
        if p1s.shape[:1] != (count,) or len(terms) != count:
            raise InternalError(f"{count} targets, {len(p1s)} positions, {len(terms)} terms")
        work = self.full_work
        chunk = max(1, int(LEAN_MAX_WORK // work))
        out: list[DPResult] = []
        for c0 in range(0, count, chunk):
            if cancel is not None and cancel.is_set():
                raise Cancelled("the solve was cancelled")
            sl = slice(c0, min(count, c0 + chunk))
            if work >= LEAN_MAX_WORK:
                out.append(self.solve(q1s[c0], p1s[c0], term=terms[c0], exact=True,
                                      cancel=cancel))
                continue
            out.extend(self._many(q1s[sl], p1s[sl], terms[sl]))
        return out

    def _many(self, q1s: np.ndarray, p1s: np.ndarray, terms: list) -> list[DPResult]:
        if quick():
            return [self._one_of_many(q1, p1, term) for q1, p1, term in
                    zip(q1s, p1s, terms, strict=True)]
        count, n_seg, d = q1s.shape
        b_sums = np.zeros((count, n_seg + 1))
        b_sums[:, 1:] = np.cumsum(np.sum(q1s * q1s, axis=2) * self.du, axis=1)
        marks = self._many_marks(q1s, p1s, terms)
        lm_s0, s1s, ref0, ref1s, col_hits, flags = marks
        m_nodes, n_nodes = len(self.t), len(self.u)
        costs = np.full(count, np.inf)
        path_i = np.zeros((count, m_nodes + n_nodes), dtype=np.int64)
        path_j = np.zeros((count, m_nodes + n_nodes), dtype=np.int64)
        lengths = np.zeros(count, dtype=np.int64)
        fill_many(self.t, self.u, self.q0, self.a_sum, q1s, b_sums, self.stencil, lm_s0, s1s,
                  self.p0, p1s, ref0, ref1s, col_hits, flags, self.full.lo, self.full.hi,
                  self.flag, self.gram, self.H, self.pred, costs, path_i, path_j, lengths)
        if np.any(lengths == 0):
            raise InternalError("no grid path on uniform grids without hard landmarks")
        return [DPResult(t=self.t[path_i[b, :lengths[b]]], u=self.u[path_j[b, :lengths[b]]],
                         cost=float(costs[b])) for b in range(count)]

    def _one_of_many(self, q1: np.ndarray, p1: np.ndarray, term) -> DPResult:
        """One target of :meth:`_many` through the buffered fill (the quick tier,
        :mod:`kernel_tier`): the same path and cost as ``fill_many``'s."""
        g = self._grids(q1, p1)
        cost = self._fill(g, self._marks(term if term is not None and term.active else None,
                                         g), self.full)
        ii, jj = backtrack(self.pred, self.steps)
        if len(ii) == 0:
            raise InternalError("no grid path on uniform grids without hard landmarks")
        return DPResult(t=self.t[ii], u=self.u[jj], cost=cost)

    def _many_marks(self, q1s, p1s, terms):
        """The kernels' landmark arrays stacked over the batch (one shared ``s0``)."""
        count, _, d = q1s.shape
        active = [term is not None and term.active for term in terms]
        if not any(active):
            empty = np.zeros(0)
            return (empty, np.zeros((count, 0)), np.zeros((0, d)), np.zeros((count, 0, d)),
                    np.zeros((count, len(self.steps), len(self.u)), dtype=np.bool_),
                    (0.0, False, False, False))
        if not all(active):
            raise InternalError("a batch mixes solves with and without a landmark term")
        per = [prepare_landmarks(term, Grids(t=self.t, u=self.u, q0=self.q0, q1=q1s[b],
                                             p0=self.p0, p1=p1s[b], gram=self.gram,
                                             a_sum=self.a_sum, b_sum=self.a_sum),
                                 self.steps, True)
               for b, term in enumerate(terms)]
        first = per[0]
        if any(lm.flags != first.flags or not np.array_equal(lm.marks[0], first.marks[0])
               for lm in per):
            raise InternalError("a batch mixes landmark terms of different pairs or kinds")
        return (first.marks[0], np.stack([lm.marks[1] for lm in per]), first.marks[4],
                np.stack([lm.marks[5] for lm in per]), np.stack([lm.marks[6] for lm in per]),
                first.flags)
