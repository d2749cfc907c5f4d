"""Matching closed curves: seed (start point), rotation and warp over the circle group.

Paper eq. (22) with docs/design.md §2–3: φ is a circle map stored unwrapped,
``φ(0) ∈ [0, 1)`` is the seed and ``φ(1) = φ(0) + 1``. For a fixed seed ``u0`` the problem
is the open one against the target rolled to start at ``u0``;
:class:`~morph_app.core.closed.search.SeedSearch` finds the seed and rotation (at least as
good as the exhaustive search over the grid's seeds, see its notes), gradient descent
refines where asked, and the geodesic and the distance come from ``closed/geodesic.py``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..curve import Curve
from ..energy import EnergyParts, evaluate_energy
from ..errors import InputError
from ..gradient.descent import gradient_descent
from ..gradient.start import descend_from_identity
from ..landmarks import LandmarkTerm
from ..options import Method
from ..problem import MatchProblem, MatchResult
from ..rotation import optimal_rotation
from ..sampling import SampledCurve, matching_grid, sample_for_matching
from ..tolerances import ENERGY_TIE, SEAM
from ..warp import Warp
from .geodesic import ClosedGeodesic
from .reverse import reverse_check
from .search import SeedSearch, Solved, landmark_seed, sample_rolled, seed_scores

__all__ = ["match_closed", "great_circle_distance", "seed_scores", "landmark_seed", "sample_rolled"]

#: alternations of gradient descent and Procrustes
GRADIENT_ROUNDS = 6
#: a reverse check whose DP value is above the forward energy by more than this share is
#: not evaluated (it cannot be lower)
REVERSE_SURE = 1e-9


@dataclass
class _Outcome:
    """The solved problem for one orientation of the target."""

    warp: Warp
    rotation: np.ndarray
    parts: EnergyParts
    src: SampledCurve
    tgt: SampledCurve
    target: Curve
    reversed: bool
    solves: int
    iterations: int
    history: list
    search: SeedSearch | None = None


@dataclass(frozen=True)
class _Refined:
    warp: Warp
    rotation: np.ndarray
    parts: EnergyParts
    iterations: int
    history: list


def _orientation(problem: MatchProblem, target: Curve, s1: np.ndarray,
                 reversed_target: bool) -> _Outcome | None:
    """Seed, rotation and warp for one orientation of the target (None: hard landmarks
    that no seed can honour in this orientation)."""
    search = SeedSearch(problem, target, s1)
    fine = search.fine
    # the target on the fine grid (without hard landmarks the fine level's roll to 0)
    tgt = (sample_for_matching(target, matching_grid(problem.n_samples, True, fine.s1))
           if problem.hard else fine.rolled(0.0))
    gradient_only = problem.method is Method.GRADIENT and not problem.hard
    start = search.gradient_start() if gradient_only else search.run()
    if start is None:
        return None
    warp, rot = start.warp(), start.rotation
    parts = evaluate_energy(fine.src, tgt, warp, rotation=rot, landmarks=fine.term)
    iterations, history = 0, []
    if problem.method is not Method.DP and not problem.hard:
        refined = _gradient(problem, fine.src, tgt, fine.term, fine.rotate, start, parts,
                            from_identity=gradient_only)
        warp, rot, parts = refined.warp, refined.rotation, refined.parts
        iterations, history = refined.iterations, refined.history
    return _Outcome(warp=warp, rotation=rot, parts=parts, src=fine.src, tgt=tgt, target=target,
                    reversed=reversed_target, solves=search.solves, iterations=iterations,
                    history=history, search=None if gradient_only else search)


def _gradient(problem: MatchProblem, src: SampledCurve, tgt: SampledCurve,
              term: LandmarkTerm | None, rotate: bool, start: Solved, parts: EnergyParts,
              from_identity: bool) -> _Refined:
    """Gradient descent with the seed free (docs/design.md §3), alternating with Procrustes.

    ``from_identity``: the start is a seed without a warp, descended coarse to fine
    (:func:`~morph_app.core.gradient.start.descend_from_identity`).
    """
    warp, rot = start.warp(), start.rotation
    if from_identity:
        parts = evaluate_energy(src, tgt, warp, rotation=rot, landmarks=term)
    iterations, history = 0, []
    for k in range(GRADIENT_ROUNDS if rotate else 1):
        kwargs = dict(rotation=rot, landmarks=term, max_iter=problem.max_iter, tol=problem.tol,
                      callback=problem.callback, cancel=problem.cancel, free_seed=True)
        if from_identity and k == 0:
            res = descend_from_identity(src, tgt, init=warp, **kwargs)
        else:
            res = gradient_descent(src, tgt, warp, **kwargs)
        iterations += res.iterations
        history.extend(res.history)
        new_warp = _normalize_seed(res.warp)
        new_parts = evaluate_energy(src, tgt, new_warp, rotation=rot, landmarks=term)
        if new_parts.total < parts.total:
            warp, parts = new_warp, new_parts
        if not rotate:
            break
        new_rot = optimal_rotation(src, tgt, warp)
        rot_parts = evaluate_energy(src, tgt, warp, rotation=new_rot, landmarks=term)
        if rot_parts.total >= parts.total - ENERGY_TIE * max(parts.total, 1e-12):
            break
        rot, parts = new_rot, rot_parts
    return _Refined(warp=warp, rotation=rot, parts=parts, iterations=iterations,
                    history=history)


def _normalize_seed(warp: Warp) -> Warp:
    """The same circle map with φ(0) in [0, 1) (a seed a rounding error below an integer
    is that integer, so a start at the seam reads 0, not 1)."""
    v0 = warp.values[0]
    base = np.floor(v0 + SEAM)
    values = warp.values - base
    if abs(values[0]) < SEAM:
        values = values - values[0]
    if base == 0.0 and values[0] == v0:
        return warp
    return Warp(warp.t, values, closed=True)


def _reverse_checked(problem: MatchProblem) -> bool:
    """The reverse check runs for DP matches without landmarks, not for ``exact=True`` (the
    exhaustive search itself, docs/design.md §3)."""
    return (problem.method is Method.DP and len(problem.pairs) == 0 and not problem.exact)


def _take_reverse(problem: MatchProblem, out: _Outcome) -> None:
    """Replace ``out``'s warp and rotation by the reverse check's where that is lower
    (:func:`~morph_app.core.closed.reverse.reverse_check`)."""
    check = reverse_check(problem, out.target, out.warp, out.rotation)
    if check is None:
        return
    out.solves += check.solves
    if check.cost > out.parts.total * (1.0 + REVERSE_SURE):
        # its DP value is the forward functional at its warp (the symmetry is exact, the
        # DP's sums agree with the evaluation to about 1e-12): clearly no lower
        return
    parts = evaluate_energy(out.src, out.tgt, check.warp, rotation=check.rotation)
    if parts.total < out.parts.total - ENERGY_TIE * max(out.parts.total, 1e-12):
        out.warp, out.rotation, out.parts = check.warp, check.rotation, parts


def great_circle_distance(elastic_energy: float) -> float:
    """``2·arcsin(√E / 2)``: the angle between the unit-norm SRVs of the aligned pair, whose
    chord is ``√E`` (E the elastic energy, in [0, 4]); the length of the shortest path
    between them on the sphere of unit-length curves, rotation and reparametrization
    factored out by the match."""
    chord = np.sqrt(min(max(float(elastic_energy), 0.0), 4.0))
    return float(2.0 * np.arcsin(chord / 2.0))


def _feasible_backwards(problem: MatchProblem) -> bool:
    """Hard landmarks keep their cyclic order on the reversed target only when at most two
    pairs are distinct (two points on a circle are always in order)."""
    return not problem.hard or len(problem.pairs) <= 2


def match_closed(problem: MatchProblem) -> MatchResult:
    """Solve a closed-curve :class:`~morph_app.core.problem.MatchProblem` (docs/design.md §3).

    Minimises the functional over the seed, the warp and (with ``problem.rotation``) the
    rotation; with ``problem.allow_reversal`` the reversed target is tried too. The distance
    is the great-circle angle of the aligned pair, :func:`great_circle_distance` of its
    elastic energy (docs/design.md §2); the path-straightened geodesic
    (:class:`~morph_app.core.closed.geodesic.ClosedGeodesic`) is straightened only when its
    frames or length are asked for.

    Returns
    -------
    MatchResult
    """
    if not (problem.source.closed and problem.target.closed):
        raise InputError("match_closed needs two closed curves")
    s1 = problem.pairs[:, 1]
    out = _orientation(problem, problem.target, s1, reversed_target=False)
    if problem.allow_reversal and _feasible_backwards(problem):
        other = _orientation(problem, problem.target.reversed(), np.mod(1.0 - s1, 1.0),
                             reversed_target=True)
        if other is not None and (out is None or other.parts.total < out.parts.total):
            other.solves += out.solves if out is not None else 0
            out = other
    if out is None:
        raise InputError(
            "no admissible warp: no start point lets the hard landmarks be honoured with "
            "this neighbourhood (try a larger neighbourhood or more samples)")
    if _reverse_checked(problem):
        _take_reverse(problem, out)
    # the solver's source grid (hard landmarks are nodes of it), without the closing node
    frame_params = np.asarray(out.src.params[:-1], dtype=float)
    geo = ClosedGeodesic(problem.source, out.target, out.warp, out.rotation, frame_params,
                         target_params=np.asarray(out.tgt.params, dtype=float),
                         cancel=problem.cancel)
    problem.check_cancel()
    problem.report(max(out.iterations, 0), out.parts.total)
    return MatchResult(
        source=problem.source, target=problem.target, warp=out.warp, energy=out.parts.total,
        elastic_energy=out.parts.elastic, landmark_energy=out.parts.landmark,
        distance=great_circle_distance(out.parts.elastic), seconds=0.0, rotation=out.rotation,
        reversed=out.reversed, method=problem.method.value, closed=True,
        landmarks=problem.pairs.copy(), frame_params=frame_params, geodesic=geo,
        iterations=out.iterations, history=out.history,
        seed_costs=(out.search.seed_costs(float(out.warp.values[0]), out.reversed)
                    if out.search is not None else None))
