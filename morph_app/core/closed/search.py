"""The seed and rotation search for closed curves (one orientation of the target).

For a fixed seed ``u0`` the closed problem is the open one against the target rolled to
start at ``u0``. The exhaustive search on the discrete problem solves it at every seed
``m / n`` of the sample grid (rotation started from the unwarped Procrustes solution and
alternated with the DP while it gains) and keeps the best. :class:`SeedSearch` returns a
result at least as good as that, much faster:

1. **Screen** ``SCREEN_SEEDS`` evenly spaced seeds (``SCREEN_SEEDS_OTHER`` where the ring
   does not screen; every seed of grids up to that size)
   with the DP on a coarse grid (``SCREEN_SAMPLES``, steps up to ``SCREEN_NEIGHBORHOOD``:
   32 samples aliased the corners of real 100-point outlines so that the optimal basin
   screened outside the margin, 50 with the smaller step set costs about the same and did
   not on 110 MPEG-7 pairs). On plane curves without a landmark term
   (:meth:`Level.ring_fits`, ``RING_MODE``) each seed is solved at the 24 fixed rotations
   of the rotation ring in one kernel call (:mod:`rotation_ring`); the candidates are the
   basins' bottoms of each seed's best value and the local minima of the (seed, rotation)
   torus within ``RING_BASIN_SHARE`` of the margin, the lowest of each seed within the
   margin alternated ``RING_ROUNDS`` times on the coarse grid from its ring rotation (on
   1 670 real MPEG-7 pairs, with ``SETTLE_CLIMB`` and ``PROXY_RUNNERS`` as set with it, 5
   over 2 % above the exhaustive search instead of 17, docs/design.md §3). Elsewhere each
   seed's DP starts
   from its unwarped Procrustes rotation (scored for all shifts at once by FFT,
   :func:`seed_scores`) with ``SCREEN_ROUNDS`` alternations of Procrustes and DP. Unlike
   the unwarped score, either value follows the warp, so a strong reparametrization cannot
   hide the right seed.
2. **Keep every basin within a generous margin**: the local minima of the screened values
   around the circle of seeds whose value is at most ``best + max(SCREEN_RATIO * best,
   SCREEN_GAP)``, and refine each on a ladder of finer grids (halving down from the full
   one): solved at its seed, on the first level after the screen on the full grid (a band
   around the screen's warp missed a real pair's optimum by 3 %: the band-edge check cannot
   see a better path lying wholly outside the band), on finer ones in a band around the
   coarser warp; those within half the level's margin (``CLIMB_MARGIN``) then move by
   single samples of the level while a neighbour is better, and the (narrowing) margin
   prunes at each level. The deepest ``FFT_SEEDS``
   basins of the unwarped score at full resolution (and the deepest one's neighbours) join
   the survivors there, solved from their unwarped Procrustes rotation (the exhaustive
   search's start), those whose first DP is within ``FFT_TRY_MARGIN`` of the best survivor
   with ``FFT_ROUNDS`` alternations (none with a landmark term: the settle alternates).
3. **Settle at full resolution**: each survivor within half the full level's margin
   (``SETTLE_MARGIN``) alternates Procrustes and DP until a round gains at most
   ``SETTLE_GAIN`` of the value; from the winner
   and from each settled runner-up within ``SETTLE_CLIMB`` of it, the neighbours
   (``±1``, ``±SETTLE_REACH`` from the winner) are solved from its rotation (alternated only
   where the first DP is within ``TRY_MARGIN`` of the seed they climb from), and (the
   winner's climb only, ``SETTLE_RESTARTS``: itself and, on plane pairs without landmarks,
   its ±2 neighbours, alternated only within ``RESTART_TRY_MARGIN``;
   ``SETTLE_RESTARTS_RUNNERS`` for runners-up within ``RUNNER_RESTART_MARGIN``) it from its
   unwarped Procrustes rotation, moving on while one is better.
4. **Confirm with the problem's steps.** Where the problem's largest step is above
   ``PROXY_NEIGHBORHOOD`` (6; the default is 7), the full-resolution stages (2 and 3) run
   on a proxy level (not with hard landmarks, ``exact`` or grids the screen covers): the full
   grid with steps up to 6, whose DP sums 123 stencil pieces a cell against 237. Its values
   rank seeds and rotations nearly always as the full step set's do (on 370 real pairs the
   same results against the exhaustive search as without it); the distinct seeds
   of the settle within ``PROXY_MARGIN`` of its best (at most ``PROXY_KEEP``) are then
   solved with the problem's own steps from their rotation, in a band around their path,
   alternated (``SETTLE_GAIN``), and the best of them climbs ``±PROXY_REACH`` and restarts
   from its unwarped rotation (``PROXY_RESTARTS``), the others within ``PROXY_RUNNERS`` of it
   climb ``±PROXY_REACH``. The winner then alternates to the end (no round gains) and
   once more with full-grid DPs (``SETTLE_POLISH``).
   (Against the exhaustive search on 170 real MPEG-7 pairs at N = 100 — the 70 the margins
   were set on and 100 held out — the worst is 0.24 % above it and all are within 0.5 %;
   on 200 fresh pairs the worst is 2.26 % and 196 are within 0.5 %; on 200 more, drawn
   after every constant here was set, the worst is 3.64 % and 196 are within 0.5 %: two
   pairs whose optimal basin the 50-sample screen ranks badly, narrow or on a slope away
   from it; on a third 200, 6.61 % and 196 (``benchmarks/bench_search_exactness.py``; why
   the misses are the exhaustive search's rotation needles, docs/design.md §3). The halved
   margins, no alternation of the FFT seeds, of the full grid's solves
   or of the climbs' neighbours before the settle (the coarser levels of the ladder
   alternate once), the single unwarped restart and none for the runners-up took a pair
   from about 81 full-resolution DPs to about 48 at no loss on the 170; the winner's ±2
   climb and the full-grid polish, added for the fresh pairs, bring it to about 55; with
   the proxy, about 52 DPs of steps up to 6 and 16 of the problem's, in about 0.87 of the
   CPU time, interleaved.)

The bound, stated plainly: the result is at least as good as the exhaustive optimum
whenever the basin of the exhaustive optimal seed screens within the margin of the best
screened value and its climbs reach that seed. The margins are twice what the test
families needed (see ``SCREEN_GAP``); ``tests/core/test_closed_search.py`` checks the
families of issue 11 against the exhaustive search (strong warps with φ' in [1/3, 3],
nearly symmetric stars, gears and polygons, unrelated shapes, soft landmarks across the
seam, hard landmarks), 10 pairs each, and 30 more each under ``-m slow``. With
``exact=True`` the search *is* the exhaustive one (every seed at full resolution, the
full-grid DP), exact by construction.

Infeasible seeds (hard landmarks the roll would put out of order, or that the step set
cannot reach, :func:`hard_path_exists`) are plain ``None`` results of :meth:`Level.solve`,
decided before any DP. Every loop checks the cancel flag before each DP (which checks it
while it fills its grid), so a cancelled solve stops within one DP; a compiled alternation
(below) checks it before it starts and runs at most ``MAX_ROUNDS`` banded DPs of a
millisecond or less, and a compiled batch (:meth:`Level.solve_each`, :meth:`Level.solve_many`)
checks it before the batch: a few milliseconds of work at N = 100.

Speed, without changing a single value: on uniform grids (no hard landmarks) each level
keeps one :class:`~morph_app.core.dp.lean.LeanDP` (stencils, prefix sums and tables
prepared once; the same kernels as ``solve_dp``, so the same costs and paths), samples each
roll once, and the screen runs each round of its alternations for all seeds as one batch
(:meth:`Level.solve_many`: one kernel call for the DPs, one for the Procrustes integrals).
A batch is a few milliseconds of work, so the cancel flag is checked between batches.
Hard landmarks give every roll its own grid (the rolled targets are nodes) and forced
nodes: each level keeps one :class:`~morph_app.core.dp.forced.ForcedDP` (the source side
prepared once, each roll's grid side once per seed, the fill
:func:`~morph_app.core.dp.forced_fill.fill_forced_fast`: ``fill_forced``'s table bit for
bit, only the rectangles between forced nodes, banded around the guide on fine grids as
above), the screen batches its rounds there too (one kernel call per grid size), and a
solve asked for again (same seed, rotation and guide: a climb's neighbour, then the
settle's) is not run again. On plane curves without a landmark term each alternation of
Procrustes and DP is one compiled call (:mod:`alternation`: the same rounds, bands and fills
as the loop in :meth:`Level.alternate`, which serves every other case; with it a closed
MPEG-7 pair took about 55 ms of CPU instead of 100, under load), and so is a solve with its
alternation, and the screen's every seed with its rounds (:meth:`Level.solve_many`), and
the solves a stage asks for together (a level's candidates, the FFT seeds, a climb's
neighbours, the confirmed seeds: :meth:`Level.solve_each`, the same results as one by one).
``per_seed=True`` keeps the old seed-by-seed path through ``solve_dp``, the reference of
``tests/core/test_closed_hard_batched.py``: the same values.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np

from ..curve import Curve, uniform_params
from ..dp.band import Band
from ..dp.forced import ForcedDP, ForcedTarget
from ..dp.lean import LeanDP
from ..dp.solve import DPResult, solve_dp
from ..errors import InputError, InternalError
from ..landmarks import LandmarkTerm, circle_residual
from ..problem import MatchProblem, SeedCosts
from ..rotation import (
    kabsch,
    optimal_rotation,
    path_nodes,
    path_rotation,
    path_rotations,
    turned,
)
from ..sampling import (
    SampledCurve,
    matching_grid,
    normalized_many,
    normalized_samples,
    rolled_samples,
    sample_for_matching,
)
from ..tolerances import COST_TIE, ROTATION_SAME, SEAM, SETTLED
from ..warp import Warp
from .alternation import (
    ENDED_ABOVE,
    ENDED_SETTLED,
    ENDED_STILL,
    Alternated,
    PlaneSolve,
    alternate_plane,
    plane_alternation_fits,
    solve_plane,
    solve_plane_many,
)
from .rotation_ring import RING_MAX_NODES, ring_targets, ring_turns, ring_values
from .rotation_rolls import path_rotations_each

__all__ = ["SeedScores", "seed_scores", "sample_rolled", "landmark_seed", "Solved", "Level",
           "SeedSearch", "hard_path_exists"]

#: grid size of the screening DP
SCREEN_SAMPLES = 50
#: how the screen scores a seed where the rotation ring fits (:meth:`Level.ring_fits`):
#: "ring" (its DP at each of the ring's fixed rotations, :mod:`rotation_ring`), "union" (the
#: lower of that and the alternated screen) or "off" (the alternated screen alone). On the
#: 1 070 real MPEG-7 pairs of ``bench_search_exactness.py`` "ring" alone (SETTLE_CLIMB and
#: PROXY_RUNNERS as before it) gave 2 pairs over 2 % above the exhaustive search against 9,
#: 1 059 within 0.5 % against 1 054, in 0.97 of the CPU time; "union" the same pairs at 1.25
#: of it; with PROXY_RUNNERS and SETTLE_CLIMB as set with the ring (0.03), none of the 1 070
#: and 5 of 600 fresh pairs over 2 %, against 8 of the 600 for the search before the ring
RING_MODE = "ring"
#: the (seed, rotation) torus's other local minima join the candidates when they are within
#: this share of the screen's margin of the best (0.25 and 0.1: 1 059 within 0.5 %)
RING_BASIN_SHARE = 0.5
#: alternations of Procrustes and DP of the ring's candidates on the screen's grid
RING_ROUNDS = 2
#: largest DP step of the screening grid (the problem's own where smaller)
SCREEN_NEIGHBORHOOD = 4
#: seeds screened (every seed of the target grid when it has at most this many). On 3 000
#: pairs of the whole MPEG-7 database, held out from every other constant (seeds 901-930 of
#: bench_search_exactness.py --data), 48 left 6 over 2 % above the exhaustive search and
#: 2 974 within 0.5 %; 56: 3 and 2 978; 64: 1 and 2 985, at 1.16 of the CPU time a pair
#: (after the narrow fill, kernels_narrow, had cut it to 0.70); every seed (100): 1 and
#: 2 992 at 1.61; 48 seeds on a 64-sample screen: 2 and 2 980 at 1.36. On 1 000 pairs drawn
#: after the choice (seeds 931-940): 64 seeds 994 and 3, 48 seeds 988 and 3; one of the
#: three, (940, 11), only 64 misses (48, 72 and 100 reach it): fixed seeds alias each basin
#: at their own phase (session of 25 Dec, 13:36 UTC). Measured where the rotation ring
#: screens (plane pairs without landmarks)
SCREEN_SEEDS = 64
#: ... and where it does not: the count the other screens' tests were set on (with 64 a
#: hard-landmark family pair of the slow sweep ended 0.09 % above the exhaustive search)
SCREEN_SEEDS_OTHER = 48
#: alternations of Procrustes and DP per screened seed (fewer once a round gains less
#: than SCREEN_SETTLED of the value: 2 % changed no result on 170 real pairs and the test
#: families, 3 % lost 1 % on one real pair in an earlier trial)
SCREEN_ROUNDS = 2
SCREEN_SETTLED = 2e-2
#: a screened basin survives when its value is at most best + max(RATIO * best, GAP).
#: On the test families (tests/core/closed_families.py, 200 pairs at N = 40-80) the
#: exhaustive optimum's basin needed at most 0.034 above the best screened value (sharp,
#: nearly symmetric shapes: the coarse grid aliases their corners differently at each seed)
#: and at most 11 % of it on smooth ones; these margins are about twice that.
SCREEN_RATIO = 0.3
SCREEN_GAP = 0.07
#: the margin on a finer level of the ladder with L samples: RATIO and GAP times
#: sqrt(SCREEN_SAMPLES / L) (a finer grid's values are closer to the full problem's)
LEVEL_RATIO = 0.3
LEVEL_GAP = 0.07
#: deepest basins of the unwarped FFT score also solved at full resolution
FFT_SEEDS = 3
#: neighbours (samples either side) of the deepest unwarped basin also solved there
FFT_NEAR = 1
#: a level's solved candidates climb only within this share of the level's margin of the
#: best (each climb costs a few DPs; the full margin prunes again after the climbs)
CLIMB_MARGIN = 0.5
#: alternations of the FFT seeds at full resolution before the settle (which alternates every
#: survivor to the end; on 170 real pairs and the test families one round changed no result),
#: without a landmark term (with one: none, as measured). On (787, 27) of
#: bench_search_exactness.py the optimal seed was an FFT seed whose settle rounds stopped
#: short of the optimum's rotation (+3.00 %); 4 rounds first reach it (+0.00 %), 2 do not
#: (session of 25 Dec, 10:40 UTC)
FFT_ROUNDS = 4
#: ... only for the FFT seeds whose first DP is within this share of the best survivor (None:
#: all of them): 10 % keeps (787, 27) mended (5 % does not) at about 1.01 of the CPU time a
#: pair, all of them cost 1.07
FFT_TRY_MARGIN: float | None = 0.1
#: the candidates reaching the settle are those within this share of the full level's margin
SETTLE_MARGIN = 0.5
#: the settle restarts the winner (offset 0) and its ±2 neighbours (below) from their
#: unwarped Procrustes rotation, the exhaustive search's start (an earlier session found its
#: neighbours' restarts, alternated always, added nothing measurable; for the
#: runners-up see below: on a fresh real pair the optimum, 2.3 % below the winner, was the
#: neighbour of a runner-up 2.6 % above it, reached from its own unwarped rotation only, and
#: restarting the ±1 neighbours of runners-up within 3 % reached it, but on 200 further fresh
#: pairs moved one pair under 0.5 % and none under 2 %, for about 18 % more CPU a pair)
SETTLE_RESTARTS = (0, -2, 2)
#: ... the restarts at offsets other than 0 (plane pairs without landmarks only; with them
#: the winner restarts at its own seed alone) alternated only where their first DP is within
#: this share of the centre's value (None: always). On (789, 9) of bench_search_exactness.py
#: the optimal seed was the winner's +2 neighbour, tried from the winner's rotation 17° off
#: (+2.76 %); its restart from the unwarped rotation reaches the optimum (-0.40 %). The +2
#: restart alone cost 1.03 of the CPU time alternated always, 1.011-1.016 within 5 %; both
#: ±2 within 5 %, 1.022 on 3 170 real pairs with the same results as +2 alone (the −2 for
#: symmetry: nothing in the data prefers one side; session of 25 Dec, 10:40 UTC)
RESTART_TRY_MARGIN: float | None = 0.05
#: ... and the runners-up within RUNNER_RESTART_MARGIN of the lowest settled value these
#: offsets from theirs. On (786, 1) of bench_search_exactness.py the optimal seed settled as a
#: runner-up 0.6 % above the winner at a rotation 14° off, which its banded rounds did not
#: turn; (0,) within 2 % mends it, +3.82 % to +0.00 %, at 1.02-1.05 of the CPU time (on 300
#: pairs drawn afterwards, seeds 801-803, the same results as without it); within 1 % it
#: still does, at about 1.01 (session of 25 Dec, 10:40 UTC); all runners-up within
#: SETTLE_CLIMB restarting cost 1.18 in an earlier session
SETTLE_RESTARTS_RUNNERS: tuple[int, ...] = (0,)
RUNNER_RESTART_MARGIN = 0.01
#: settled candidates within this share of the best value climb to their neighbours too (a
#: survivor 1.3 % above the winner on a real pair climbed two seeds to the optimum, 2.3 %
#: below the winner; with the rotation ring, 0.03 instead of 0.015 brought (778, 13) of
#: bench_search_exactness.py from +3.45 % to +1.0 %, at 1.02 of the CPU time; 0.1 with
#: SETTLE_GAIN brought (788, 60), whose optimum sat next to a runner-up 7.7 % above the
#: winner, from +5.39 % to +0.04 %: on 2 270 real pairs 4 over 2 % instead of 6, at 0.97–1.0
#: of the CPU time)
SETTLE_CLIMB = 0.1
#: the settle's winner is solved and alternated on the full grid at the end, kept where
#: lower (grids the lean DP fills in full): on 100 fresh real pairs a winner's banded rounds
#: had stopped 2.3 % above the exhaustive search's full-grid rounds at the same seed
SETTLE_POLISH = True
#: the settle's survivors, its climbs' tries and the proxy's confirmed seeds stop alternating
#: once a round gains at most this share of the value, and the winner then alternates to the
#: end (most rounds after the first gain less; the time saved pays for SETTLE_CLIMB's wider
#: climbs). 1e-2 left a test-family pair 8e-7 above the exhaustive search at its seed (the
#: winner's rounds ended at another fixed point), 3e-3 and 1e-3 none
SETTLE_GAIN = 3e-3
#: the winner's settle climb tries the seeds up to this many samples either side (the
#: runners-up's up to SETTLE_REACH_RUNNERS): on a real pair the optimal seed was two samples
#: from the winner, the seed between them worse than both (+5 % with the ±1 climb)
SETTLE_REACH = 2
SETTLE_REACH_RUNNERS = 1
#: a settle climb's neighbour (not a restart) is alternated only where its first DP, from
#: the centre's rotation, is within this share of the centre's value (on 100 real pairs the
#: neighbours that won had first DPs at most 1.7 % above it; on 2 570 the same results as
#: alternating every one, 1e9, at 0.98 of the CPU time). Not with landmarks: on a soft-
#: landmark family pair of the slow sweep it ended 1.1 % above the exhaustive search
TRY_MARGIN = 0.05
#: alternations of a climb's neighbour before it is compared (its DP starts from the current
#: seed's rotation, already adapted: on 170 real pairs one more round changed no result)
CLIMB_ROUNDS = 0
#: alternations of a candidate solved on a coarser level of the ladder before the margin
#: prunes (unalternated, more candidates reached the full grid: at N = 400 three times its DPs)
REFINE_ROUNDS = 1
#: ... and on the full grid, whose survivors the settle alternates to the end (on 170 real
#: pairs and the test families one round there changed no result)
REFINE_ROUNDS_FULL = 0
#: smallest intermediate grid of the ladder
LADDER_MIN = 64
#: alternations of Procrustes and DP at full resolution (stops earlier once no round gains)
MAX_ROUNDS = 10
#: half-width (target samples) of the DP band around a nearby solution on fine grids
BAND_SAMPLES = 12
#: grids at least this fine use the band (coarser ones are cheap in full)
BAND_MIN_SAMPLES = 96
#: the largest DP step of the search at full resolution (refine, FFT seeds, settle) where
#: the problem's is larger (not with hard landmarks, ``exact``, or grids the screen covers):
#: a DP of steps up to 6 sums 123 stencil pieces a cell against 237 of steps up to 7 (the
#: default), and ranks the seeds and rotations the same way nearly always (on 370 real pairs
#: the same results against the exhaustive search; steps up to 5: 8 pairs above 0.5 % instead
#: of 4); its best candidates are then solved again with the problem's own steps
#: (``PROXY_MARGIN``). None: the search runs on the problem's steps throughout
PROXY_NEIGHBORHOOD: int | None = 6
#: the search's settled candidates within this share of its best value (at most
#: ``PROXY_KEEP`` seeds) are solved again with the problem's steps from their rotation, in a
#: band around their path, alternated (``SETTLE_GAIN``); the best of them climbs ``±PROXY_REACH``
PROXY_MARGIN = 0.02
PROXY_KEEP = 3
PROXY_REACH = 1
#: ... and restarts these offsets from it from their unwarped Procrustes rotation (on a test
#: family's pair the problem's steps alternated from the proxy's rotation stopped 0.012 %
#: above the exhaustive search's rounds from the unwarped one at the same seed)
PROXY_RESTARTS = (0,)
#: the other confirmed seeds within this share of the best climb ±PROXY_REACH too: the
#: proxy's steps can miss a seed's optimum at the foot of a cliff ((782, 98): seed 56 at
#: 0.2057 with steps up to 7, its neighbour 57 at 0.456; the proxy settled at 55, which
#: confirmed 3.2 % above the winner, and the winner ended 2.11 % above the optimum)
PROXY_RUNNERS = 0.05
#: rolled targets kept per level (a screen's seeds; bounded for the exhaustive search)
ROLL_CACHE = 2 * SCREEN_SEEDS
#: hard-landmark DP results kept per level for a repeated request
SOLVED_CACHE = 4 * SCREEN_SEEDS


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
    rot = kabsch(cross)  # every shift's rotation at once
    return SeedScores(cross=cross, score=np.einsum("nij,nji->n", rot, cross), rotation=rot)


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


def hard_path_exists(rows: np.ndarray, cols: np.ndarray, n_rows: int, n_cols: int,
                     neighborhood: int) -> bool:
    """Whether a DP path through the forced nodes ``(rows[k], cols[k])`` exists.

    The steps are the coprime pairs ``(a, b)``, ``1 <= a, b <= neighborhood``; between two
    forced nodes ``Δi`` rows and ``Δj`` columns apart, steps ``(1, b)`` (or ``(a, 1)``)
    reach them exactly when ``Δj <= K Δi`` and ``Δi <= K Δj``. ``rows``/``cols`` are
    interior node indices in increasing order; the ends (0, 0) and (n_rows-1, n_cols-1) are
    added here.
    """
    i = np.concatenate([[0], np.asarray(rows, dtype=np.int64), [n_rows - 1]])
    j = np.concatenate([[0], np.asarray(cols, dtype=np.int64), [n_cols - 1]])
    di, dj = np.diff(i), np.diff(j)
    k = int(neighborhood)
    return bool(np.all(di >= 1) and np.all(dj >= 1) and np.all(dj <= k * di)
                and np.all(di <= k * dj))


# -- solving one seed on one grid ------------------------------------------------------------
@dataclass(frozen=True)
class Solved:
    """A solved seed: the warp relative to the roll, its rotation and functional value.

    Attributes
    ----------
    index : int
        The seed as a sample of the full target grid (seed ``index / n``), or -1 for a seed
        off the grid (implied by hard landmarks).
    seed : float
        φ(0) in [0, 1).
    t, u : (P,) arrays
        The DP path, ``u`` relative to the seed.
    rotation : (d, d) array
    cost : float
        The functional's value (DP cost on this level's grid).
    settled_at : float
        The relative gain the last alternation of Procrustes and DP fell below (0: no round
        gains at all; inf: not settled yet).
    """

    index: int
    seed: float
    t: np.ndarray
    u: np.ndarray
    rotation: np.ndarray
    cost: float
    settled_at: float = np.inf

    def warp(self) -> Warp:
        """The circle map against the unrolled target (φ(0) = seed)."""
        return Warp(self.t, self.u + self.seed, closed=True)


class Level:
    """Source and landmark data on one grid size; the DP for a given seed.

    Parameters
    ----------
    problem : MatchProblem
    target : Curve
        The target in this orientation.
    s1 : (L,) array
        Landmark targets for this orientation.
    n : int
        Grid size (samples per curve).
    term : LandmarkTerm or None
    band : bool
        Allow the DP band around a nearby solution (fine grids, not exact; with hard
        landmarks the general kernel searches the band too).
    per_seed : bool
        Hard landmarks: solve each seed on its own through ``solve_dp`` (the reference the
        tests hold the prepared and batched :class:`~morph_app.core.dp.forced.ForcedDP`
        path to; the same values).
    like : Level, optional
        A level of the same pair on the same uniform grid whose samples (and prepared
        source) this one shares (the proxy level beside the fine one).
    """

    def __init__(self, problem: MatchProblem, target: Curve, s1: np.ndarray, n: int,
                 term: LandmarkTerm | None, band: bool = True, per_seed: bool = False,
                 like: Level | None = None):
        self.problem = problem
        self.target = target
        self.n = n
        self.s0 = np.mod(problem.pairs[:, 0], 1.0)
        self.s1 = np.mod(s1, 1.0)
        self.hard = problem.hard
        if like is not None and (like.n != n or like.target is not target or self.hard
                                 or like.problem.source is not problem.source):
            raise InternalError("only levels of one pair on one uniform grid share samples")
        self.grid: np.ndarray = (like.grid if like is not None else
                                 matching_grid(n, True, self.s0 if self.hard else ()))
        self.src: SampledCurve = (like.src if like is not None else
                                  sample_for_matching(problem.source, self.grid))
        self.term = term
        self.rotate = problem.rotation and problem.source.dim > 1
        self.band = band and n >= BAND_MIN_SAMPLES and not problem.exact
        self.solves = 0
        # uniform grids (no hard landmarks): one prepared DP for every solve of this level,
        # and each roll sampled once
        self.lean: LeanDP | None = (
            None if self.hard else
            like.lean.with_steps(problem.neighborhood)
            if like is not None and like.lean is not None else
            LeanDP(self.src.params, self.src.q, self.src.points, self.grid,
                   problem.neighborhood))
        # hard landmarks: the source prepared once, each roll's grid side once per seed
        self.forced = (ForcedDP(self.src.params, self.src.q, self.src.points,
                                problem.neighborhood) if self.hard and not per_seed else None)
        self._rolls: dict[float, SampledCurve] = {}
        self._targets: dict[float, ForcedTarget] = {}
        self._solved: dict[tuple, DPResult] = {}
        self._alternated: dict[tuple, Solved] = {}
        self._feasible: dict[float, bool] = {}
        self._unrolled: SampledCurve | None = None  # uniform grids: the roll to 0

    @contextmanager
    def on_full_grid(self) -> Iterator[None]:
        """Inside the block every DP of this level, first solves and alternation rounds,
        fills the full grid (``band`` off). The results it remembers (keyed without the
        band) are then full-grid ones: as good as a banded solve of the same key or better."""
        before = self.band
        self.band = False
        try:
            yield
        finally:
            self.band = before

    def share_rolls(self, other: Level) -> None:
        """Keep the rolled targets in ``other``'s store (the same target on the same uniform
        grid: the proxy level beside the fine one)."""
        if other.n != self.n or other.target is not self.target or other.hard or self.hard:
            raise InternalError("only levels of one target on one uniform grid share rolls")
        self._rolls = other._rolls

    def relative_s1(self, seed: float) -> np.ndarray:
        rel = np.mod(self.s1 - seed, 1.0)
        # a pair whose target is the seed itself sits at the seam: relative s1 is 0, not 1
        return np.where(rel > 1.0 - SEAM, 0.0, rel)

    def rolled(self, seed: float) -> SampledCurve:
        if self.hard and self.forced is None:
            return sample_rolled(self.target, seed,
                                 matching_grid(self.n, True, self.relative_s1(seed)))
        if seed not in self._rolls:
            if self.hard:
                grid = matching_grid(self.n, True, self.relative_s1(seed))
                self._remember(seed, sample_rolled(self.target, seed, grid))
            else:
                self._remember(seed, self._uniform_roll(seed))
        return self._rolls[seed]

    def _grid_shift(self, seed: float) -> int | None:
        """The node ``seed`` is on this level's uniform grid (None: between nodes)."""
        at = seed * self.n
        node = round(at)
        return node % self.n if abs(at - node) < SEAM * self.n else None

    def _uniform_roll(self, seed: float) -> SampledCurve:
        """The roll to ``seed`` on the uniform grid: at a grid node, the roll to 0 shifted
        (:func:`~morph_app.core.sampling.rolled_samples`: a full level's seeds always are
        nodes, and sampling each afresh was a tenth of a closed pair's time)."""
        shift = self._grid_shift(seed)
        if shift is None:
            return sample_rolled(self.target, seed, self.grid)
        if self._unrolled is None:
            self._unrolled = sample_rolled(self.target, 0.0, self.grid)
        return rolled_samples(self._unrolled, shift)

    def _remember(self, seed: float, rolled: SampledCurve) -> None:
        if len(self._rolls) >= ROLL_CACHE:  # the exhaustive search visits every seed
            del self._rolls[next(iter(self._rolls))]
        self._rolls[seed] = rolled

    def forced_target(self, tgt: SampledCurve, seed: float) -> ForcedTarget:
        """The grid side of hard-landmark solves against the roll ``tgt`` to ``seed``."""
        if seed not in self._targets:
            if len(self._targets) >= ROLL_CACHE:
                del self._targets[next(iter(self._targets))]
            rel = self.relative_s1(seed)
            term = replace(self.term, s1=rel) if self.term is not None else None
            assert self.forced is not None  # hard landmarks: the prepared ForcedDP
            self._targets[seed] = self.forced.target(tgt.params, tgt.points,
                                                     np.column_stack([self.s0, rel]), term)
        return self._targets[seed]

    def prefetch(self, seeds) -> None:
        """Sample the rolls to ``seeds`` at once (uniform grids only; others on demand)."""
        if self.hard:
            return
        # seeds at grid nodes are shifts of one sampling (see rolled): the others at once
        seeds = [s for s in dict.fromkeys(float(s) for s in seeds)
                 if s not in self._rolls and self._grid_shift(s) is None]
        if not seeds:
            return
        where = (np.asarray(seeds)[:, None] + self.grid[None, :]).ravel()
        pts = self.target.sample(where).reshape(len(seeds), len(self.grid), -1)
        for seed, rolled in zip(seeds, normalized_many(pts, self.grid, True), strict=True):
            self._remember(seed, rolled)

    def feasible(self, tgt: SampledCurve, seed: float) -> bool:
        """Hard landmarks: the roll keeps them in order and the steps can reach them."""
        if not self.hard:
            return True
        if self.forced is not None:  # rolls are kept per seed there: so is the answer
            if seed not in self._feasible:
                if len(self._feasible) >= ROLL_CACHE:
                    del self._feasible[next(iter(self._feasible))]
                self._feasible[seed] = self._feasible_roll(tgt, seed)
            return self._feasible[seed]
        return self._feasible_roll(tgt, seed)

    def _feasible_roll(self, tgt: SampledCurve, seed: float) -> bool:
        rel = self.relative_s1(seed)
        inner = (self.s0 > SEAM) & (self.s0 < 1.0 - SEAM)
        if not np.all(inner):
            # a pair at the source's start: only the seed at its target honours it
            at_start = ~inner
            return bool(np.all(np.abs(rel[at_start]) < SEAM)) and self._reachable(
                tgt, self.s0[inner], rel[inner])
        if np.any(rel < SEAM):
            return False                   # an interior source point sent to the seam
        return self._reachable(tgt, self.s0, rel)

    def _reachable(self, tgt: SampledCurve, s0: np.ndarray, rel: np.ndarray) -> bool:
        order = np.argsort(s0, kind="stable")
        rows = np.searchsorted(self.grid, s0[order] - SEAM)
        cols = np.searchsorted(tgt.params, rel[order] - SEAM)
        return hard_path_exists(rows, cols, len(self.grid), len(tgt.params),
                                self.problem.neighborhood)

    def dp(self, tgt: SampledCurve, seed: float, rot: np.ndarray,
           guide: Solved | None = None) -> DPResult:
        """The DP against ``tgt`` (the roll to ``seed``) with rotation ``rot``."""
        self.problem.check_cancel()
        if self.forced is not None:
            return self._forced_dp(tgt, seed, rot, guide)
        rel = self.relative_s1(seed)
        term = replace(self.term, s1=rel) if self.term is not None else None
        hard_pairs = np.column_stack([self.s0, rel]) if self.hard else None
        if self.lean is not None:
            # a solve asked for again (same seed, rotation and guide: about 6 % of a closed
            # MPEG-7 pair's) is taken from the last ones
            key = self._solve_key(seed, rot, guide)
            if key in self._solved:
                return self._solved[key]
            self.solves += 1
            band, guide_path = self._guide_band(seed, guide)
            res = self.lean.solve(turned(tgt.q, rot), tgt.points, term=term, guide=guide_path,
                                  band=band, exact=self.problem.exact,
                                  cancel=self.problem.cancel)
            self._keep(key, res)
            return res
        self.solves += 1
        band, guide_path = self._guide_band(seed, guide)
        return solve_dp(self.src.params, tgt.params, self.src.q, turned(tgt.q, rot),
                        neighborhood=self.problem.neighborhood, landmarks=term,
                        hard_pairs=hard_pairs, p0=self.src.points, p1=tgt.points,
                        guide=guide_path, band=band, cancel=self.problem.cancel,
                        exact=self.problem.exact)

    def _guide_band(self, seed: float, guide: Solved | None):
        """The band half-width and guide path of a DP near ``guide`` (0 and None: the full
        grid)."""
        if guide is None or not self.band:
            return 0, None
        # a nearby solution (coarser grid or neighbouring seed): search a band around it,
        # re-expressed relative to this seed (the DP widens to the full grid where the band
        # binds)
        band, shift = self._band_and_shift(seed, guide)
        gu = np.clip(guide.u + shift, 0.0, 1.0)
        return band, (guide.t, np.maximum.accumulate(gu))

    def _band_and_shift(self, seed: float, guide: Solved) -> tuple[int, float]:
        """The band half-width around ``guide`` at ``seed`` (wider by the seeds' distance)
        and the shift that re-expresses the guide's warp relative to ``seed``
        (:func:`circle_residual`'s formula in float arithmetic: the same numbers)."""
        apart = (seed - guide.seed + 0.5) % 1.0 - 0.5
        return (BAND_SAMPLES + int(round(abs(apart) * self.n)),
                (guide.seed - seed + 0.5) % 1.0 - 0.5)

    def _limits(self, seed: float, guide: Solved | None) -> Band:
        """The lean DP's cells for a solve at ``seed`` near ``guide``: ``lean.limits`` of
        :meth:`_guide_band`'s band and path, the guide's re-expression and its band in one
        compiled pass (the same band; uniform grids the compiled solves take)."""
        lean = self.lean
        assert lean is not None  # the compiled solves: uniform grids
        if guide is None or not self.band:
            one = lean.limits(None, 0, self.problem.exact)
        else:
            band, shift = self._band_and_shift(seed, guide)
            one = lean.limits_near(guide.t, guide.u, shift, band, self.problem.exact)
        assert one is not None  # plane_alternation_fits: no coarse-to-fine grid
        return one

    def _forced_dp(self, tgt: SampledCurve, seed: float, rot: np.ndarray,
                   guide: Solved | None) -> DPResult:
        """:meth:`dp` with hard landmarks through the prepared ForcedDP. The search asks
        for the same solve again (a climb's neighbour, then the settle's: about a third of
        its requests on the hands and the hard family), so the result of one seed,
        rotation and guide is kept (``solves`` counts the solves run)."""
        key = self._solve_key(seed, rot, guide)
        if key in self._solved:
            return self._solved[key]
        self.solves += 1
        band, guide_path = self._guide_band(seed, guide)
        assert self.forced is not None  # only called with one (see dp)
        res = self.forced.solve(self.forced_target(tgt, seed), turned(tgt.q, rot), guide=guide_path,
                                band=band, exact=self.problem.exact, cancel=self.problem.cancel)
        self._keep(key, res)
        return res

    def _solve_key(self, seed: float, rot: np.ndarray, guide: Solved | None) -> tuple:
        """What decides a solve on this level: the seed, the rotation and the guide (only
        where bands are used)."""
        used = guide if guide is not None and self.band else None
        return (seed, rot.tobytes(), None if used is None else
                (used.seed, used.t.tobytes(), used.u.tobytes()))

    def _keep(self, key: tuple, res: DPResult) -> None:
        if len(self._solved) >= SOLVED_CACHE:
            del self._solved[next(iter(self._solved))]
        self._solved[key] = res

    def dp_many(self, tgts: list[SampledCurve], seeds: list[float],
                rots: list[np.ndarray]) -> list[DPResult]:
        """:meth:`dp` without a guide for many seeds in one batch (uniform grids, or hard
        landmarks through :class:`~morph_app.core.dp.forced.ForcedDP`)."""
        self.problem.check_cancel()
        self.solves += len(tgts)
        if self.forced is not None:
            return self.forced.solve_many(
                [self.forced_target(tgt, seed) for tgt, seed in zip(tgts, seeds, strict=True)],
                [turned(tgt.q, rot) for tgt, rot in zip(tgts, rots, strict=True)],
                cancel=self.problem.cancel)
        terms: list[LandmarkTerm | None] | None = None
        if self.term is not None:
            terms = [replace(self.term, s1=self.relative_s1(seed)) for seed in seeds]
        q1s = np.stack([turned(tgt.q, rot) for tgt, rot in zip(tgts, rots, strict=True)])
        p1s = np.stack([tgt.points for tgt in tgts])
        assert self.lean is not None  # uniform grids (no hard landmarks)
        return self.lean.solve_many(q1s, p1s, terms=terms, cancel=self.problem.cancel)

    def solve_many(self, indices: list[int], seeds: list[float],
                   rots: list[np.ndarray | None], rounds: int,
                   settle: float = SETTLED) -> list[Solved | None]:
        """:meth:`solve` (without a guide) at many seeds, each round's DPs in one batch."""
        if (self.lean is None and self.forced is None) or self.band:
            return [self.solve(m, seed, rot, rounds, settle=settle)
                    for m, seed, rot in zip(indices, seeds, rots, strict=True)]
        self.prefetch(seeds)
        rolls = [self.rolled(seed) for seed in seeds]
        # infeasible seeds (hard landmarks) are None before any DP, as in solve()
        live = [p for p, (tgt, seed) in enumerate(zip(rolls, seeds, strict=True))
                if self.feasible(tgt, seed)]
        if len(live) < len(seeds):
            out: list[Solved | None] = [None] * len(seeds)
            got = self.solve_many([indices[p] for p in live], [seeds[p] for p in live],
                                  [rots[p] for p in live], rounds, settle=settle) if live else []
            for p, cand in zip(live, got, strict=True):
                out[p] = cand
            return out
        tgts = rolls
        start = [self.start_rotation(tgt) if rot is None or not self.rotate else rot
                 for tgt, rot in zip(tgts, rots, strict=True)]
        if self._plane_compiled():
            # every seed's DP and rounds in one compiled call: the same DPs and rounds as
            # the batches below
            return self._solve_many_compiled(indices, seeds, start, tgts, rounds, settle)
        cands = [
            Solved(index=m, seed=seed, t=dp.t, u=dp.u, rotation=rot, cost=dp.cost)
            for m, seed, rot, dp in zip(indices, seeds, start,
                                        self.dp_many(tgts, seeds, start), strict=True)]
        if not self.rotate:
            return [replace(c, settled_at=0.0) for c in cands]
        active = list(range(len(cands)))
        for _ in range(rounds):
            if not active:  # every seed settled in the last round
                break
            # one alternation of every seed still gaining, as in alternate()
            moving, new_rots = [], []
            if self.hard:  # a grid per roll
                found = path_rotations_each(self.src, [tgts[p] for p in active],
                                            [(cands[p].t, cands[p].u) for p in active])
            else:
                found = path_rotations(self.src, [tgts[p] for p in active],
                                       [(cands[p].t, cands[p].u) for p in active])
            # how far each rotation moved, the whole round at once
            moved = np.max(np.abs(np.asarray(found) - np.asarray([cands[p].rotation
                                                                   for p in active])),
                           axis=(1, 2))
            for p, new_rot, step in zip(active, found, moved, strict=True):
                c = cands[p]
                if step <= ROTATION_SAME:
                    cands[p] = replace(c, settled_at=0.0)
                else:
                    moving.append(p)
                    new_rots.append(new_rot)
            if not moving:
                break
            dps = self.dp_many([tgts[p] for p in moving], [cands[p].seed for p in moving],
                               new_rots)
            active = []
            for p, new_rot, dp in zip(moving, new_rots, dps, strict=True):
                c = cands[p]
                if dp.cost >= c.cost - COST_TIE:
                    cands[p] = replace(c, settled_at=0.0)
                    continue
                settled = c.cost - dp.cost <= settle * max(dp.cost, 1e-12)
                cands[p] = Solved(index=c.index, seed=c.seed, t=dp.t, u=dp.u, rotation=new_rot,
                                  cost=dp.cost, settled_at=settle if settled else np.inf)
                if not settled:
                    active.append(p)
        result: list[Solved | None] = list(cands)
        return result

    def _solve_many_compiled(self, indices: list[int], seeds: list[float],
                             rots: list[np.ndarray], tgts: list[SampledCurve], rounds: int,
                             settle: float) -> list[Solved | None]:
        """:meth:`solve_many` in one kernel call (:func:`~.alternation.solve_plane_many`):
        each seed's full-grid DP from its rotation, then its rounds, unbanded as this
        level's (:meth:`_plane_compiled` holds and the level has no band)."""
        self.problem.check_cancel()
        lean = self.lean
        assert lean is not None and not self.band  # solve_many and _plane_compiled checked
        count = len(tgts)
        # tiled, not broadcast: a broadcast batch of one is a read-only contiguous array,
        # which numba would compile the kernel for again
        got = solve_plane_many(lean, np.stack([tgt.q for tgt in tgts]), np.stack(rots),
                               np.tile(lean.full.lo, (count, 1)),
                               np.tile(lean.full.hi, (count, 1)),
                               np.zeros(count, dtype=bool), rounds, settle, 0)
        out: list[Solved | None] = []
        for m, seed, tgt, one in zip(indices, seeds, tgts, got, strict=True):
            alt = one.alternated
            self.solves += alt.solves
            out.append(Solved(index=m, seed=seed, t=self.src.params[alt.rows],
                              u=tgt.params[alt.cols], rotation=alt.rotation, cost=alt.cost,
                              settled_at=_settled_at(alt, settle)))
        return out

    def start_rotation(self, tgt: SampledCurve) -> np.ndarray:
        """The unwarped Procrustes rotation against the roll (identity without rotation)."""
        if not self.rotate:
            return np.eye(self.src.q.shape[1])
        return optimal_rotation(self.src, tgt, Warp.identity())

    def solve(self, index: int, seed: float, rot: np.ndarray | None, rounds: int,
              guide: Solved | None = None, settle: float = SETTLED) -> Solved | None:
        """DP at ``seed``, then up to ``rounds`` alternations (until one gains less than
        ``settle`` of the value); None where infeasible."""
        tgt = self.rolled(seed)
        if not self.feasible(tgt, seed):
            return None
        if rot is None or not self.rotate:
            rot = self.start_rotation(tgt)
        if self._plane_compiled():
            key = self._solve_key(seed, rot, guide)
            if key not in self._solved:
                return self._solve_compiled(index, seed, rot, rounds, guide, settle, tgt, key)
        dp = self.dp(tgt, seed, rot, guide)
        cand = Solved(index=index, seed=seed, t=dp.t, u=dp.u, rotation=rot, cost=dp.cost)
        return self.alternate(cand, rounds, tgt, settle=settle)

    def ring_fits(self) -> bool:
        """Whether the rotation ring (:mod:`rotation_ring`) screens this level: plane curves,
        uniform grids, no landmark term, the rotation free, a grid it takes, not ``exact``
        (whatever the kernel tier: the ring does not call the fused fill)."""
        return (self.lean is not None and self.term is None and self.rotate
                and self.src.q.shape[1] == 2 and self.n + 1 <= RING_MAX_NODES
                and not self.problem.exact)

    def _plane_compiled(self) -> bool:
        """Whether a solve and its alternation run as one compiled call (:mod:`alternation`:
        plane curves, uniform grids, no landmark term, the rotation free)."""
        return (self.term is None and self.rotate
                and plane_alternation_fits(self.lean, self.src.q.shape[1], self.band,
                                           self.problem.exact))

    def solve_each(self, asks: Sequence[tuple[int, float, np.ndarray | None, Solved | None]],
                   rounds: int, settle: float = SETTLED,
                   tops: Sequence[float] | None = None) -> list[Solved | None]:
        """:meth:`solve` for each ``(index, seed, rotation, guide)`` of ``asks``, the compiled
        solves of them in one kernel call (a climb's neighbours, a level's candidates: one call
        instead of one each).

        The same values as one by one: the asks found in the remembered solves are answered
        as :meth:`solve` answers them, the others solved and remembered in the batch. (One by
        one, an early ask's result could push a later ask's out of the bounded store and have
        it solved again: ``solves`` may then count fewer here.) With ``tops`` an ask whose
        first DP's value is above its limit is not alternated (as :meth:`solve` with no
        rounds answers it).
        """
        tops = [np.inf] * len(asks) if tops is None else list(tops)
        if not self._plane_compiled():
            return [self._solve_below(m, seed, rot, rounds, guide, settle, top)
                    for (m, seed, rot, guide), top in zip(asks, tops, strict=True)]
        out: list[Solved | None] = [None] * len(asks)
        where, rots, tgts, keys, limits = [], [], [], [], []
        lean = self.lean
        assert lean is not None  # _plane_compiled checked it
        for p, (m, seed, rot, guide) in enumerate(asks):
            tgt = self.rolled(seed)  # compiled: uniform grids, every seed feasible
            rot = self.start_rotation(tgt) if rot is None else rot
            key = self._solve_key(seed, rot, guide)
            if key in self._solved:  # asked for before: as solve() answers it
                out[p] = self._solve_below(m, seed, rot, rounds, guide, settle, tops[p])
                continue
            one = self._limits(seed, guide)
            where.append(p)
            rots.append(rot)
            tgts.append(tgt)
            keys.append(key)
            limits.append(one)
        if where:
            self.problem.check_cancel()
            got = solve_plane_many(
                lean, np.stack([tgt.q for tgt in tgts]), np.stack(rots),
                np.stack([one.lo for one in limits]), np.stack([one.hi for one in limits]),
                [one is not lean.full for one in limits], rounds, settle,
                BAND_SAMPLES if self.band else 0, tops=[tops[p] for p in where])
            for p, rot, tgt, key, one_got in zip(where, rots, tgts, keys, got, strict=True):
                m, seed = asks[p][0], asks[p][1]
                out[p] = self._compiled_solved(m, seed, rot, rounds, settle, tgt, key, one_got)
        return out

    def _solve_below(self, index: int, seed: float, rot: np.ndarray | None, rounds: int,
                     guide: Solved | None, settle: float, top: float) -> Solved | None:
        """:meth:`solve`, its rounds only where the first DP's value is at most ``top``."""
        if top == np.inf:
            return self.solve(index, seed, rot, rounds, guide=guide, settle=settle)
        first = self.solve(index, seed, rot, 0, guide=guide, settle=settle)
        if first is None or first.cost > top:
            return first
        return self.alternate(first, rounds, settle=settle)

    def _solve_compiled(self, index: int, seed: float, rot: np.ndarray, rounds: int,
                        guide: Solved | None, settle: float, tgt: SampledCurve,
                        key: tuple) -> Solved:
        """:meth:`solve` in one kernel call: the DP as :meth:`dp` solves it (its band, the
        full grid where the path touches it), then :meth:`alternate`; both remembered as
        those methods remember them."""
        self.problem.check_cancel()
        lean = self.lean
        assert lean is not None  # _plane_compiled checked it
        limits = self._limits(seed, guide)
        got = solve_plane(lean, tgt.q, rot, limits.lo, limits.hi, limits is not lean.full,
                          rounds, settle, BAND_SAMPLES if self.band else 0)
        return self._compiled_solved(index, seed, rot, rounds, settle, tgt, key, got)

    def _compiled_solved(self, index: int, seed: float, rot: np.ndarray, rounds: int,
                         settle: float, tgt: SampledCurve, key: tuple,
                         got: PlaneSolve) -> Solved:
        """Where a compiled solve ended; its first DP and its alternation remembered as
        :meth:`dp` and :meth:`alternate` remember theirs."""
        lean = self.lean
        assert lean is not None  # compiled: the lean DP solved it
        self.solves += got.alternated.solves
        first = DPResult(t=lean.t[got.rows], u=lean.u[got.cols], cost=got.cost,
                         band_bound=got.band_bound)
        self._keep(key, first)
        start = Solved(index=index, seed=seed, t=first.t, u=first.u, rotation=rot,
                       cost=first.cost)
        return self._alternated_solved(start, rounds, settle, tgt, got.alternated)

    def alternate(self, cand: Solved, rounds: int, tgt: SampledCurve | None = None,
                  settle: float = SETTLED) -> Solved:
        """Alternate Procrustes and DP from a solved seed while a round gains more than
        ``settle`` relative to the value."""
        if not self.rotate or cand.settled_at <= settle:
            return replace(cand, settled_at=0.0) if not self.rotate else cand
        tgt = self.rolled(cand.seed) if tgt is None else tgt
        if self._plane_compiled():
            nodes = path_nodes(self.src.params, tgt.params, cand.t, cand.u)
            if nodes is not None:
                return self._alternate_compiled(cand, rounds, tgt, settle, nodes)
        for _ in range(rounds):
            new_rot = path_rotation(self.src, tgt, cand.t, cand.u)
            if np.max(np.abs(new_rot - cand.rotation)) <= ROTATION_SAME:
                return replace(cand, settled_at=0.0)
            dp = self.dp(tgt, cand.seed, new_rot, cand)
            if dp.cost >= cand.cost - COST_TIE:
                return replace(cand, settled_at=0.0)
            gain = cand.cost - dp.cost
            settled = gain <= settle * max(dp.cost, 1e-12)
            cand = Solved(index=cand.index, seed=cand.seed, t=dp.t, u=dp.u, rotation=new_rot,
                          cost=dp.cost, settled_at=settle if settled else np.inf)
            if settled:
                break
        return cand

    def _alternate_compiled(self, cand: Solved, rounds: int, tgt: SampledCurve, settle: float,
                            nodes: tuple[np.ndarray, np.ndarray]) -> Solved:
        """:meth:`alternate` in one kernel call (:mod:`alternation`: the same rounds, bands
        and fills as the loop, for plane curves on uniform grids without a landmark term).
        An alternation asked for again (the same candidate: a climb's neighbour, then the
        settle's) is taken from the last ones."""
        key = self._alternation_key(cand, rounds, settle)
        if key in self._alternated:
            return self._alternated[key]
        self.problem.check_cancel()
        assert self.lean is not None  # plane_alternation_fits checked it
        # the guide is the candidate itself (same seed): the band is BAND_SAMPLES wide
        got = alternate_plane(self.lean, tgt.q, nodes[0], nodes[1], cand.rotation, cand.cost,
                              rounds, settle, BAND_SAMPLES if self.band else 0)
        self.solves += got.solves
        return self._alternated_solved(cand, rounds, settle, tgt, got)

    @staticmethod
    def _alternation_key(cand: Solved, rounds: int, settle: float) -> tuple:
        return ("alternate", cand.seed, cand.cost, cand.rotation.tobytes(), cand.t.tobytes(),
                cand.u.tobytes(), rounds, settle)

    def _alternated_solved(self, cand: Solved, rounds: int, settle: float,
                           tgt: SampledCurve, got: Alternated) -> Solved:
        """The Solved where a compiled alternation from ``cand`` ended, remembered under
        the key :meth:`_alternate_compiled` looks up."""
        out = Solved(index=cand.index, seed=cand.seed, t=self.src.params[got.rows],
                     u=tgt.params[got.cols], rotation=got.rotation, cost=got.cost,
                     settled_at=_settled_at(got, settle))
        if got.ended == ENDED_ABOVE:  # no round ran: not the alternation of that key
            return out
        key = self._alternation_key(cand, rounds, settle)
        if len(self._alternated) >= SOLVED_CACHE:
            del self._alternated[next(iter(self._alternated))]
        self._alternated[key] = out
        return out


def _settled_at(got: Alternated, settle: float) -> float:
    """:attr:`Solved.settled_at` of where a compiled alternation ended."""
    return {ENDED_STILL: 0.0, ENDED_SETTLED: settle}.get(got.ended, np.inf)


# -- the search ------------------------------------------------------------------------------
def _admissible(seeds: np.ndarray, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
    """Seeds whose roll keeps hard pairs in cyclic order and off the seam."""
    if len(s0) == 0:
        return np.ones(len(seeds), dtype=bool)
    order = np.argsort(s0, kind="stable")
    rel = np.mod(s1[order][None, :] - seeds[:, None], 1.0)
    ok = np.all(rel > SEAM, axis=1) & np.all(rel < 1.0 - SEAM, axis=1)
    if len(s0) > 1:
        ok &= np.all(np.diff(rel, axis=1) > 0.0, axis=1)
    return ok


def _ring_minima(values: np.ndarray) -> list[int]:
    """Positions of the finite local minima of ``values`` around the circle (plateaus
    count once, at their first position)."""
    values = np.asarray(values, dtype=float)
    n = len(values)
    if n == 0:
        return []
    # np.roll's neighbours, by slices (np.roll is most of this function's time)
    left = np.concatenate((values[-1:], values[:-1]))
    right = np.concatenate((values[1:], values[:1]))
    bottom = (values < left) & (values <= right)
    bottom[0] |= values[0] == left[0] and values[0] <= right[0]  # a plateau across the start
    if n == 1:
        bottom[:] = True
    out = np.flatnonzero(bottom & np.isfinite(values))
    if not len(out):  # every value equal (a circle): any seed is a basin
        out = np.flatnonzero(np.isfinite(values))[:1]
    return out.tolist()


def _distinct(cands: list[Solved]) -> list[Solved]:
    """``cands`` without repeats (the same seed and rotation), in order."""
    seen: set[tuple[int, bytes]] = set()
    out = []
    for c in cands:
        key = (c.index, c.rotation.tobytes())
        if key not in seen:
            seen.add(key)
            out.append(c)
    return out


def _survivors(cands: list[Solved], ratio: float, gap: float) -> list[Solved]:
    """The candidates within ``max(ratio * best, gap)`` of the best, best first, one per
    seed."""
    if not cands:
        return []
    best = min(c.cost for c in cands)
    limit = best + max(ratio * max(best, 0.0), gap)
    kept: dict[int, Solved] = {}
    for c in sorted(cands, key=lambda c: c.cost):
        if c.cost <= limit and c.index not in kept:
            kept[c.index] = c
    return list(kept.values())


class SeedSearch:
    """Seed, rotation and warp for one orientation of the target (see the module notes).

    Parameters
    ----------
    problem : MatchProblem
    target : Curve
        The target in this orientation (reversed where reversal is tried).
    s1 : (L,) array
        Landmark targets for this orientation.
    per_seed : bool
        Hard landmarks: every level solves seed by seed through ``solve_dp`` (see
        :class:`Level`; the reference path of the tests).
    """

    def __init__(self, problem: MatchProblem, target: Curve, s1: np.ndarray,
                 per_seed: bool = False):
        self.problem = problem
        self.target = target
        self.s1 = np.asarray(s1, dtype=float)
        self.n = problem.n_samples
        self.term = problem.term(self.s1)
        self.per_seed = per_seed
        self.fine = Level(problem, target, self.s1, self.n, self.term, per_seed=per_seed)
        self.levels: list[Level] = [self.fine]
        #: the level the full-resolution stages search on: the full grid with fewer steps
        #: where that is cheaper (``PROXY_NEIGHBORHOOD``), else the fine level itself
        self.top = self._proxy_level() or self.fine
        uniform = uniform_params(self.n, True)
        if problem.hard:  # the fine grid has the landmarks as nodes: sample uniformly here
            src_u = sample_for_matching(problem.source, np.append(uniform, 1.0))
            tgt_u = sample_for_matching(target, np.append(uniform, 1.0))
        else:  # the fine level's own samples (the same uniform grid)
            src_u, tgt_u = self.fine.src, self.fine.rolled(0.0)
        self.scores = seed_scores(src_u.q, tgt_u.q, rotation=self.fine.rotate)
        self.allowed = (_admissible(uniform, self.fine.s0, self.fine.s1) if problem.hard
                        else np.ones(self.n, dtype=bool))
        #: what the search saw, for :class:`~morph_app.core.problem.SeedCosts`: the
        #: screen's (seed indices, costs, grid size) and the seeds refined after it
        self.screen: tuple[np.ndarray, np.ndarray, int] | None = None
        self.refined: np.ndarray = np.zeros(0)

    # -- public ------------------------------------------------------------------------------
    def forced_seed(self) -> float | None:
        """The seed a hard pair at the source's start fixes (None without one)."""
        if not self.problem.hard:
            return None
        at_start = np.abs(circle_residual(self.fine.s0, 0.0)) < SEAM
        return float(self.fine.s1[np.argmax(at_start)]) if np.any(at_start) else None

    def gradient_start(self) -> Solved:
        """The start of gradient descent alone: the best unwarped shift (and soft landmarks
        for a slope of one), with its rotation; an identity warp relative to the seed."""
        value = self.scores.energy.copy()
        if self.term is not None and self.term.active:
            res = circle_residual(uniform_params(self.n, True)[:, None] + self.fine.s0[None, :],
                                  self.fine.s1[None, :])
            value = value + self.term.lam * np.sum(res * res, axis=1)
        m = int(np.argmin(np.where(self.allowed, value, np.inf)))
        return Solved(index=m, seed=m / self.n, t=np.array([0.0, 1.0]),
                      u=np.array([0.0, 1.0]), rotation=self.scores.rotation[m], cost=np.nan)

    def run(self) -> Solved | None:
        """The best seed at full resolution; None when no seed is feasible (hard landmarks
        the step set cannot honour from any start)."""
        forced = self.forced_seed()
        if forced is not None:
            best = self.fine.solve(-1, forced, None, MAX_ROUNDS)
            return None if best is None else self.fine.alternate(best, MAX_ROUNDS, settle=0.0)
        if self.problem.exact:
            return self._exhaustive()
        survivors = self._screen(self._screen_level())
        for k, level in enumerate(self._ladder() if survivors else []):
            shrink = np.sqrt(SCREEN_SAMPLES / level.n)
            survivors = self._refine(level, survivors, LEVEL_RATIO * shrink, LEVEL_GAP * shrink,
                                     guided=k > 0)
        if not survivors and self.problem.hard and self.n > SCREEN_SAMPLES:
            # hard landmarks that the coarse grids cannot place (pairs closer than their
            # spacing): screen every admissible seed on the full grid instead
            survivors = self._screen(self.fine)
        survivors = self._with_fft_seeds(survivors)
        self.refined = np.array(sorted(self._seed(c.index) for c in survivors
                                       if c.index >= 0))
        shrink = np.sqrt(SCREEN_SAMPLES / self.n) * SETTLE_MARGIN
        survivors = _survivors(survivors, LEVEL_RATIO * shrink, LEVEL_GAP * shrink)
        return self._settle(survivors) if survivors else self._implied()

    @property
    def solves(self) -> int:
        return sum(level.solves for level in self.levels)

    # -- stages ------------------------------------------------------------------------------
    def seed_costs(self, chosen: float, reversed_target: bool):
        """The screen as :class:`~morph_app.core.problem.SeedCosts` (None when no screen
        ran: a hard pair at the source's start fixed the seed)."""
        if self.screen is None:
            return None
        ring, costs, samples = self.screen
        order = np.argsort(ring, kind="stable")
        return SeedCosts(seeds=ring[order] / self.n, costs=costs[order], samples=int(samples),
                         rigid=self.scores.energy.copy(),
                         rigid_seeds=np.arange(self.n) / self.n, refined=self.refined.copy(),
                         chosen=float(np.mod(chosen, 1.0)), reversed=bool(reversed_target))

    def _seed(self, m: int) -> float:
        return (m % self.n) / self.n

    def _start(self, m: int) -> np.ndarray | None:
        # the unwarped Procrustes rotation of the uniform grids (None: the level computes it
        # on its own grid, as hard-landmark grids are not uniform)
        return None if self.problem.hard else self.scores.rotation[m % self.n]

    def _level(self, n: int, neighborhood: int | None = None,
               like: Level | None = None) -> Level:
        """A level of ``n`` samples, with steps up to ``neighborhood`` (None: the problem's),
        sharing ``like``'s samples where given."""
        problem = (self.problem if neighborhood is None else
                   replace(self.problem, neighborhood=neighborhood))
        level = Level(problem, self.target, self.s1, n, self.term, per_seed=self.per_seed,
                      like=like)
        self.levels.append(level)
        return level

    def _proxy_level(self) -> Level | None:
        """The full grid with steps up to ``PROXY_NEIGHBORHOOD`` (None: the fine level
        searches itself: no smaller step set, hard landmarks, ``exact``, or a grid the
        screen covers)."""
        steps = PROXY_NEIGHBORHOOD
        if (steps is None or self.problem.hard or self.problem.exact
                or self.problem.neighborhood <= steps or self.n <= SCREEN_SAMPLES):
            return None
        level = self._level(self.n, steps, like=self.fine)
        level.share_rolls(self.fine)
        return level

    def _exhaustive(self) -> Solved | None:
        """Every seed of the grid at full resolution (the reference search itself)."""
        best = None
        costs = np.full(self.n, np.inf)
        for m in np.flatnonzero(self.allowed):
            self.problem.check_cancel()
            cand = self.fine.solve(int(m), self._seed(int(m)), self._start(int(m)), MAX_ROUNDS)
            if cand is not None:
                cand = self.fine.alternate(cand, MAX_ROUNDS, settle=0.0)
                costs[m] = cand.cost
                if best is None or cand.cost < best.cost:
                    best = cand
        self.screen = (np.arange(self.n), costs, self.n)
        return best

    def _screen_level(self) -> Level:
        if self.n <= SCREEN_SAMPLES:
            return self.fine
        if self.problem.neighborhood <= SCREEN_NEIGHBORHOOD or self.problem.hard:
            return self._level(SCREEN_SAMPLES)
        # a coarse grid's values only rank the seeds: the smaller step set is enough there
        # and several times cheaper (the finer levels use the problem's own)
        return self._level(SCREEN_SAMPLES, SCREEN_NEIGHBORHOOD)

    def _screen(self, level: Level) -> list[Solved]:
        """DP on ``level`` at every screening seed (every seed on the full grid); the basins
        within the margin."""
        ring_on = RING_MODE != "off" and level is not self.fine and level.ring_fits()
        seeds = SCREEN_SEEDS if ring_on else SCREEN_SEEDS_OTHER
        count = self.n if level is self.fine else min(self.n, seeds)
        ring = list(dict.fromkeys(int(round(k * self.n / count)) % self.n
                                  for k in range(count)))
        values = np.full(len(ring), np.inf)
        solved: list[Solved | None] = [None] * len(ring)
        extra = []
        todo = [(pos, m) for pos, m in enumerate(
            ring + [m for m in dict.fromkeys(self._implied_indices()) if m not in ring])
            if self.allowed[m]]
        self.problem.check_cancel()
        if RING_MODE not in ("ring", "union", "off"):
            raise InternalError(f"RING_MODE is {RING_MODE!r}: ring, union or off")
        got: list[Solved | None]
        if ring_on and RING_MODE == "ring":
            got = [None] * len(todo)
        else:
            got = level.solve_many([m for _, m in todo], [self._seed(m) for _, m in todo],
                                   [self._start(m) for _, m in todo], SCREEN_ROUNDS,
                                   settle=SCREEN_SETTLED)
        ring_made: set[int] = set()  # id() of the candidates the ring made
        if ring_on:
            got, turned_basins, ring_made = self._with_ring(level, todo, got, len(ring))
            extra.extend(turned_basins)
        for (pos, _), cand in zip(todo, got, strict=True):
            if cand is None:
                continue
            if pos < len(ring):
                values[pos], solved[pos] = cand.cost, cand
            else:
                extra.append(cand)
        if self.screen is None:  # the first screen is the one users see
            self.screen = (np.array(ring), values.copy(), level.n)
        # the bottom of each basin along the ring of seeds (its neighbours are reached by
        # the climbs of the finer levels), and the landmark-implied seeds; hard landmarks
        # make the landscape jump where pairs snap to other nodes, so there every screened
        # seed within the margin goes on
        bottoms = (np.flatnonzero(np.isfinite(values)) if self.problem.hard
                   else _ring_minima(values))
        # a basin's bottom has a finite value: it was solved
        basins = _distinct([c for c in (solved[p] for p in bottoms) if c is not None] + extra)
        if ring_on and RING_ROUNDS > 0:
            basins = self._alternate_ring(level, basins, ring_made)
        survivors = _survivors(basins, SCREEN_RATIO, SCREEN_GAP)
        if level is not self.fine:
            return survivors
        # the screen ran at full size: climb between the screened seeds there
        return self._refine(level, survivors, SCREEN_RATIO, SCREEN_GAP, step=1,
                            solved_here=True)

    def _alternate_ring(self, level: Level, basins: list[Solved],
                        ring_made: set[int]) -> list[Solved]:
        """The ring's candidates (``id`` in ``ring_made``) that the screen's margin keeps
        (:func:`_survivors`: the lowest of each seed) solved at their ring rotation on
        ``level`` and alternated ``RING_ROUNDS`` times; the others as they are. (The ring's
        15° steps leave a rotation up to 7.5° off: on two nearly symmetric test-family pairs
        the full-resolution solves from the ring's rotations ended 0.2 % and 6 % above the
        exhaustive search.)"""
        keep = _survivors(basins, SCREEN_RATIO, SCREEN_GAP)
        from_ring = [c for c in keep if id(c) in ring_made]
        if not from_ring:
            return basins
        got = level.solve_many([c.index for c in from_ring], [c.seed for c in from_ring],
                               [c.rotation for c in from_ring], RING_ROUNDS,
                               settle=SCREEN_SETTLED)
        # the alternated solve replaces the ring's candidate even where it does not gain: its
        # first DP is the ring's at that rotation (up to rounding: the ring rolls a base, the
        # level samples the seed) and it has a path, where the ring's candidate has none
        solved = {id(c): g for c, g in zip(from_ring, got, strict=True) if g is not None}
        return [solved.get(id(c), c) for c in basins]

    def _with_ring(self, level: Level, todo: list[tuple[int, int]], got: list[Solved | None],
                   n_ring: int) -> tuple[list[Solved | None], list[Solved], set[int]]:
        """Each seed of ``todo`` (its first ``n_ring`` the ring of screened seeds) at the
        ring's fixed rotations (one kernel call, :mod:`rotation_ring`): a seed's candidate
        is the ring's best where that is lower than ``got``'s; and the local minima of the
        (seed, rotation) torus as further candidates. Returns those two lists and the
        ``id`` of every candidate the ring made."""
        lean = level.lean
        assert lean is not None
        seeds = [self._seed(m) for _, m in todo]
        targets = ring_targets(np.array(seeds), level.n, lambda at: level.rolled(at).q,
                               prefetch=level.prefetch)
        turns = ring_turns()
        values = ring_values(lean.q0, lean.a_sum, float(lean.du[0]), targets, lean.stencil)
        level.solves += len(seeds)
        identity = np.array([0.0, 1.0])

        made: set[int] = set()

        def cand(p: int, r: int) -> Solved:
            one = Solved(index=todo[p][1], seed=seeds[p], t=identity, u=identity,
                         rotation=turns[r].copy(), cost=float(values[p, r]))
            made.add(id(one))
            return one

        out = list(got)
        rows = np.argmin(values, axis=1)
        lows = values[np.arange(len(seeds)), rows]
        for p, (r, low) in enumerate(zip(rows.tolist(), lows.tolist(), strict=True)):
            here = out[p]
            if here is None or low < here.cost - COST_TIE:
                out[p] = cand(p, r)
        torus = values[:sum(1 for pos, _ in todo if pos < n_ring)]
        if len(torus) < 3:
            return out, [], made
        # every local minimum of the (seed, rotation) torus near the best is a candidate
        # too (the basins' bottoms among them once more: the screen drops the repeats, and
        # its margin keeps the lowest of each seed): the coarse values jump from seed to
        # seed, so a seed whose best rotation loses to a neighbour's can hold the optimum
        lowest = np.ones_like(torus, dtype=bool)
        wrapped = np.pad(torus, 1, mode="wrap")  # [1 - dp + p, 1 - dr + r]: the roll by (dp, dr)
        n_p, n_r = torus.shape
        for dp in (-1, 0, 1):
            for dr in (-1, 0, 1):
                if dp or dr:
                    lowest &= torus <= wrapped[1 - dp:1 - dp + n_p, 1 - dr:1 - dr + n_r]
        best = min(c.cost for c in out if c is not None)
        limit = best + RING_BASIN_SHARE * max(SCREEN_RATIO * best, SCREEN_GAP)
        basins = [cand(int(p), int(r)) for p, r in zip(*np.nonzero(lowest), strict=True)
                  if torus[p, r] <= limit]
        return out, basins, made

    def _implied_indices(self) -> list[int]:
        """Grid seeds next to the seed the landmark pairs imply."""
        if len(self.fine.s0) == 0:
            return []
        implied = landmark_seed(np.column_stack([self.fine.s0, self.fine.s1]))
        if implied is None:
            return []
        return [int(np.floor(implied * self.n)) % self.n, int(np.ceil(implied * self.n)) % self.n]

    def _implied(self) -> Solved | None:
        """No grid seed is admissible (hard pairs close together): the implied seed."""
        if len(self.fine.s0) == 0:
            return None
        implied = landmark_seed(np.column_stack([self.fine.s0, self.fine.s1]))
        if implied is None:
            return None
        return self.fine.solve(-1, implied, None, MAX_ROUNDS)

    def _with_fft_seeds(self, survivors: list[Solved]) -> list[Solved]:
        """``survivors`` and the deepest ``FFT_SEEDS`` basins of the unwarped score (every
        shift at once, :func:`seed_scores`; the deepest with its ``FFT_NEAR`` neighbours)
        solved at full resolution from their unwarped
        Procrustes rotation, in a band around the identity (the exhaustive search's start
        at those seeds), and those whose first DP is within ``FFT_TRY_MARGIN`` of the best
        survivor alternated ``FFT_ROUNDS`` times (without a landmark term). The coarse
        screen aliases sharp outlines differently at each seed; the unwarped score at full
        resolution does not."""
        if self.problem.hard or FFT_SEEDS == 0:
            return survivors
        energy = np.where(self.allowed, self.scores.energy, np.inf)
        minima = sorted(_ring_minima(energy), key=lambda m: energy[m])[:FFT_SEEDS]
        if minima:  # and the deepest one's neighbours (flat bottoms have several pits)
            near = [(minima[0] + off) % self.n for off in range(-FFT_NEAR, FFT_NEAR + 1)]
            minima += [m for m in near if m not in minima and self.allowed[m]]
        have = {c.index: c for c in survivors}
        identity = np.array([0.0, 1.0])
        new = [m for m in minima if m not in have]  # the others refined from the screen
        asks = [(m, self._seed(m), self._start(m),
                 Solved(index=m, seed=self._seed(m), t=identity, u=identity,
                        rotation=self.scores.rotation[m], cost=np.inf)) for m in new]
        # early rounds only for those near the best survivor, without a landmark term
        rounds = FFT_ROUNDS if self.term is None else 0
        best = min((c.cost for c in survivors), default=np.inf)
        top = np.inf if FFT_TRY_MARGIN is None else best + FFT_TRY_MARGIN * max(best, 0.0)
        for m, got in zip(new, self.top.solve_each(asks, rounds, settle=0.0,
                                                   tops=[top] * len(asks)), strict=True):
            if got is not None:
                have[m] = got
        return list(have.values())

    def _ladder(self) -> list[Level]:
        """Grids between the screen and the full one (halving down from full), coarsest
        first, ending with the full grid; empty when the screen ran at full size."""
        if self.n <= SCREEN_SAMPLES:
            return []
        sizes = [self.n]
        while sizes[-1] // 2 >= max(LADDER_MIN, SCREEN_SAMPLES + 1):
            sizes.append(sizes[-1] // 2)
        return [self._level(k) for k in reversed(sizes[1:])] + [self.top]

    def _refine(self, level: Level, cands: list[Solved], ratio: float, gap: float,
                step: int | None = None, solved_here: bool = False,
                guided: bool = True) -> list[Solved]:
        """Each candidate on ``level``: solved at its seed (in a band around its coarser
        solution where ``guided``, else on the full grid; not at all where ``solved_here``),
        those within ``CLIMB_MARGIN`` of the margin moved by ``step`` samples while a
        neighbour is better; then the margin prunes."""
        step = max(1, int(round(self.n / level.n))) if step is None else step
        out: dict[int, Solved] = {}
        rounds = REFINE_ROUNDS_FULL if level is self.top else REFINE_ROUNDS
        got = cands if solved_here else level.solve_each(
            [(c.index, c.seed, c.rotation, c if guided else None) for c in cands], rounds)
        solved = [here for here in got if here is not None]
        solved = _survivors(solved, ratio * CLIMB_MARGIN, gap * CLIMB_MARGIN)
        for here in solved:
            if here.index >= 0:
                here = self._climb(level, here, step)
            if here.index not in out or here.cost < out[here.index].cost:
                out[here.index] = here
        return _survivors(list(out.values()), ratio, gap)

    def _climb(self, level: Level, best: Solved, step: int) -> Solved:
        """Move the seed by ``±step`` samples while a neighbour is better (each neighbour
        solved from the current rotation, with ``CLIMB_ROUNDS`` alternations, one with hard
        landmarks)."""
        tried = {best.index}
        for _ in range(self.n):
            moved = False
            for off in (-step, step):
                m = (best.index + off) % self.n
                if m in tried or not self.allowed[m]:
                    continue
                tried.add(m)
                # hard landmarks snap the path to other nodes from seed to seed: there the
                # neighbour alternates once before it is compared
                rounds = 1 if self.problem.hard else CLIMB_ROUNDS
                cand = level.solve(m, self._seed(m), best.rotation, rounds, guide=best)
                if cand is not None and cand.cost < best.cost - COST_TIE:
                    best, moved = cand, True
                    break
            if not moved:
                break
        return best

    def _settle(self, cands: list[Solved]) -> Solved | None:
        """Full resolution (on the proxy level where there is one): each survivor alternated
        until a round gains at most ``SETTLE_GAIN``; then from each settled one within
        ``SETTLE_CLIMB`` of the best
        (best first), its neighbours (``±SETTLE_REACH`` from the best, ``±SETTLE_REACH_RUNNERS``
        from the others) from its rotation, and, from the best (and the runners-up within
        ``RUNNER_RESTART_MARGIN``, ``SETTLE_RESTARTS_RUNNERS``), it from its unwarped
        Procrustes rotation (the exhaustive search's start), settled the same way, moving on
        while one is better; on a proxy level its best confirmed with the problem's steps
        (:meth:`_confirm`); then the polish (``SETTLE_POLISH``)."""
        level = self.top
        settled = [level.alternate(c, MAX_ROUNDS, settle=SETTLE_GAIN) for c in cands]
        if not settled:
            return None
        lowest = min(c.cost for c in settled)
        limit = lowest + SETTLE_CLIMB * max(lowest, 0.0)
        tried: set[tuple[int, bool]] = set()
        best = min(settled, key=lambda c: c.cost)
        found = list(settled)
        for k, start in enumerate(sorted((c for c in settled if c.cost <= limit),
                                         key=lambda c: c.cost)):
            # the runners-up climb less far, and restart only near the winner
            near = start.cost <= lowest + RUNNER_RESTART_MARGIN * max(lowest, 0.0)
            reach, restarts = (SETTLE_REACH, SETTLE_RESTARTS) if k == 0 else (
                SETTLE_REACH_RUNNERS, SETTLE_RESTARTS_RUNNERS if near else ())
            got = self._settle_climb(level, start, tried, reach, restarts)
            found.append(got)
            if got.cost < best.cost - COST_TIE:
                best = got
        if level is not self.fine:
            best = self._confirm([best] + sorted(found, key=lambda c: c.cost))
        # the candidates stopped once a round gained at most SETTLE_GAIN: the winner goes on
        # while a round gains (no round where its last one stood still)
        best = self.fine.alternate(best, MAX_ROUNDS, settle=0.0)
        if SETTLE_POLISH:
            best = self._polish(best)
        return best

    def _polish(self, best: Solved) -> Solved:
        """The settled winner solved again on the full grid from its rotation and alternated
        with full-grid DPs to the end; kept where lower. The settle's banded rounds follow
        a rotation that moves little at a time: on a real pair the exhaustive search's
        full-grid rounds at the winner's seed turned the target 15 degrees in three rounds to
        a path 3 % lower than where the banded rounds had stopped. Only where the lean DP
        fills the full grid itself (small grids)."""
        level = self.fine
        if (best.index < 0 or not level.band or level.lean is None
                or not level.lean.fills_full_grid()):
            return best
        with level.on_full_grid():
            got = level.solve(best.index, best.seed, best.rotation, MAX_ROUNDS, settle=0.0)
        return got if got is not None and got.cost < best.cost - COST_TIE else best

    def _confirm(self, found: list[Solved]) -> Solved:
        """The search's best candidates on the proxy level (``found``, best first), solved
        again with the problem's own steps: the distinct seeds within ``PROXY_MARGIN`` of
        the best (at most ``PROXY_KEEP``), each from its rotation in a band around its path
        and alternated (``SETTLE_GAIN``); the best of them climbs ``±PROXY_REACH`` there and
        restarts from its unwarped rotation (``PROXY_RESTARTS``), the others within
        ``PROXY_RUNNERS`` of it climb ``±PROXY_REACH``."""
        limit = found[0].cost + PROXY_MARGIN * max(found[0].cost, 0.0)
        picks: dict[int, Solved] = {}
        for cand in found:
            if len(picks) == PROXY_KEEP:
                break
            if cand.cost <= limit and cand.index not in picks:
                picks[cand.index] = cand
        asks = [(c.index, c.seed, c.rotation, c) for c in picks.values()]
        got_all = self.fine.solve_each(asks, MAX_ROUNDS, settle=SETTLE_GAIN)
        confirmed = sorted((got for got in got_all if got is not None), key=lambda c: c.cost)
        if not confirmed:  # the same seeds, a larger step set: never without hard landmarks
            raise InternalError("a seed the proxy solved has no path with more steps")
        tried: set[tuple[int, bool]] = set()
        best = self._settle_climb(self.fine, confirmed[0], tried, PROXY_REACH, PROXY_RESTARTS)
        runners = confirmed[0].cost * (1.0 + PROXY_RUNNERS)
        for other in confirmed[1:]:
            if other.cost > runners:
                break
            got = self._settle_climb(self.fine, other, tried, PROXY_REACH, ())
            if got.cost < best.cost - COST_TIE:
                best = got
        return best

    def _settle_climb(self, level: Level, best: Solved, tried: set[tuple[int, bool]],
                      reach: int, restarts: tuple[int, ...]) -> Solved:
        """From a settled candidate on ``level``: its neighbours up to ``reach`` samples
        either side (from its rotation) and the seeds at the offsets ``restarts`` from it
        from their unwarped Procrustes rotation, each alternated (``SETTLE_GAIN``), moving
        on while one is better (``tried``: the starts run already)."""
        plane = level.term is None and not level.hard
        if not plane:  # offset restarts were measured on plane pairs without landmarks
            restarts = tuple(o for o in restarts if o == 0)
        while best.index >= 0:
            centre = best
            tries = [((centre.index + o) % self.n, False)
                     for r in range(1, reach + 1) for o in (-r, r)]
            tries += ([((centre.index + o) % self.n, True) for o in restarts]
                      if level.rotate else [])
            # (on grids of up to four samples two offsets can be one seed)
            tries = [(m, restart) for m, restart in dict.fromkeys(tries)
                     if (m, restart) not in tried and self.allowed[m]]
            tried.update(tries)
            # every try starts from the centre: one batch, compared in order; a neighbour
            # whose first DP is far above the centre is not alternated (TRY_MARGIN; not with
            # landmarks, whose term the rounds also move)
            top = centre.cost + TRY_MARGIN * max(centre.cost, 0.0) if plane else np.inf
            # (a restart at another seed: RESTART_TRY_MARGIN; at the centre's own: always)
            far = (np.inf if RESTART_TRY_MARGIN is None or not plane
                   else centre.cost + RESTART_TRY_MARGIN * max(centre.cost, 0.0))
            for got in level.solve_each(
                    [(m, self._seed(m), self._start(m) if restart else centre.rotation, centre)
                     for m, restart in tries], MAX_ROUNDS, settle=SETTLE_GAIN,
                    tops=[(np.inf if m == centre.index else far) if restart else top
                          for m, restart in tries]):
                if got is not None and got.cost < best.cost - COST_TIE:
                    best = got
            if best is centre:
                break
        return best
