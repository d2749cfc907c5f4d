"""Hard landmarks on closed curves, prepared and batched: the faster forced fill against
``fill_forced`` and the plain-Python DP, ForcedDP (one solve and a batch of rolls) against
``solve_dp`` seed by seed, and the closed search on that path against its seed-by-seed
reference (``per_seed=True``, the old path): the same values, bit for bit."""

import itertools

import numpy as np
import pytest
from closed_families import CountingCancel, family, hard_grid_problem, moved_copy
from reference.dp import reference_dp

import morph_app as ma
from morph_app.core.closed import match as closed
from morph_app.core.closed import search as closed_search
from morph_app.core.closed.rotation_rolls import path_rotations_each
from morph_app.core.closed.search import Level, SeedSearch, sample_rolled
from morph_app.core.dp import prepare as dp_prepare
from morph_app.core.dp.band import band_around
from morph_app.core.dp.forced import ForcedDP, forced_layout
from morph_app.core.dp.forced_fill import fill_forced_fast
from morph_app.core.dp.kernels import backtrack, fill_forced
from morph_app.core.dp.solve import solve_dp
from morph_app.core.energy import evaluate_energy
from morph_app.core.errors import Cancelled, InputError
from morph_app.core.landmarks import LandmarkKind, LandmarkTerm
from morph_app.core.options import SolveOptions
from morph_app.core.problem import build_problem
from morph_app.core.rotation import path_rotation
from morph_app.core.sampling import matching_grid, sample_for_matching
from morph_app.core.synthetic import random_smooth_function
from morph_app.core.warp import Warp


def _closed_pairs(rng, count):
    """``count`` hard pairs in cyclic order on both curves; the targets start anywhere, so
    they often wrap across the seam."""
    arc = np.sort(rng.uniform(0.0, 0.5, count))      # about half the seeds keep the order
    s0 = np.sort(np.mod(rng.uniform() + arc, 1.0))
    gaps = np.diff(np.concatenate([s0, [s0[0] + 1.0]]))
    spans = gaps[:-1] * rng.uniform(0.7, 1.3, count - 1)
    s1 = np.mod(rng.uniform() + np.concatenate([[0.0], np.cumsum(spans)]), 1.0)
    return np.c_[s0, s1]


def _closed_problem(rng, n, count):
    f = random_smooth_function(rng, modes=3, closed=True)
    src, tgt = moved_copy(rng, f, 4 * n, 0.5, 2.0, noise=0.1)
    return src, tgt, _closed_pairs(rng, count)


# -- the fill kernel ---------------------------------------------------------------------------


def _kernel_args(src, tgt, hard, nbhd, term, band):
    g = dp_prepare.prepare_grids(src.params, tgt.params, src.q, tgt.q, src.points, tgt.points)
    steps = dp_prepare.step_set(nbhd)
    lm = dp_prepare.prepare_landmarks(term, g, steps, True)
    row_forced, col_forced = dp_prepare.hard_nodes(g, hard)
    lo, hi = dp_prepare.forced_limits(row_forced, col_forced)
    if band:
        near = band_around(g.t, g.u, ([0.0, 1.0], [0.0, 1.0]), band)
        lo, hi = np.maximum(lo, near.lo), np.minimum(hi, near.hi)
    ht, odd_t = dp_prepare.common_spacing(g.t)
    hu, odd_u = dp_prepare.common_spacing(g.u)
    args = (g.t, g.u, g.gram, g.a_sum, g.b_sum, dp_prepare.stencils(nbhd, ht, hu), odd_t,
            odd_u, lm.marks, lm.flags, row_forced, col_forced, np.cumsum(row_forced >= 0),
            np.cumsum(col_forced >= 0), lo, hi, np.zeros(1, dtype=np.uint8))
    return g, steps, args, (row_forced, col_forced)


def _term(rng, kind, hard):
    if kind == "none":
        return None
    s0, s1 = (hard[:, 0], hard[:, 1]) if rng.uniform() < 0.5 else rng.uniform(0.1, 0.9, (2, 2))
    return LandmarkTerm(s0, s1, lam=float(rng.choice([1.0, 100.0])),
                        kind=LandmarkKind.POINT if kind == "point" else LandmarkKind.PARAMETER,
                        symmetric=kind == "symmetric", circular=True)


@pytest.mark.parametrize("seed, kind", list(itertools.product(range(6),
                                                              ["none", "parameter", "point",
                                                               "symmetric"])))
def test_fast_fill_is_fill_forced_bit_for_bit(seed, kind):
    rng = np.random.default_rng(4100 + seed)
    src, tgt, hard = hard_grid_problem(rng, int(rng.integers(16, 70)), 1 + seed % 3)
    nbhd = int(rng.integers(2, 8))
    g, steps, args, _ = _kernel_args(src, tgt, hard, nbhd, _term(rng, kind, hard),
                                     band=(0, 3, 6)[seed % 3])
    H_ref, pred_ref = dp_prepare.new_tables(g)
    fill_forced(*args, H_ref, pred_ref)
    H, pred = dp_prepare.new_tables(g)
    fill_forced_fast(*args, H, pred)
    np.testing.assert_array_equal(H, H_ref)
    np.testing.assert_array_equal(pred, pred_ref)
    assert np.isfinite(H[-1, -1]) or seed % 3


@pytest.mark.parametrize("seed", range(6))
def test_fast_fill_against_the_python_reference(seed):
    rng = np.random.default_rng(4300 + seed)
    src, tgt, hard = hard_grid_problem(rng, int(rng.integers(9, 15)), 1 + seed % 3)
    nbhd = int(rng.integers(2, 5))
    term = _term(rng, ("none", "parameter", "point")[seed % 3], hard)
    g, steps, args, (row_forced, _) = _kernel_args(src, tgt, hard, nbhd, term, band=0)
    H, pred = dp_prepare.new_tables(g)
    fill_forced_fast(*args, H, pred)
    forced = [(r, int(c)) for r, c in enumerate(row_forced) if c >= 0]
    ii, jj = backtrack(pred, steps)
    if not np.isfinite(H[-1, -1]):
        assert len(ii) == 0
        return
    cost, t, u = reference_dp(src, tgt, nbhd, term, forced)
    assert H[-1, -1] == pytest.approx(cost, rel=1e-12, abs=1e-13)
    np.testing.assert_array_equal(g.t[ii], t)
    np.testing.assert_array_equal(g.u[jj], u)


@pytest.mark.parametrize("seed", range(40))
def test_forced_layout_is_hard_nodes_and_forced_limits(seed):
    # pairs in order, out of order, at the ends, sharing a node
    rng = np.random.default_rng(4400 + seed)
    m, n = int(rng.integers(8, 40)), int(rng.integers(8, 40))
    t = matching_grid(m, True, rng.uniform(0.05, 0.95, 2))
    u = matching_grid(n, True, rng.uniform(0.05, 0.95, int(rng.integers(0, 3))))
    count = int(rng.integers(0, 4))
    rows = rng.integers(0, len(t), count) if seed % 4 else rng.integers(1, len(t) - 1, count)
    cols = rng.integers(0, len(u), count) if seed % 4 else rng.integers(1, len(u) - 1, count)
    if seed % 5 == 0:
        rows, cols = np.sort(rows), np.sort(cols)
    g = dp_prepare.Grids(t=t, u=u, q0=np.zeros((len(t) - 1, 2)), q1=np.zeros((len(u) - 1, 2)),
                         p0=np.zeros((len(t), 2)), p1=np.zeros((len(u), 2)),
                         gram=np.zeros((0, 0)), a_sum=np.zeros(len(t)), b_sum=np.zeros(len(u)))
    ok, row_forced, row_bar, lo, hi, col_forced, col_bar, odd_u, hu = forced_layout(
        rows.astype(np.int64), cols.astype(np.int64), len(t), u)
    try:
        ref_rows, ref_cols = dp_prepare.hard_nodes(g, np.c_[t[rows], u[cols]])
    except InputError:
        assert not ok
        return
    assert ok
    np.testing.assert_array_equal(row_forced, ref_rows)
    np.testing.assert_array_equal(col_forced, ref_cols)
    np.testing.assert_array_equal(row_bar, np.cumsum(ref_rows >= 0))
    np.testing.assert_array_equal(col_bar, np.cumsum(ref_cols >= 0))
    ref_lo, ref_hi = dp_prepare.forced_limits(ref_rows, ref_cols)
    np.testing.assert_array_equal(lo, ref_lo)
    np.testing.assert_array_equal(hi, ref_hi)
    ref_hu, ref_odd = dp_prepare.common_spacing(u)
    assert hu == ref_hu
    np.testing.assert_array_equal(odd_u, ref_odd)


# -- ForcedDP against solve_dp ------------------------------------------------------------------
def _rolls(rng, n, count):
    """The source on its hard-landmark grid and the target rolled to every seed m/n, as the
    closed search rolls it (the pairs' targets relative to the seed are grid nodes)."""
    src_curve, tgt_curve, pairs = _closed_problem(rng, n, count)
    s0 = pairs[:, 0]
    src = sample_for_matching(src_curve, matching_grid(n, True, s0))
    rolls = []
    for m in range(n):
        rel = np.mod(pairs[:, 1] - m / n, 1.0)
        rel = np.where(rel > 1.0 - 1e-12, 0.0, rel)
        if np.any(rel < 1e-12) or np.any(np.diff(rel[np.argsort(s0)]) <= 0.0):
            rolls.append((m, None, np.c_[s0, rel]))     # out of order or at the seam
            continue
        tgt = sample_rolled(tgt_curve, m / n, matching_grid(n, True, rel))
        rolls.append((m, tgt, np.c_[s0, rel]))
    return src, rolls


def _rotation(rng):
    ang = rng.uniform(0, 2 * np.pi)
    return np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])


def _same(got, ref):
    assert got.cost == ref.cost
    assert got.band_bound == ref.band_bound
    np.testing.assert_array_equal(got.t, ref.t)
    np.testing.assert_array_equal(got.u, ref.u)


@pytest.mark.parametrize("seed, count", list(itertools.product(range(3), [1, 2, 3])))
def test_batch_of_rolls_is_solve_dp_seed_by_seed(seed, count):
    rng = np.random.default_rng(4500 + 10 * seed + count)
    n = int(rng.integers(24, 44))
    nbhd = int(rng.integers(3, 8))
    src, rolls = _rolls(rng, n, count)
    dp = ForcedDP(src.params, src.q, src.points, nbhd)
    term_lam = float(rng.choice([0.0, 10.0]))
    tgts, q1s, refs, skipped = [], [], [], 0
    for _, tgt, hard in rolls:
        if tgt is None:
            skipped += 1
            continue
        term = LandmarkTerm(hard[:, 0], hard[:, 1], lam=term_lam, circular=True)
        q1 = tgt.q @ _rotation(rng).T
        try:
            ref = solve_dp(src.params, tgt.params, src.q, q1, neighborhood=nbhd,
                           landmarks=term, hard_pairs=hard, p0=src.points, p1=tgt.points,
                           exact=True)
        except InputError:     # in order, but the steps cannot reach a forced node
            with pytest.raises(InputError):
                dp.solve(dp.target(tgt.params, tgt.points, hard, term), q1)
            continue
        tgts.append(dp.target(tgt.params, tgt.points, hard, term))
        q1s.append(q1)
        refs.append(ref)
    assert count == 1 or skipped > 0         # the roll puts some seeds' pairs out of order
    assert len(tgts) >= 5
    for got, ref in zip(dp.solve_many(tgts, q1s), refs, strict=True):
        _same(got, ref)
    for tgt, q1, ref in zip(tgts[:5], q1s[:5], refs[:5], strict=True):
        _same(dp.solve(tgt, q1), ref)


def test_rotations_of_paths_on_their_own_grids_are_path_rotation():
    rng = np.random.default_rng(4654)       # rolls on grids of two sizes
    src, rolls = _rolls(rng, 36, 3)
    dp = ForcedDP(src.params, src.q, src.points, 7)
    tgts, paths = [], []
    for _, tgt, hard in rolls:
        if tgt is None:
            continue
        tgts.append(tgt)
        try:
            res = dp.solve(dp.target(tgt.params, tgt.points, hard), tgt.q @ _rotation(rng).T)
            paths.append((res.t, res.u))
        except InputError:      # no DP path: the polygon through the forced nodes
            order = np.argsort(hard[:, 0])
            paths.append((np.r_[0.0, hard[order, 0], 1.0], np.r_[0.0, hard[order, 1], 1.0]))
    paths.append((np.array([0.0, 0.37, 1.0]), np.array([0.0, 0.41, 1.0])))   # off the grids
    tgts.append(tgts[0])
    assert len({len(t.params) for t in tgts}) > 1 and len(tgts) > 5
    for got, tgt, (t, u) in zip(path_rotations_each(src, tgts, paths), tgts, paths,
                                strict=True):
        np.testing.assert_array_equal(got, path_rotation(src, tgt, t, u))


def test_pairs_across_the_seam_are_solved_like_solve_dp():
    # the pair's target just past the seam for some seeds and just before it for others
    rng = np.random.default_rng(4700)
    src, rolls = _rolls(rng, 40, 2)
    s1 = np.mod([r[2][:, 1] for r in rolls if r[1] is not None], 1.0)
    assert np.min(s1) < 0.1 and np.max(s1) > 0.9
    dp = ForcedDP(src.params, src.q, src.points, 5)
    for _, tgt, hard in rolls:
        if tgt is None:
            continue
        target = dp.target(tgt.params, tgt.points, hard)
        try:
            ref = solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=5,
                           hard_pairs=hard, p0=src.points, p1=tgt.points, exact=True)
        except InputError:      # the steps cannot reach a forced node: the batch says so too
            with pytest.raises(InputError, match="no admissible warp"):
                dp.solve_many([target], [tgt.q])
            continue
        got = dp.solve_many([target], [tgt.q])[0]
        _same(got, ref)
        # and its cost is the functional's value for that warp (the independent evaluator)
        parts = evaluate_energy(src, tgt, Warp(got.t, got.u))
        assert got.cost == pytest.approx(parts.total, rel=1e-9, abs=1e-12)
        for s0, rel in hard:
            assert np.min(np.abs(got.t - s0) + np.abs(got.u - rel)) < 1e-12


@pytest.mark.parametrize("seed", range(6))
def test_guided_band_and_band_bound_as_solve_dp(seed):
    rng = np.random.default_rng(4800 + seed)
    src, tgt, hard = hard_grid_problem(rng, int(rng.integers(30, 60)), 1 + seed % 3)
    kw = dict(neighborhood=5, hard_pairs=hard, p0=src.points, p1=tgt.points)
    try:
        full = solve_dp(src.params, tgt.params, src.q, tgt.q, **kw)
    except InputError:
        pytest.skip("the steps cannot reach this draw's forced nodes")
    dp = ForcedDP(src.params, src.q, src.points, 5)
    target = dp.target(tgt.params, tgt.points, hard)
    for guide, band in [((full.t, full.u), 3), (([0.0, 1.0], [0.0, 1.0]), 1),
                        (([0.0, 1.0], [0.0, 1.0]), 4)]:
        ref = solve_dp(src.params, tgt.params, src.q, tgt.q, guide=guide, band=band, **kw)
        _same(dp.solve(target, tgt.q, guide=guide, band=band), ref)
        _same(dp.solve(target, tgt.q, guide=guide, band=band, exact=True), full)


def test_pairs_only_at_the_ends_go_to_solve_dp():
    rng = np.random.default_rng(4900)
    src_c, tgt_c, _ = _closed_problem(rng, 40, 1)
    src = sample_for_matching(src_c, matching_grid(40, True))
    tgt = sample_for_matching(tgt_c, matching_grid(40, True))
    hard = np.array([[0.0, 0.0]])
    dp = ForcedDP(src.params, src.q, src.points, 7)
    target = dp.target(tgt.params, tgt.points, hard)
    assert target.plain
    ref = solve_dp(src.params, tgt.params, src.q, tgt.q, hard_pairs=hard, p0=src.points,
                   p1=tgt.points)
    _same(dp.solve(target, tgt.q), ref)
    _same(dp.solve_many([target], [tgt.q])[0], solve_dp(
        src.params, tgt.params, src.q, tgt.q, hard_pairs=hard, p0=src.points, p1=tgt.points,
        exact=True))


def test_end_point_paired_with_an_interior_point_is_a_user_error():
    rng = np.random.default_rng(4950)
    src_c, tgt_c, _ = _closed_problem(rng, 30, 1)
    src = sample_for_matching(src_c, matching_grid(30, True))
    tgt = sample_for_matching(tgt_c, matching_grid(30, True, [0.4]))
    dp = ForcedDP(src.params, src.q, src.points, 7)
    with pytest.raises(InputError, match="end point"):
        dp.target(tgt.params, tgt.points, np.array([[0.0, 0.4]]))


# -- the closed search ----------------------------------------------------------------------------
def _searches(src, tgt, lm, n, **kw):
    problem = build_problem(src, tgt, lm, SolveOptions(n_samples=n, landmark_mode="hard", **kw))
    out = []
    for per_seed in (True, False):
        search = SeedSearch(problem, problem.target, problem.pairs[:, 1], per_seed=per_seed)
        out.append(search.run())
    return out


def _same_solved(got, ref):
    assert (got is None) == (ref is None)
    if ref is None:
        return
    assert got.cost == ref.cost and got.seed == ref.seed and got.index == ref.index
    np.testing.assert_array_equal(got.rotation, ref.rotation)
    np.testing.assert_array_equal(got.t, ref.t)
    np.testing.assert_array_equal(got.u, ref.u)


@pytest.mark.parametrize("seed, count", list(itertools.product(range(3), [1, 2, 3])))
def test_search_equals_the_seed_by_seed_search(seed, count):
    rng = np.random.default_rng(5100 + 10 * seed + count)
    n = (40, 64, 100)[seed]             # 100: the fine levels search bands (BAND_MIN_SAMPLES)
    src, tgt, pairs = _closed_problem(rng, n, count)
    ref, got = _searches(src, tgt, pairs.tolist(), n, lam=float(rng.choice([0.0, 100.0])))
    assert ref is not None
    _same_solved(got, ref)


@pytest.mark.parametrize("k", range(4))
def test_search_equals_the_seed_by_seed_search_on_the_hard_family(k):
    n = (48, 64)[k % 2]
    src, tgt, lm, _ = family("hard", np.random.default_rng(7000 + k + 400), n)
    ref, got = _searches(src, tgt, lm, n)
    _same_solved(got, ref)


def test_exhaustive_hard_search_equals_the_seed_by_seed_one():
    rng = np.random.default_rng(5150)
    src, tgt, pairs = _closed_problem(rng, 40, 2)
    ref, got = _searches(src, tgt, pairs.tolist(), 40, exact=True)
    assert ref is not None
    _same_solved(got, ref)


def test_hands_example_unchanged():
    from morph_app.examples import load_example

    p = load_example("hands-fingertips")
    for n in (80, 120):
        ref, got = _searches(p.source, p.target, p.landmarks, n, lam=100.0)
        _same_solved(got, ref)


def test_pair_at_the_source_start_fixes_the_seed_on_both_paths():
    rng = np.random.default_rng(5200)
    src, tgt, pairs = _closed_problem(rng, 48, 2)
    pairs[0, 0] = 0.0                    # the source's start: the seed is its target
    ref, got = _searches(src, tgt, pairs.tolist(), 48)
    assert ref is not None and ref.index == -1
    _same_solved(got, ref)


def test_pairs_the_coarse_grids_cannot_place_on_both_paths(monkeypatch):
    # two pairs a sample apart on the source and five on the target: no coarse level can
    # reach them with these steps, so every admissible seed is screened on the full grid
    rng = np.random.default_rng(9036)
    n = int(rng.choice([48, 64, 100]))
    src, tgt, pairs = _closed_problem(rng, n, 2)
    pairs[1] = pairs[0] + [rng.uniform(0.5, 2.0) / n, rng.uniform(2.0, 8.0) / n]
    nbhd = int(rng.integers(3, 8))
    screened = []
    real = SeedSearch._screen

    def screen(self, level):
        screened.append(level is self.fine)
        return real(self, level)

    monkeypatch.setattr(SeedSearch, "_screen", screen)
    ref, got = _searches(src, tgt, np.mod(pairs, 1.0).tolist(), n, neighborhood=nbhd)
    assert any(screened) and ref is not None
    _same_solved(got, ref)


def test_level_batch_equals_level_seed_by_seed():
    # every seed of a screen level, infeasible ones (None) included
    rng = np.random.default_rng(5300)
    n = 48
    src, tgt, pairs = _closed_problem(rng, n, 3)
    problem = build_problem(src, tgt, pairs.tolist(),
                            SolveOptions(n_samples=n, landmark_mode="hard"))
    term = problem.term(problem.pairs[:, 1])
    batched = Level(problem, problem.target, problem.pairs[:, 1], 32, term)
    single = Level(problem, problem.target, problem.pairs[:, 1], 32, term, per_seed=True)
    ms = list(range(n))
    seeds = [m / n for m in ms]
    many = batched.solve_many(ms, seeds, [None] * n, 2, settle=closed_search.SCREEN_SETTLED)
    assert sum(c is None for c in many) > 0 and sum(c is not None for c in many) > n // 4
    for m, seed, got in zip(ms, seeds, many, strict=True):
        ref = single.solve(m, seed, None, 2, settle=closed_search.SCREEN_SETTLED)
        _same_solved(got, ref)
        if ref is not None:
            assert got.settled_at == ref.settled_at


def test_match_energy_and_warp_unchanged(monkeypatch):
    # the whole match (orientation, evaluation) on the seed-by-seed path and on this one
    rng = np.random.default_rng(5400)
    src, tgt, pairs = _closed_problem(rng, 64, 2)
    kw = dict(landmarks=pairs.tolist(), landmark_mode="hard", n_samples=64)
    fast = ma.match(src, tgt, **kw)

    class PerSeed(SeedSearch):
        def __init__(self, *args):
            super().__init__(*args, per_seed=True)

    monkeypatch.setattr(closed, "SeedSearch", PerSeed)
    ref = ma.match(src, tgt, **kw)
    assert fast.energy == ref.energy
    np.testing.assert_array_equal(fast.warp.values, ref.warp.values)
    np.testing.assert_array_equal(fast.rotation, ref.rotation)


def test_cancel_is_checked_between_batches_and_solves(monkeypatch):
    rng = np.random.default_rng(5500)
    src, tgt, pairs = _closed_problem(rng, 64, 2)
    events = []
    real_solve, real_many = ForcedDP.solve, ForcedDP.solve_many

    def counting(self, *args, **kwargs):
        events.append("dp")
        kwargs["cancel"] = None       # only the search's own checks are counted
        return real_solve(self, *args, **kwargs)

    def counting_many(self, *args, **kwargs):
        events.append("dp")           # a batch of screening solves
        kwargs["cancel"] = None
        return real_many(self, *args, **kwargs)

    monkeypatch.setattr(ForcedDP, "solve", counting)
    monkeypatch.setattr(ForcedDP, "solve_many", counting_many)
    kw = dict(landmarks=pairs.tolist(), landmark_mode="hard", n_samples=64)
    ma.match(src, tgt, cancel=CountingCancel(events, 10 ** 9), **kw)
    dps = [i for i, e in enumerate(events) if e == "dp"]
    assert len(dps) > 20
    assert all("check" in events[a + 1:b] for a, b in itertools.pairwise(dps))
    events.clear()
    flag = CountingCancel(events, 30)
    with pytest.raises(Cancelled):
        ma.match(src, tgt, cancel=flag, **kw)
    assert events.count("dp") <= flag.after


def test_batch_honours_a_set_cancel():
    rng = np.random.default_rng(5600)
    src, rolls = _rolls(rng, 32, 1)
    dp = ForcedDP(src.params, src.q, src.points, 7)
    tgts = [dp.target(t.params, t.points, hard) for _, t, hard in rolls if t is not None]

    class Set:
        def is_set(self):
            return True

    with pytest.raises(Cancelled):
        dp.solve_many(tgts, [t.q for _, t, _ in rolls if t is not None], cancel=Set())
