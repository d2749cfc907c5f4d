"""The open-curve driver: warp (and optionally rotation) for a validated problem.

For a fixed rotation the warp comes from the DP (``dp/solve.py``), from gradient descent
(``gradient/descent.py``), or from both in turn; with ``problem.rotation`` Procrustes and the warp
solve alternate until the functional settles. ``allow_reversal`` also tries the target
traversed backwards and keeps the better result.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .curve import Curve
from .dp.solve import solve_dp
from .energy import EnergyParts, evaluate_energy
from .geodesic import OpenGeodesic
from .gradient.descent import gradient_descent
from .gradient.start import descend_from_identity
from .landmarks import LandmarkTerm, crossing_pairs
from .options import Method
from .polish import polish
from .problem import MatchProblem, MatchResult
from .rotation import optimal_rotation
from .sampling import SampledCurve, matching_grid, sample_for_matching
from .tolerances import ENERGY_TIE, SETTLED_OPEN
from .warp import Warp

__all__ = ["match_open"]

#: alternations of Procrustes and the warp solve at most
MAX_ROUNDS = 8


def match_open(problem: MatchProblem) -> MatchResult:
    """Solve an open-curve :class:`~morph_app.core.problem.MatchProblem` (docs/design.md §3)."""
    result = _match_open(problem, reversed_target=False)
    if problem.allow_reversal:
        backwards = np.column_stack([problem.pairs[:, 0], 1.0 - problem.pairs[:, 1]])
        # hard pairs reversed run against the source's order: then only forwards can hold
        if not (problem.hard and crossing_pairs(backwards)):
            other = _match_open(problem, reversed_target=True)
            if other.energy < result.energy:
                result = other
    if result.iterations == 0:
        problem.report(0, result.energy)  # DP reports once, at the end
    return result


def _grids(problem: MatchProblem, s1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    hard0 = problem.pairs[:, 0] if problem.hard else ()
    hard1 = s1 if problem.hard else ()
    return (matching_grid(problem.n_samples, False, hard0),
            matching_grid(problem.n_samples, False, hard1))


@dataclass
class _WarpSolve:
    warp: Warp
    iterations: int = 0
    history: list = field(default_factory=list)


def _solve_warp(problem: MatchProblem, src: SampledCurve, tgt: SampledCurve,
                rot: np.ndarray, term: LandmarkTerm | None, hard_pairs) -> _WarpSolve:
    """One warp solve for a fixed rotation: DP, gradient descent, DP then descent, or (the
    default) DP then the coarse polish of ``polish.py``.

    Hard landmarks are constraints only the DP can hold exactly, so with them every method
    is the DP (gradient descent would move the warp off the landmark nodes).
    """
    if problem.method is Method.GRADIENT and not problem.hard:
        out = descend_from_identity(src, tgt, rotation=rot, landmarks=term,
                                    max_iter=problem.max_iter, tol=problem.tol,
                                    callback=problem.callback, cancel=problem.cancel)
        return _WarpSolve(out.warp, out.iterations, list(out.history))
    dp = solve_dp(src.params, tgt.params, src.q, tgt.q @ rot.T,
                  neighborhood=problem.neighborhood, landmarks=term, hard_pairs=hard_pairs,
                  p0=src.points, p1=tgt.points, cancel=problem.cancel, exact=problem.exact)
    warp = Warp(dp.t, dp.u)
    if problem.method is Method.AUTO and not problem.hard:
        out = polish(src, tgt, warp, rotation=rot, landmarks=term, max_iter=problem.max_iter,
                     tol=problem.tol, callback=problem.callback, cancel=problem.cancel)
        return _WarpSolve(out.warp, out.iterations, list(out.history))
    if problem.method is Method.DP_GRADIENT and not problem.hard:
        out = gradient_descent(src, tgt, warp, rotation=rot, landmarks=term,
                               max_iter=problem.max_iter, tol=problem.tol,
                               callback=problem.callback, cancel=problem.cancel)
        return _WarpSolve(out.warp, out.iterations, list(out.history))
    return _WarpSolve(warp)


def _match_open(problem: MatchProblem, reversed_target: bool) -> MatchResult:
    target = problem.target.reversed() if reversed_target else problem.target
    pairs = problem.pairs
    s1 = 1.0 - pairs[:, 1] if reversed_target else pairs[:, 1]
    t_grid, u_grid = _grids(problem, s1)
    src = sample_for_matching(problem.source, t_grid)
    tgt = sample_for_matching(target, u_grid)
    term = problem.term(s1)
    hard_pairs = np.column_stack([pairs[:, 0], s1]) if problem.hard else None
    d = src.q.shape[1]
    rotate = problem.rotation and d > 1
    rot = np.eye(d)
    if rotate:
        # start from the best rotation for the unwarped curves: from the identity, a large
        # rotation gives a poor first warp whose Procrustes step never recovers
        rot = optimal_rotation(src, tgt, Warp.identity())
    solve = _solve_warp(problem, src, tgt, rot, term, hard_pairs)
    parts = evaluate_energy(src, tgt, solve.warp, rotation=rot, landmarks=term)
    iterations, history = solve.iterations, solve.history
    for _ in range(MAX_ROUNDS if rotate else 0):
        problem.check_cancel()
        new_rot = optimal_rotation(src, tgt, solve.warp)
        new_solve = _solve_warp(problem, src, tgt, new_rot, term, hard_pairs)
        new_parts = evaluate_energy(src, tgt, new_solve.warp, rotation=new_rot, landmarks=term)
        if new_parts.total >= parts.total - ENERGY_TIE:
            break
        improved = parts.total - new_parts.total
        rot, solve, parts = new_rot, new_solve, new_parts
        iterations += solve.iterations
        history.extend(solve.history)
        if improved < SETTLED_OPEN * max(parts.total, 1e-12):
            break
    result = _open_result(problem, target, reversed_target, solve.warp, rot, parts, t_grid)
    result.iterations, result.history = iterations, history
    return result


def _open_result(problem: MatchProblem, target: Curve, reversed_target: bool, warp: Warp,
                 rot: np.ndarray, parts: EnergyParts, t_grid: np.ndarray) -> MatchResult:
    geo = OpenGeodesic(problem.source, target, warp, rot, t_grid)
    return MatchResult(
        source=problem.source, target=problem.target, warp=warp, energy=parts.total,
        elastic_energy=parts.elastic, landmark_energy=parts.landmark,
        distance=float(np.sqrt(max(parts.elastic, 0.0))), seconds=0.0, rotation=rot,
        reversed=reversed_target, method=problem.method.value, closed=False,
        landmarks=problem.pairs.copy(), frame_params=t_grid, geodesic=geo)
