"""Matching closed curves: seed (start point), rotation and warp over the circle group.

Paper eq. (22) with DESIGN §2–3: φ is a circle map stored unwrapped, ``φ(0) ∈ [0, 1)`` is the
seed and ``φ(1) = φ(0) + 1``. For a fixed seed ``u0`` the problem is the open one against the
target rolled to start at ``u0`` (sampled at ``u0 + grid``), solved by the DP of ``dp.py``
with landmark parameters taken relative to the roll and residuals measured on the circle.

The seed search is exact on the target grid and fast:

1. **Score every cyclic shift at once.** For shift ``m`` the cross-covariance
   ``M(m) = ∫ q1(t + m/n) q0(t)ᵀ dt`` of the SRVs comes from d² FFT correlations, and the best
   rotation for it is Kabsch's: ``max_O trace(O M(m))`` is the sum of the singular values
   (the last one signed by ``det``). ``2 − 2 · score`` is the energy of the unwarped match at
   that shift; soft landmarks add their residuals for an average slope of one, hard
   landmarks rule out the shifts whose roll would put the pairs out of order.
2. **DP on the few best** distinct peaks (and the seed the landmarks imply), on a coarse grid
   when the problem is large, alternating Procrustes and DP.
3. **Refine** around the best by single samples of the full target grid (±1, ±2, moving on
   while it improves), then alternate rotation and warp at full resolution until they settle.

``tests/core/test_closed.py`` checks this against the plain exhaustive search (every shift,
full DP each). The geodesic and the distance come from ``closed_geodesic.py``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .curve import Curve, uniform_params
from .dp import solve_dp
from .energy import EnergyParts, evaluate_energy
from .errors import InputError
from .landmarks import LandmarkTerm, circle_residual
from .rotation import optimal_rotation
from .sampling import SampledCurve, matching_grid, normalized_samples, sample_for_matching
from .warp import Warp

__all__ = ["SeedScores", "seed_scores", "sample_rolled", "landmark_seed", "match_closed"]

#: smallest grid of the candidate stage (problems up to twice this are searched at full size)
COARSE_SAMPLES = 100
#: DP candidates taken from each ranking of the shift scores (distinct peaks)
N_CANDIDATES = 5
#: seeds (and grid size) of the coarse sweep run with soft landmarks or far-apart shapes
SWEEP_SAMPLES = 48
#: unwarped energy of the best shift above which the shapes count as far apart (sweep too)
ROUGH_SCORE = 0.3
#: DP neighbourhood of that sweep
SWEEP_NEIGHBORHOOD = 3
#: DP candidates from each landmark-aware ranking
N_LANDMARK_CANDIDATES = 3
#: samples of the full grid the seed may move from the coarse winner
FINE_MOVES = 4
#: a neighbour within this factor of the best after one alternation is settled fully
CLIMB_MARGIN = 1.25
#: alternations of Procrustes and DP at full resolution
MAX_ROUNDS = 6
#: half-width (target samples) of the DP band around a nearby solution on fine grids
BAND_SAMPLES = 12
#: grids at least this fine use the band (coarser ones are cheap in full)
BAND_MIN_SAMPLES = 64
#: relative gain below which rotation and warp count as settled
_SETTLED = 1e-6


# -- scoring every shift ---------------------------------------------------------------------
@dataclass(frozen=True)
class SeedScores:
    """Unwarped match of the source against every cyclic shift of the target.

    Attributes
    ----------
    cross : (n, d, d) array
        ``M(m) = (1/n) Σ_k q1[(k + m) mod n] q0[k]ᵀ`` (target first, as ``kabsch`` takes it).
    score : (n,) array
        ``max_O trace(O M(m))`` over rotations (``trace M(m)`` without rotation).
    rotation : (n, d, d) array
        The maximising ``O`` per shift.
    """

    cross: np.ndarray
    score: np.ndarray
    rotation: np.ndarray

    @property
    def energy(self) -> np.ndarray:
        """Elastic energy of the unwarped match at each shift, for unit-length curves."""
        return 2.0 - 2.0 * self.score


def seed_scores(q0: np.ndarray, q1: np.ndarray, rotation: bool = True) -> SeedScores:
    """Score all cyclic shifts of ``q1`` against ``q0`` by FFT, with rotation folded in.

    Parameters
    ----------
    q0, q1 : (n, d) arrays
        SRVs on the same uniform closed grid (``n`` segments of width ``1/n``).
    rotation : bool
        Maximise over rotations (det +1, any d) per shift.

    Returns
    -------
    SeedScores
    """
    q0 = np.asarray(q0, dtype=float)
    q1 = np.asarray(q1, dtype=float)
    if q0.shape != q1.shape or q0.ndim != 2:
        raise InputError(f"seed scores need two (n, d) SRVs of one shape, got {q0.shape} "
                         f"and {q1.shape}")
    n, d = q0.shape
    f0 = np.fft.rfft(q0, axis=0)
    f1 = np.fft.rfft(q1, axis=0)
    # corr_ij(m) = Σ_k q1[k + m, i] q0[k, j]  (circular cross-correlation)
    cross = np.fft.irfft(f1[:, :, None] * np.conj(f0[:, None, :]), n=n, axis=0) / n
    if not rotation or d == 1:
        rot = np.broadcast_to(np.eye(d), (n, d, d)).copy()
        return SeedScores(cross=cross, score=np.trace(cross, axis1=1, axis2=2), rotation=rot)
    u, s, vt = np.linalg.svd(cross)
    sign = np.sign(np.linalg.det(u) * np.linalg.det(vt))
    sign[sign == 0] = 1.0
    fix = np.ones((n, d))
    fix[:, -1] = sign
    score = np.sum(s * fix, axis=1)
    # trace(O C) with C = U S Vᵀ is maximised by O = V diag(fix) Uᵀ
    rot = np.einsum("nji,nj,nkj->nik", vt, fix, u)
    return SeedScores(cross=cross, score=score, rotation=rot)


def sample_rolled(curve: Curve, start: float, grid: np.ndarray) -> SampledCurve:
    """A closed curve sampled at ``start + grid``: the target rolled to begin at ``start``.

    Normalized like :func:`sample_for_matching` (first point at the origin, unit length);
    ``params`` is ``grid`` itself, so a warp against it is relative to the roll.
    """
    grid = np.asarray(grid, dtype=float)
    return normalized_samples(curve.sample(start + grid), grid, closed=True)


def landmark_seed(pairs: np.ndarray) -> float | None:
    """Seed φ(0) of the piecewise-linear circle map through the landmark pairs.

    With one pair ``(s0, s1)`` this is ``s1 − s0`` (slope one); with several, φ(0) lies on
    the link from the last pair (by ``s0``) to the first one a turn later.
    """
    pairs = np.asarray(pairs, dtype=float).reshape(-1, 2)
    if len(pairs) == 0:
        return None
    order = np.argsort(np.mod(pairs[:, 0], 1.0), kind="stable")
    s0 = np.mod(pairs[order, 0], 1.0)
    s1 = pairs[order, 1]
    s1u = s1[0] + np.concatenate([[0.0], np.cumsum(np.mod(np.diff(s1), 1.0))])
    span0 = s0[0] + 1.0 - s0[-1]
    span1 = s1u[0] + 1.0 - s1u[-1]
    slope = span1 / span0 if span0 > 0 and span1 > 0 else 1.0
    return float(np.mod(s1u[0] - slope * s0[0], 1.0))


# -- one orientation of the target -----------------------------------------------------------
@dataclass
class _Candidate:
    """A solved seed: the warp relative to the roll, its rotation and functional value."""

    seed: float
    t: np.ndarray
    u: np.ndarray
    rotation: np.ndarray
    cost: float
    rounds: int = 0         # alternations of Procrustes and DP done so far
    settled: bool = False   # whether another alternation stopped improving

    def warp(self) -> Warp:
        base = np.floor(self.seed)
        return Warp(self.t, self.u + (self.seed - base), closed=True)


class _Level:
    """Source and landmark data on one grid size; solves the DP for a given seed."""

    def __init__(self, problem, target: Curve, s1: np.ndarray, n: int, term,
                 neighborhood: int | None = None):
        self.problem = problem
        self.neighborhood = problem.neighborhood if neighborhood is None else neighborhood
        self.target = target
        self.n = n
        self.s0 = np.mod(problem.pairs[:, 0], 1.0)
        self.s1 = np.mod(s1, 1.0)
        hard = problem.hard
        self.hard = hard
        self.grid = matching_grid(n, True, self.s0 if hard else ())
        self.src = sample_for_matching(problem.source, self.grid)
        self.term = term
        self.rotate = problem.rotation and problem.source.dim > 1
        self.solves = 0

    def rolled(self, seed: float) -> SampledCurve:
        rel = np.mod(self.s1 - seed, 1.0)
        grid = matching_grid(self.n, True, rel if self.hard else ())
        return sample_rolled(self.target, seed, grid)

    def _dp(self, tgt: SampledCurve, seed: float, rot: np.ndarray,
            guide: _Candidate | None = None):
        rel = np.mod(self.s1 - seed, 1.0)
        # a pair whose target is the seed itself sits at the seam: relative s1 is 0, not 1
        rel = np.where(rel > 1.0 - 1e-12, 0.0, rel)
        term = replace(self.term, s1=rel) if self.term is not None else None
        hard_pairs = np.column_stack([self.s0, rel]) if self.hard else None
        self.problem.check_cancel()
        self.solves += 1
        band = 0
        if guide is not None and self.n >= BAND_MIN_SAMPLES and not self.hard:
            # a nearby solution (coarser grid or neighbouring seed): search a band around
            # it, re-expressed relative to this seed (solve_dp widens to the full grid
            # where the band binds)
            band = BAND_SAMPLES + int(round(abs(circle_residual(seed, guide.seed)) * self.n))
            gu = np.clip(guide.u + circle_residual(guide.seed, seed), 0.0, 1.0)
            guide_path = (guide.t, np.maximum.accumulate(gu))
        return solve_dp(self.src.params, tgt.params, self.src.q, tgt.q @ rot.T,
                        neighborhood=self.neighborhood, landmarks=term,
                        hard_pairs=hard_pairs, p0=self.src.points, p1=tgt.points,
                        guide=guide_path if band else None, band=band)

    def solve(self, seed: float, rot: np.ndarray | None = None, rounds: int = 1,
              guide: _Candidate | None = None) -> _Candidate:
        """DP at ``seed``, then up to ``rounds`` alternations of Procrustes and DP."""
        tgt = self.rolled(seed)
        d = self.src.q.shape[1]
        if not self.rotate:
            rot = np.eye(d)
        elif rot is None:
            rot = optimal_rotation(self.src, tgt, Warp.identity())
        dp = self._dp(tgt, seed, rot, guide)
        cand = _Candidate(seed=seed, t=dp.t, u=dp.u, rotation=rot, cost=dp.cost)
        return self.alternate(cand, rounds, tgt)

    def alternate(self, cand: _Candidate, rounds: int,
                  tgt: SampledCurve | None = None) -> _Candidate:
        """Alternate Procrustes and DP from a solved seed until the value settles."""
        if not self.rotate or cand.settled:
            return replace(cand, settled=True)
        tgt = self.rolled(cand.seed) if tgt is None else tgt
        for _ in range(rounds):
            new_rot = optimal_rotation(self.src, tgt, Warp(cand.t, cand.u))
            if np.allclose(new_rot, cand.rotation, atol=1e-12):
                return replace(cand, settled=True)
            dp = self._dp(tgt, cand.seed, new_rot, cand)
            if dp.cost >= cand.cost - 1e-13:
                return replace(cand, rounds=cand.rounds + 1, settled=True)
            gain = cand.cost - dp.cost
            cand = _Candidate(seed=cand.seed, t=dp.t, u=dp.u, rotation=new_rot, cost=dp.cost,
                              rounds=cand.rounds + 1,
                              settled=gain <= _SETTLED * max(dp.cost, 1e-12))
            if cand.settled:
                break
        return cand


def _admissible(seeds: np.ndarray, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
    """Seeds whose roll keeps hard pairs in cyclic order and off the seam."""
    if len(s0) == 0:
        return np.ones(len(seeds), dtype=bool)
    order = np.argsort(s0, kind="stable")
    rel = np.mod(s1[order][None, :] - seeds[:, None], 1.0)
    ok = np.all(rel > 1e-12, axis=1) & np.all(rel < 1.0 - 1e-12, axis=1)
    if len(s0) > 1:
        ok &= np.all(np.diff(rel, axis=1) > 0.0, axis=1)
    return ok


def _peaks(values: np.ndarray, allowed: np.ndarray, count: int, radius: int) -> list[int]:
    """Indices of the ``count`` lowest values at least ``radius`` apart on the circle."""
    order = np.argsort(values, kind="stable")
    chosen: list[int] = []
    n = len(values)
    for m in order:
        if not allowed[m]:
            continue
        if all(min((m - c) % n, (c - m) % n) >= radius for c in chosen):
            chosen.append(int(m))
            if len(chosen) == count:
                break
    return chosen


def _sweep(problem, target: Curve, s1: np.ndarray, term, seeds: np.ndarray,
           scores: SeedScores) -> np.ndarray:
    """DP value at every seed of a ``SWEEP_SAMPLES`` grid, read off at the fine seeds."""
    n_sweep = min(SWEEP_SAMPLES, len(seeds))
    level = _Level(problem, target, s1, n_sweep, term,
                   neighborhood=min(problem.neighborhood, SWEEP_NEIGHBORHOOD))
    n = len(seeds)
    values = np.empty(n_sweep)
    for k in range(n_sweep):
        m = int(round(k * n / n_sweep)) % n
        values[k] = level.solve(seeds[m], scores.rotation[m] if level.rotate else None,
                                rounds=0).cost
    # every fine seed takes the value of the nearest swept seed
    nearest = np.round(seeds * n_sweep).astype(int) % n_sweep
    return values[nearest]


@dataclass
class _Outcome:
    warp: Warp
    rotation: np.ndarray
    parts: EnergyParts
    src: SampledCurve
    tgt: SampledCurve
    term: LandmarkTerm | None
    target: Curve
    reversed: bool
    solves: int
    iterations: int
    history: list


def _search(problem, target: Curve, s1: np.ndarray, reversed_target: bool) -> _Outcome:
    """Seed, rotation and warp for one orientation of the target."""
    n = problem.n_samples
    term = problem.term(s1)
    fine = _Level(problem, target, s1, n, term)
    s0 = fine.s0
    s1m = fine.s1
    hard = problem.hard
    uniform = uniform_params(n, True)
    seeds = uniform.copy()
    rotate = fine.rotate

    # 1. every shift scored at once (uniform samples of both curves)
    src_u = sample_for_matching(problem.source, np.append(uniform, 1.0))
    tgt_u = sample_for_matching(target, np.append(uniform, 1.0))
    scores = seed_scores(src_u.q, tgt_u.q, rotation=rotate)
    predictors = [scores.energy]
    if term is not None and term.active and not hard:
        # landmark residuals for a warp of slope one from each seed ...
        res = circle_residual(seeds[:, None] + s0[None, :], s1m[None, :])
        predictors.append(scores.energy + term.lam * np.sum(res * res, axis=1))
        # ... and for the best monotone warp: only pairs the roll puts out of order cost
        if len(s0) > 1:
            rel = np.mod(s1m[np.argsort(s0)][None, :] - seeds[:, None], 1.0)
            back = np.maximum(rel[:, :-1] - rel[:, 1:], 0.0)
            predictors.append(scores.energy + 0.5 * term.lam * np.sum(back * back, axis=1))
    allowed = _admissible(seeds, s0, s1m) if hard else np.ones(n, dtype=bool)

    forced = None
    if hard and np.any(np.abs(circle_residual(s0, 0.0)) < 1e-12):
        # a hard pair at the source's start fixes the seed
        forced = float(s1m[int(np.argmin(np.abs(circle_residual(s0, 0.0))))])

    if forced is not None:
        best = fine.solve(forced, rounds=MAX_ROUNDS)
        return _finish(problem, fine, best, target, reversed_target)

    from .match import Method

    if problem.method is Method.GRADIENT and not hard:
        # gradient descent alone: start from the best-scoring shift with its rotation
        m = int(np.argmin(np.where(allowed, predictors[-1], np.inf)))
        start = _Candidate(seed=seeds[m], t=np.array([0.0, 1.0]), u=np.array([0.0, 1.0]),
                           rotation=scores.rotation[m], cost=np.nan)
        return _finish(problem, fine, start, target, reversed_target)

    landmarked = term is not None and term.active and len(s0) > 0
    if not hard and (landmarked or float(np.min(scores.energy)) > ROUGH_SCORE):
        # the score ignores warping; landmarks, or shapes far apart, make the seed landscape
        # rough: then also sweep every seed of a very coarse grid with a small DP
        predictors.append(_sweep(problem, target, s1, term, seeds, scores))
    candidates: list[int] = []
    ranked = [_peaks(predictors[0], allowed, N_CANDIDATES, max(1, n // 20))]
    ranked += [_peaks(p, allowed, N_LANDMARK_CANDIDATES, max(1, n // 20))
               for p in predictors[1:]]
    for group in ranked:
        candidates.extend(m for m in group if m not in candidates)
    implied = landmark_seed(np.column_stack([s0, s1m])) if len(s0) else None
    if implied is not None:
        for m in (int(np.floor(implied * n)) % n, int(np.ceil(implied * n)) % n):
            if allowed[m] and m not in candidates:
                candidates.append(m)
    if not candidates:
        if hard:
            # no grid node lies strictly inside the admissible arc: use the implied seed
            best = fine.solve(implied, rounds=MAX_ROUNDS)
            return _finish(problem, fine, best, target, reversed_target)
        candidates = [int(np.argmin(scores.energy))]

    # 2. DP on the candidates, on the coarsest grid of a halving ladder down to the full one
    sizes = [n]
    while sizes[-1] // 2 >= COARSE_SAMPLES:
        sizes.append(sizes[-1] // 2)
    levels = [fine] + [_Level(problem, target, s1, k, term) for k in sizes[1:]]
    levels.reverse()
    coarse = levels[0]
    solved: dict[tuple[int, int], _Candidate] = {}

    def at(level, m, rot=None, rounds=1, guide=None):
        m %= n
        if not allowed[m]:
            return None
        key = (level.n, m)
        if key in solved:
            cand = solved[key]
            if cand.rounds < rounds and not cand.settled:
                cand = solved[key] = level.alternate(cand, rounds - cand.rounds)
            return cand
        if rot is None and rotate:
            rot = scores.rotation[m]
        try:
            cand = level.solve(seeds[m], rot, rounds, guide)
        except InputError:
            if not hard:
                raise
            # hard landmarks this seed cannot reach with the allowed slopes: rule it out
            allowed[m] = False
            return None
        solved[key] = cand
        return cand

    def climb(level, best, best_m, reach, rounds, max_moves):
        """Move the seed by single full-grid samples while a neighbour is better."""
        for _ in range(max_moves):
            for off in [k for r in range(1, reach + 1) for k in (-r, r)]:
                cand = at(level, best_m + off, best.rotation, min(rounds, 1), guide=best)
                if cand is not None and rounds > 1 and cand.cost < CLIMB_MARGIN * best.cost:
                    cand = at(level, best_m + off, rounds=rounds)   # settle the rotation
                if cand is not None and cand.cost < best.cost - 1e-13:
                    best, best_m = cand, (best_m + off) % n
                    break
            else:
                break
        return best, best_m

    # where the coarse grid is the full one, compare settled rotations (the exact search)
    final = coarse is fine
    rounds = MAX_ROUNDS if final else 1
    results = [(at(coarse, m, rounds=1 if final else 0), m) for m in candidates]
    results = [r for r in results if r[0] is not None]
    if not results:
        raise InputError(
            "no admissible warp: no start point lets the hard landmarks be honoured with this "
            "neighbourhood (try a larger neighbourhood or more samples)")
    best, best_m = min(results, key=lambda r: r[0].cost)
    best = coarse.alternate(best, rounds) if final else best
    best, best_m = climb(coarse, best, best_m, 2, rounds, n)

    # 3. refine on each finer grid: the winner, then ±1 sample (moving on a few times)
    for level in levels[1:]:
        best = coarse.alternate(best, MAX_ROUNDS) if level is levels[1] else best
        finer = at(level, best_m, best.rotation, rounds=0, guide=best)
        if finer is None:
            raise InputError("no admissible warp for the hard landmarks on the full grid "
                             "(try a larger neighbourhood)")
        best, best_m = climb(level, finer, best_m, 1, 0, FINE_MOVES)
    best = fine.alternate(best, MAX_ROUNDS)
    out = _finish(problem, fine, best, target, reversed_target)
    out.solves += sum(level.solves for level in levels[:-1])
    return out


def _finish(problem, fine: _Level, best: _Candidate, target: Curve,
            reversed_target: bool) -> _Outcome:
    """Report the best seed against the unrolled target, with gradient refinement if asked."""
    from .match import Method

    s1 = fine.s1
    tgt = sample_for_matching(target, matching_grid(problem.n_samples, True,
                                                    s1 if problem.hard else ()))
    warp = best.warp()
    rot = best.rotation
    parts = evaluate_energy(fine.src, tgt, warp, rotation=rot, landmarks=fine.term)
    iterations, history = 0, []
    if problem.method is not Method.DP and not problem.hard:
        warp, rot, parts, iterations, history = _gradient(problem, fine, tgt, warp, rot, parts)
    return _Outcome(warp=warp, rotation=rot, parts=parts, src=fine.src, tgt=tgt,
                    term=fine.term, target=target, reversed=reversed_target,
                    solves=fine.solves, iterations=iterations, history=history)


def _gradient(problem, fine: _Level, tgt: SampledCurve, warp: Warp, rot: np.ndarray,
              parts: EnergyParts):
    """Gradient descent with the seed free (DESIGN §3), alternating with Procrustes."""
    try:
        from .gradient import gradient_descent
    except ImportError:  # pragma: no cover - lands with the gradient solver
        raise InputError("gradient descent is not available in this build; use method='dp'")\
            from None
    iterations, history = 0, []
    for _ in range(MAX_ROUNDS if fine.rotate else 1):
        res = gradient_descent(fine.src, tgt, warp, rotation=rot, landmarks=fine.term,
                               max_iter=problem.max_iter, tol=problem.tol,
                               callback=problem.callback, cancel=problem.cancel, free_seed=True)
        iterations += res.iterations
        history.extend(res.history)
        new_warp = _normalize_seed(res.warp)
        new_parts = evaluate_energy(fine.src, tgt, new_warp, rotation=rot, landmarks=fine.term)
        if new_parts.total < parts.total:
            warp, parts = new_warp, new_parts
        if not fine.rotate:
            break
        new_rot = optimal_rotation(fine.src, tgt, warp)
        rot_parts = evaluate_energy(fine.src, tgt, warp, rotation=new_rot, landmarks=fine.term)
        if rot_parts.total >= parts.total - 1e-12 * max(parts.total, 1e-12):
            break
        rot, parts = new_rot, rot_parts
    return warp, rot, parts, iterations, history


def _normalize_seed(warp: Warp) -> Warp:
    """The same circle map with φ(0) in [0, 1) (a seed a rounding error below an integer
    is that integer, so a start at the seam reads 0, not 1)."""
    v0 = warp.values[0]
    base = np.floor(v0 + 1e-12)
    values = warp.values - base
    if abs(values[0]) < 1e-12:
        values = values - values[0]
    if base == 0.0 and values[0] == v0:
        return warp
    return Warp(warp.t, values, closed=True)


# -- driver ----------------------------------------------------------------------------------
def match_closed(problem):
    """Solve a closed-curve :class:`~morph_app.core.match.MatchProblem` (DESIGN §3).

    Minimises the functional over the seed, the warp and (with ``problem.rotation``) the
    rotation; with ``problem.allow_reversal`` the reversed target is tried too. The distance
    is the length of the path-straightened geodesic between the unit-length source and the
    aligned target (:class:`~morph_app.core.closed_geodesic.ClosedGeodesic`).

    Returns
    -------
    MatchResult
    """
    from .closed_geodesic import ClosedGeodesic
    from .match import MatchResult

    if not (problem.source.closed and problem.target.closed):
        raise InputError("match_closed needs two closed curves")
    s1 = problem.pairs[:, 1]
    out = _search(problem, problem.target, s1, reversed_target=False)
    if problem.allow_reversal:
        try:
            other = _search(problem, problem.target.reversed(), np.mod(1.0 - s1, 1.0),
                            reversed_target=True)
        except InputError:
            if not problem.hard:
                raise
            other = None  # the hard landmarks cannot be honoured backwards: keep forwards
        if other is not None and other.parts.total < out.parts.total:
            other.solves += out.solves
            out = other
    # the solver's source grid (hard landmarks are nodes of it), without the closing node
    frame_params = np.asarray(out.src.params[:-1], dtype=float)
    geo = ClosedGeodesic(problem.source, out.target, out.warp, out.rotation, frame_params,
                         cancel=problem.cancel)
    problem.check_cancel()
    problem.report(max(out.iterations, 0), out.parts.total)
    return MatchResult(
        source=problem.source, target=problem.target, warp=out.warp, energy=out.parts.total,
        elastic_energy=out.parts.elastic, landmark_energy=out.parts.landmark,
        distance=float(geo.length), seconds=0.0, rotation=out.rotation,
        reversed=out.reversed, method=problem.method.value, closed=True,
        landmarks=problem.pairs.copy(), frame_params=frame_params, geodesic=geo,
        iterations=out.iterations, history=out.history)
