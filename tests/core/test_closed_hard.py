"""Hard landmarks on closed curves, the fast path: the general kernel filling only the
rectangles between forced nodes, the guided band with hard pairs, and the closed search on
grids fine enough for that band against the exhaustive reference."""

import numpy as np
import pytest
from closed_families import family, hard_grid_problem
from reference.closed import exhaustive
from reference.dp import fill_general

import morph_app as ma
from morph_app.core.dp import prepare as dp_prepare
from morph_app.core.dp.kernels import backtrack, fill_forced
from morph_app.core.dp.solve import solve_dp, step_set
from morph_app.core.landmarks import LandmarkKind, LandmarkTerm
from morph_app.core.sampling import matching_grid


def _fill(src, tgt, hard, steps, limits):
    g = dp_prepare.prepare_grids(src.params, tgt.params, src.q, tgt.q, src.points, tgt.points)
    lm = dp_prepare.prepare_landmarks(None, g, steps, True)
    row_forced, col_forced = dp_prepare.hard_nodes(g, hard)
    lo, hi = limits(row_forced, col_forced)
    H, pred = dp_prepare.new_tables(g)
    fill_general(g.t, g.u, g.gram, g.a_sum, g.b_sum, steps, lm.marks, lm.flags, row_forced,
                 col_forced, np.cumsum(row_forced >= 0), np.cumsum(col_forced >= 0), lo, hi,
                 np.zeros(1, dtype=np.uint8), H, pred)
    return H, pred


def _every_column(row_forced, col_forced):
    return (np.zeros(len(row_forced), dtype=np.int64),
            np.full(len(row_forced), len(col_forced) - 1, dtype=np.int64))


@pytest.mark.parametrize("seed", range(12))
def test_rectangles_between_forced_nodes_change_no_cell(seed):
    rng = np.random.default_rng(500 + seed)
    src, tgt, hard = hard_grid_problem(rng, int(rng.integers(16, 36)), 1 + seed % 3)
    steps = step_set(int(rng.integers(3, 8)))
    H_all, pred_all = _fill(src, tgt, hard, steps, _every_column)
    H, pred = _fill(src, tgt, hard, steps, dp_prepare.forced_limits)
    np.testing.assert_array_equal(H, H_all)
    np.testing.assert_array_equal(pred, pred_all)
    assert np.isfinite(H[-1, -1]) or seed % 3  # one pair is always reachable here


def test_forced_limits_out_of_order_leave_full_rows():
    row_forced = np.array([-1, -1, 5, -1, 2, -1, -1])
    col_forced = np.full(8, -1)
    col_forced[[5, 2]] = [2, 4]
    lo, hi = dp_prepare.forced_limits(row_forced, col_forced)
    assert np.all(lo == 0) and np.all(hi == 7)


@pytest.mark.parametrize("seed", range(16))
def test_stencil_fill_equals_the_general_fill(seed):
    # fill_forced (stencil pieces where the grids' spacing is common) against fill_general
    # (every piece merged), with and without a landmark term, on grids with hard nodes
    rng = np.random.default_rng(700 + seed)
    src, tgt, hard = hard_grid_problem(rng, int(rng.integers(16, 40)), 1 + seed % 3)
    nbhd = int(rng.integers(3, 8))
    steps = step_set(nbhd)
    term = None
    if seed % 2:
        kind = LandmarkKind.POINT if seed % 4 == 1 else LandmarkKind.PARAMETER
        term = LandmarkTerm(rng.uniform(0.1, 0.9, 2), rng.uniform(0.1, 0.9, 2), lam=3.0,
                            kind=kind, symmetric=seed % 8 >= 5, circular=True)
    g = dp_prepare.prepare_grids(src.params, tgt.params, src.q, tgt.q, src.points, tgt.points)
    lm = dp_prepare.prepare_landmarks(term, g, steps, True)
    row_forced, col_forced = dp_prepare.hard_nodes(g, hard)
    lo, hi = dp_prepare.forced_limits(row_forced, col_forced)
    bars = (np.cumsum(row_forced >= 0), np.cumsum(col_forced >= 0))
    flag = np.zeros(1, dtype=np.uint8)
    H_ref, pred_ref = dp_prepare.new_tables(g)
    fill_general(g.t, g.u, g.gram, g.a_sum, g.b_sum, steps, lm.marks, lm.flags, row_forced,
                 col_forced, *bars, lo, hi, flag, H_ref, pred_ref)
    ht, odd_t = dp_prepare.common_spacing(g.t)
    hu, odd_u = dp_prepare.common_spacing(g.u)
    H, pred = dp_prepare.new_tables(g)
    fill_forced(g.t, g.u, g.gram, g.a_sum, g.b_sum, dp_prepare.stencils(nbhd, ht, hu), odd_t,
                odd_u, lm.marks, lm.flags, row_forced, col_forced, *bars, lo, hi, flag, H, pred)
    finite = np.isfinite(H_ref)
    np.testing.assert_array_equal(np.isfinite(H), finite)
    np.testing.assert_allclose(H[finite], H_ref[finite], rtol=1e-12, atol=1e-13)
    assert np.isfinite(H[-1, -1])
    for got, ref in zip(backtrack(pred, steps), backtrack(pred_ref, steps), strict=True):
        np.testing.assert_array_equal(got, ref)


def test_common_spacing_counts_the_other_widths():
    grid = matching_grid(10, True, [0.33, 0.81])  # 0.33 inserted, 0.81 replaces 0.8
    h, odd = dp_prepare.common_spacing(grid)
    assert h == pytest.approx(0.1)
    np.testing.assert_array_equal(np.diff(odd), np.abs(np.diff(grid) - 0.1) > 1e-12)
    assert odd[-1] == 4


@pytest.mark.parametrize("seed", range(8))
def test_guided_band_with_hard_pairs(seed):
    rng = np.random.default_rng(900 + seed)
    src, tgt, hard = hard_grid_problem(rng, int(rng.integers(30, 50)), 1 + seed % 2)
    kw = dict(neighborhood=5, hard_pairs=hard, p0=src.points, p1=tgt.points)
    full = solve_dp(src.params, tgt.params, src.q, tgt.q, **kw)
    # guided by the optimum itself, the band holds it: the same cost and path
    near = solve_dp(src.params, tgt.params, src.q, tgt.q, guide=(full.t, full.u), band=3, **kw)
    assert not near.band_bound
    assert near.cost == full.cost
    np.testing.assert_array_equal(near.u, full.u)
    # guided by the identity with a narrow band: never below the optimum, and the optimum
    # itself where the band binds
    ident = solve_dp(src.params, tgt.params, src.q, tgt.q, guide=([0.0, 1.0], [0.0, 1.0]),
                     band=2, **kw)
    assert ident.cost >= full.cost - 1e-12
    if ident.band_bound:
        assert ident.cost == full.cost
    for s0, s1 in hard:
        assert np.min(np.abs(ident.t - s0) + np.abs(ident.u - s1)) < 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("k", range(3))
def test_banded_hard_search_at_least_as_good_as_exhaustive(k):
    # 96 samples: the fine level searches bands around its guides (BAND_MIN_SAMPLES)
    n = 96
    src, tgt, lm, kw = family("hard", np.random.default_rng(7700 + k), n)
    res = ma.match(src, tgt, landmarks=lm, n_samples=n, **kw)
    ref = exhaustive(src, tgt, n, lm, 0.0, "hard")
    assert res.energy <= ref + 1e-9 * max(ref, 1.0), (res.energy, ref)
    pairs = np.asarray(lm)
    assert np.max(np.abs(ma.core.landmarks.circle_residual(res.warp(pairs[:, 0]),
                                                            pairs[:, 1]))) < 1e-9
