"""What each landmark pair costs: a leave-one-out audit of the functional (issue 20).

For pairs ``P = {p_1, …, p_L}`` and fixed solver settings, pair ``i`` *costs*
``cost_i = E*(P) − E*(P ∖ {p_i})``: how much the optimal value of the functional
(docs/design.md §2, paper eq. 21/22) rises because the pair is there. A pair is judged
*contradictory* against the shapes alone: the purely elastic match ``E*(∅)`` and the pair
on its own ``E*({p_i})``.
The solves are independent, so they run on threads (the numba kernels release the GIL);
identical landmark sets (for two pairs, "all but one" is "the other alone") are solved once.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .energy import landmark_energy
from .landmarks import LandmarkTerm, as_landmark_array, circle_residual, landmark_label
from .match import match
from .options import LandmarkMode, Method, SolveOptions, check_int, resolve_options
from .problem import as_curve
from .sampling import matching_grid, sample_for_matching

if TYPE_CHECKING:  # the result type only annotates here
    from .match import MatchResult

__all__ = ["PairAudit", "LandmarkAudit", "audit_landmarks", "cost_tolerance",
           "CONTRADICTION_RESIDUAL", "CONTRADICTION_COST_RATIO"]

# The contradiction rule (see ``audit_landmarks``). Both are free of λ's units: a distance in
# reference parameter (a fraction of the curve) and a ratio of energies.
CONTRADICTION_RESIDUAL = 0.05
CONTRADICTION_COST_RATIO = 0.5
# A residual below this many grid spacings is the grid's resolution, not a disagreement.
_GRID_STEPS = 2.0
# λ·r² below this (times 1 + λ) is rounding: the pair is met (|r| ≲ 1e-7).
_ROUNDOFF = 1e-14
# Bounds between solves are exact up to rounding of the evaluator (relative).
_BOUND_SLACK = 1e-9
# More threads than this gain nothing on a laptop and multiply memory.
_MAX_JOBS = 64


@dataclass(frozen=True)
class PairAudit:
    """One row of a :class:`LandmarkAudit`: what one landmark pair does to the match.

    Attributes
    ----------
    index : int
        Position of the pair in the list given (0-based).
    s0, s1 : float
        The pair: φ(s0) should be s1.
    cost : float
        ``E*(all pairs) − E*(all pairs but this one)``, same settings, never negative: with
        soft landmarks each side is the best of the solves that bound it (see
        :func:`audit_landmarks`), with hard ones a negative difference is shown as 0
        (``clamped``); a difference within :func:`cost_tolerance` is exactly 0.
    residual : float
        ``|φ(s0) − s1|`` in the full solve (on the circle for closed curves).
    share : float
        The pair's fraction of the landmark term of the full solve, in [0, 1] (0 for every
        pair when that term is 0, as with hard landmarks or λ = 0).
    landmark : float
        The pair's part of the landmark term itself (``share × landmark_energy``).
    energy_without : float
        ``E*(all pairs but this one)``.
    residual_without : float
        ``|φ(s0) − s1|`` in the solve without this pair: where the shapes and the other pairs
        would send ``s0``.
    residual_free : float
        ``|φ(s0) − s1|`` in the purely elastic match (no pairs): where the shapes alone
        send ``s0``.
    cost_alone : float
        ``E*({this pair}) − E*(∅)``: what the pair costs on its own.
    contradictory : bool
        The rule of :func:`audit_landmarks`.
    clamped : bool
        The difference came out negative (a solve missed its optimum; hard landmarks) and
        ``cost`` shows 0 instead (a warning says so).
    """

    index: int
    s0: float
    s1: float
    cost: float
    residual: float
    share: float
    landmark: float
    energy_without: float
    residual_without: float
    residual_free: float
    cost_alone: float
    contradictory: bool
    clamped: bool = False

    def as_dict(self) -> dict:
        """JSON scalars."""
        return {"index": self.index, "s0": self.s0, "s1": self.s1, "cost": self.cost,
                "residual": self.residual, "share": self.share, "landmark": self.landmark,
                "energy_without": self.energy_without,
                "residual_without": self.residual_without,
                "residual_free": self.residual_free, "cost_alone": self.cost_alone,
                "contradictory": self.contradictory, "clamped": self.clamped}


@dataclass(frozen=True)
class LandmarkAudit:
    """What :func:`audit_landmarks` returns: one row per pair, in the order given.

    Attributes
    ----------
    rows : tuple of PairAudit
    energy : float
        Optimal energy with all pairs.
    elastic_energy, landmark_energy : float
        Its two parts.
    free_energy : float
        ``E*(∅)``, the optimal energy of the purely elastic match.
    residual_threshold : float
        The free residual above which a costly pair is contradictory (see the rule).
    cost_ratio_threshold : float
        The fraction of ``free_energy`` above which a far-off pair is contradictory.
    solves : int
        Solves actually run (identical landmark sets are solved once).
    seconds : float
        Wall time of the audit.
    warnings : tuple of str
        Solves that missed their optimum, found by bounds the solves give each other (soft
        landmarks): the full solve's warp is a candidate without pair ``i``, the solve
        without pair ``i`` a candidate with all pairs. The audit then uses the better warp
        on each side (so costs stay nonnegative); ``exact=True`` or a larger neighbourhood
        usually brings the solves themselves to it.
    cost_tolerance : float
        Energy differences within this are rounding or the solver's stopping tolerance
        (:func:`cost_tolerance`): such costs are 0.
    """

    rows: tuple[PairAudit, ...]
    energy: float
    elastic_energy: float
    landmark_energy: float
    free_energy: float
    residual_threshold: float
    cost_ratio_threshold: float
    solves: int
    seconds: float
    warnings: tuple[str, ...] = ()
    cost_tolerance: float = 0.0

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self):
        return iter(self.rows)

    def __getitem__(self, i) -> PairAudit:
        return self.rows[i]

    @property
    def costs(self) -> np.ndarray:
        """(L,) array of the pairs' costs."""
        return np.array([r.cost for r in self.rows], dtype=float)

    @property
    def contradictory(self) -> list[int]:
        """Indices of the pairs flagged contradictory."""
        return [r.index for r in self.rows if r.contradictory]

    def costliest(self) -> int | None:
        """Index of the pair with the largest cost (None without pairs)."""
        return int(np.argmax(self.costs)) if self.rows else None

    def as_dict(self) -> dict:
        """JSON-ready summary (the CLI's ``--audit``)."""
        return {"energy": self.energy, "elastic_energy": self.elastic_energy,
                "landmark_energy": self.landmark_energy, "free_energy": self.free_energy,
                "rule": {"residual_free_above": self.residual_threshold,
                         "cost_alone_above_free_energy_times": self.cost_ratio_threshold},
                "solves": self.solves, "seconds": self.seconds,
                "warnings": list(self.warnings),
                "pairs": [r.as_dict() for r in self.rows]}

    def table(self) -> str:
        """A plain-text table, one line per pair (letters a, b, c … as in the app)."""
        head = (f"{'pair':<5}{'s0':>8}{'s1':>8}{'cost':>11}{'residual':>10}{'share':>8}"
                f"{'free res':>10}{'alone':>11}  flag")
        lines = [head]
        for r in self.rows:
            flag = "contradictory" if r.contradictory else ""
            lines.append(f"{landmark_label(r.index):<5}{r.s0:>8.4f}{r.s1:>8.4f}{r.cost:>11.5f}"
                         f"{r.residual:>10.4f}{r.share:>8.1%}{r.residual_free:>10.4f}"
                         f"{r.cost_alone:>11.5f}  {flag}".rstrip())
        lines.append(f"energy {self.energy:.5f} (elastic {self.elastic_energy:.5f}, landmarks "
                     f"{self.landmark_energy:.5f}; no pairs {self.free_energy:.5f}); "
                     f"contradictory: free residual > {self.residual_threshold:.3g} and "
                     f"cost alone > {self.cost_ratio_threshold:g} × the no-pair energy")
        lines.extend(f"warning: {w}" for w in self.warnings)
        return "\n".join(lines)


def _target_params(pairs: np.ndarray, result: MatchResult) -> np.ndarray:
    """The pairs' ``s1`` in the parameters of the target the warp refers to."""
    s1 = pairs[:, 1]
    if not result.reversed:
        return s1
    return np.mod(1.0 - s1, 1.0) if result.closed else 1.0 - s1


def _residuals(pairs: np.ndarray, result: MatchResult) -> np.ndarray:
    s1 = _target_params(pairs, result)
    phi = result.warp(pairs[:, 0])
    r = circle_residual(phi, s1) if result.closed else phi - s1
    return np.abs(np.asarray(r, dtype=float))


def _pair_terms(pairs: np.ndarray, result: MatchResult, options: SolveOptions) -> np.ndarray:
    """Each pair's part of the landmark term at the full solve's warp, ``(L,)``."""
    if options.lam == 0.0 or len(pairs) == 0:
        return np.zeros(len(pairs))
    target = result.target.reversed() if result.reversed else result.target
    grid = matching_grid(options.n_samples, result.closed)
    src = sample_for_matching(result.source, grid)
    tgt = sample_for_matching(target, grid)
    s1 = _target_params(pairs, result)
    out = np.empty(len(pairs))
    for i in range(len(pairs)):
        term = LandmarkTerm(s0=pairs[i:i + 1, 0], s1=s1[i:i + 1], lam=options.lam,
                            kind=options.landmark_kind, symmetric=options.symmetric,
                            circular=result.closed)
        out[i] = landmark_energy(src, tgt, result.warp, term)
    return out


def audit_landmarks(source, target, landmarks, *, options: SolveOptions | None = None,
                    jobs: int | None = None, cancel=None, **settings) -> LandmarkAudit:
    """Audit landmark pairs: what each costs, how well it is met, whether it contradicts.

    Solves the match with all pairs, without each pair, with each pair alone and with no
    pairs (same settings, on threads; identical sets are solved once), and reports per pair
    ``cost = E*(all) − E*(all but it)``, its residual and its share of the landmark term in
    the full solve. With hard landmarks every solve keeps its pairs hard. With one pair its
    cost is against no pairs; with none the audit is empty (one solve gives ``energy``).

    **Contradiction rule.** A pair is *contradictory* when both

    1. ``residual_free > max(0.05, 2 / n_samples)``: the purely elastic match sends ``s0``
       more than a twentieth of the curve (and more than two grid spacings) away from
       ``s1`` — the pair asks for a correspondence the shapes do not offer; and
    2. ``cost_alone > 0.5 · E*(∅)``: on its own, the pair raises the optimal energy by more
       than half the energy of the purely elastic match — the shapes resist it (a pair that
       settles a near-tie of the elastic match moves the warp cheaply and is not flagged).

    **Costs are never negative.** With soft landmarks the elastic part of a warp's energy
    is the same in every one of these problems, so each solve bounds the others: the full
    problem's optimum is at most the lowest of the full solve and each solve without pair
    ``j`` scored with ``j``'s term added (the audit's ``energy`` is that lowest, and its
    residuals and shares are of that warp), and the problem without pair ``i`` is at most
    that energy minus pair ``i``'s term. Each cost is then at least the pair's own term, so
    at least 0. With hard landmarks no such bound is exact: a negative difference is shown
    as 0 and said so (``clamped``, a warning). A difference within :func:`cost_tolerance`
    is 0.

    Both tests compare the pair with the shapes alone, not with the other pairs (so a wrong
    pair is flagged even when another wrong pair makes it look consistent), and both are
    ratios — a fraction of the curve's parameter and a ratio of two optimal energies — so
    the rule does not change with λ's scale (the second tends to the pair's hard-landmark
    cost as λ grows) nor with the curves' size. On the paper's Fig. 4 it flags the wrong
    fingertip pairs and none of the right ones.

    Parameters
    ----------
    source, target : Curve or (N, d) array_like
        As for :func:`~morph_app.core.match.match`.
    landmarks : (L, 2) array_like
        Pairs ``(s0, s1)``, φ(s0) ≈ s1.
    options : SolveOptions, optional
        Solver settings; alternatively give them as keywords (those of ``match``).
    jobs : int, optional
        Threads for the solves (default: the CPU count, at most the number of solves).
    cancel : object with ``is_set()``, optional
        Passed to every solve; once set the audit raises ``Cancelled``.
    **settings
        Keyword settings of ``match`` (``lam``, ``method``, ``landmark_mode`` …), validated
        by :class:`SolveOptions` before any work.

    Returns
    -------
    LandmarkAudit
        ``rows[i]`` is the pair ``landmarks[i]``; ``table()`` and ``as_dict()`` for output.

    Raises
    ------
    InputError
        Bad settings, curves or landmarks (before any solve).

    Examples
    --------
    >>> import numpy as np, morph_app as ma
    >>> t = np.linspace(0, 1, 60)
    >>> a = ma.Curve(np.c_[t, np.sin(2 * np.pi * t)])
    >>> b = ma.Curve(np.c_[t, np.sin(2 * np.pi * t**2)])
    >>> audit = audit_landmarks(a, b, [(0.25, 0.5), (0.75, 0.2)], lam=10.0, n_samples=60)
    >>> audit.costliest()
    1
    """
    started = time.perf_counter()
    opts = resolve_options(options, settings)
    if opts.method is Method.AUTO:
        # the costs are differences of optima: the DP's (the default's polish is a local
        # descent, whose leave-one-out energies need not order as optima do)
        opts = opts.replace(method=Method.DP)
    pairs = as_landmark_array(landmarks)
    source, target = as_curve(source, "source"), as_curve(target, "target")
    if jobs is not None:
        jobs = check_int("jobs", jobs, 1, _MAX_JOBS)
    n = len(pairs)
    res_threshold = max(CONTRADICTION_RESIDUAL, _GRID_STEPS / opts.n_samples)

    def solve(key) -> MatchResult:
        return match(source, target, np.asarray(key, dtype=float).reshape(-1, 2),
                     options=opts, cancel=cancel)

    # every landmark set as a sorted tuple (the functional ignores the pairs' order)
    def key_of(subset) -> tuple:
        return tuple(sorted(map(tuple, np.asarray(subset).reshape(-1, 2).tolist())))

    full_key, none_key = key_of(pairs), ()
    without_keys = [key_of(np.delete(pairs, i, axis=0)) for i in range(n)]
    alone_keys = [key_of(pairs[i:i + 1]) for i in range(n)]
    # the full solve first, alone: it also loads every kernel before the threads start
    solved = {full_key: solve(full_key)}
    rest = [k for k in dict.fromkeys([*without_keys, *alone_keys, none_key])
            if k not in solved]
    if rest:
        workers = min(jobs or os.cpu_count() or 1, len(rest))
        with ThreadPoolExecutor(max_workers=workers) as pool:
            solved.update(zip(rest, pool.map(solve, rest), strict=True))
    full, free = solved[full_key], solved[none_key]
    soft = opts.landmark_mode is not LandmarkMode.HARD
    tol = cost_tolerance(opts, full.energy)
    # the best warp known for all pairs: the full solve's, or (soft landmarks) a solve
    # without pair j scored with pair j's term added, when that is lower (the full solve
    # then missed its optimum; the audit's numbers are those of the better warp)
    best, energy, elastic, updated_from = full, full.energy, full.elastic_energy, None
    with_terms = [float(_pair_terms(pairs[j:j + 1], solved[without_keys[j]], opts)[0])
                  if soft else 0.0 for j in range(n)]
    if soft:
        for j in range(n):
            loo = solved[without_keys[j]]
            if loo.energy + with_terms[j] < energy - tol:
                best, energy, updated_from = loo, loo.energy + with_terms[j], j
                elastic = loo.elastic_energy
    residual = _residuals(pairs, best)
    residual_free = _residuals(pairs, free)
    terms = _pair_terms(pairs, best, opts)
    terms[terms <= _ROUNDOFF * (1.0 + opts.lam)] = 0.0  # a met pair's rounding, not a share
    total = float(terms.sum())
    shares = terms / total if total > 0.0 else np.zeros(n)
    landmark_total = energy - elastic
    landmark = shares * landmark_total
    at_full = landmark if best is full else _pair_terms(pairs, full, opts)
    warnings = list(_missed_optima(pairs, full, solved, without_keys, at_full, opts))
    if updated_from is not None:
        warnings.insert(0, f"the full solve ended at {full.energy:.5f}; the warp of the solve "
                           f"without pair {landmark_label(updated_from)} reaches "
                           f"{energy:.5f} with every pair, so the audit uses that warp "
                           "(the full solve missed its optimum: try exact=True)")
    rows = []
    clamped_any = []
    for i in range(n):
        loo = solved[without_keys[i]]
        without = loo.energy
        if soft:  # the best warp without pair i's term is a candidate without pair i
            without = min(without, energy - float(landmark[i]))
        cost = energy - without
        clamped = False
        if abs(cost) <= tol:
            cost = 0.0  # below what the solver resolves: no cost at all
        elif cost < 0.0:  # hard landmarks: no bound to repair it with
            cost, clamped = 0.0, True
            clamped_any.append(landmark_label(i))
        # E*(∅) is at most the elastic part of the pair-alone warp, so this is >= 0 for
        # exact solves; within the tolerance (or below: a missed optimum) it is 0
        alone = solved[alone_keys[i]].energy - free.energy
        alone = 0.0 if alone <= tol else alone
        flagged = (residual_free[i] > res_threshold
                   and alone > CONTRADICTION_COST_RATIO * free.energy)
        rows.append(PairAudit(index=i, s0=float(pairs[i, 0]), s1=float(pairs[i, 1]),
                              cost=float(cost),
                              residual=float(residual[i]), share=float(shares[i]),
                              landmark=float(landmark[i]), energy_without=float(without),
                              residual_without=float(_residuals(pairs[i:i + 1], loo)[0]),
                              residual_free=float(residual_free[i]), cost_alone=float(alone),
                              contradictory=bool(flagged), clamped=clamped))
    if clamped_any:
        warnings.append(f"the solve without pair(s) {', '.join(clamped_any)} ended below the "
                        "full solve (one of them missed its optimum): their cost is shown as "
                        "0 (try exact=True)")
    return LandmarkAudit(rows=tuple(rows), energy=float(energy),
                         elastic_energy=float(elastic),
                         landmark_energy=float(landmark_total), free_energy=free.energy,
                         residual_threshold=res_threshold,
                         cost_ratio_threshold=CONTRADICTION_COST_RATIO,
                         solves=len(solved), seconds=time.perf_counter() - started,
                         warnings=tuple(dict.fromkeys(warnings)), cost_tolerance=tol)


def cost_tolerance(options: SolveOptions, energy: float) -> float:
    """The smallest energy difference the solver resolves at ``energy``: rounding
    (``1e-9`` relative) for the DP, the stopping tolerance ``tol`` (relative decrease) when
    gradient descent runs. Costs within it are reported as 0."""
    rel = max(_BOUND_SLACK, options.tol) if options.method is not Method.DP else _BOUND_SLACK
    return rel * (1.0 + abs(float(energy)))


def _missed_optima(pairs, full, solved, without_keys, landmark, opts) -> tuple[str, ...]:
    """Warnings where one solve's warp beats another's optimum on that one's problem.

    Soft landmarks only: the elastic part of a warp's energy is the same in every problem
    (same curves, grid and settings), so the full warp scores ``E(all) − its part for pair
    i`` without pair ``i``, and the warp without pair ``i`` scores its energy plus pair
    ``i``'s term with all pairs. Hard landmarks change the grid, so no such bound is exact.
    """
    if opts.landmark_mode is LandmarkMode.HARD:
        return ()
    out = []
    for i, key in enumerate(without_keys):
        loo = solved[key]
        tol = _BOUND_SLACK * (1.0 + abs(full.energy))
        bound = full.energy - landmark[i]
        if loo.energy > bound + tol:
            out.append(f"the solve without pair {landmark_label(i)} ended at "
                       f"{loo.energy:.5f}, above {bound:.5f} that the full solve's warp "
                       "reaches: it missed its optimum (try exact=True)")
        with_i = loo.energy + float(_pair_terms(pairs[i:i + 1], loo, opts)[0])
        if full.energy > with_i + tol:
            out.append(f"the full solve ended at {full.energy:.5f}, above {with_i:.5f} that "
                       f"the warp without pair {landmark_label(i)} reaches: it missed its "
                       "optimum (try exact=True)")
    return tuple(dict.fromkeys(out))
