"""Coarse to fine (the default from MULTIRES_MIN_NODES nodes) against the full grid."""

import numpy as np
import pytest

import morph_app as ma
from morph_app.core.dp import multires as dp_multires
from morph_app.core.dp.band import coarse_grid
from morph_app.core.dp.solve import solve_dp
from morph_app.core.landmarks import LandmarkKind, LandmarkTerm
from morph_app.core.sampling import matching_grid, sample_for_matching
from morph_app.core.synthetic import random_smooth_curve


def _pair(rng, n):
    g = matching_grid(n, False)
    return (sample_for_matching(ma.Curve(random_smooth_curve(rng, n)), g),
            sample_for_matching(ma.Curve(random_smooth_curve(rng, n)), g))


def _term(k, rng):
    """No landmarks for most pairs; every fifth a parameter term, every tenth a point term."""
    if k % 5:
        return None
    s0 = np.sort(rng.uniform(0.1, 0.9, 2))
    s1 = np.sort(rng.uniform(0.1, 0.9, 2))
    kind = LandmarkKind.POINT if k % 10 == 0 else LandmarkKind.PARAMETER
    return LandmarkTerm(s0=s0, s1=s1, lam=2.0, kind=kind, symmetric=k % 10 == 0)


def _solve(src, tgt, term, **kw):
    return solve_dp(src.params, tgt.params, src.q, tgt.q, landmarks=term, p0=src.points,
                    p1=tgt.points, parallel=False, **kw)


def test_coarse_to_fine_equals_the_full_grid_on_50_random_pairs():
    rng = np.random.default_rng(2026)
    bound = []
    for k in range(50):
        src, tgt = _pair(rng, int(rng.integers(400, 640)))
        term = _term(k, rng)
        full = _solve(src, tgt, term, exact=True)
        fast = _solve(src, tgt, term)
        assert fast.cost == pytest.approx(full.cost, rel=1e-9), (k, fast.band_bound)
        bound.append(fast.band_bound)
    print(f"the band bound (full grid solved) in {sum(bound)} of 50 pairs")


def test_two_coarse_levels_equal_the_full_grid():
    """From 4 · MULTIRES_MIN_NODES nodes the coarse pass is itself coarse to fine."""
    rng = np.random.default_rng(77)
    for k in range(3):
        src, tgt = _pair(rng, int(rng.integers(1600, 1800)))
        term = _term(5 * k, rng)
        full = _solve(src, tgt, term, exact=True)
        assert _solve(src, tgt, term).cost == pytest.approx(full.cost, rel=1e-9)


def test_exact_and_small_grids_never_use_a_band(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("coarse pass used")

    monkeypatch.setattr("morph_app.core.dp.solve.coarse_band", refuse)
    monkeypatch.setattr("morph_app.core.dp.solve.band_around", refuse)
    rng = np.random.default_rng(5)
    src, tgt = _pair(rng, 450)
    _solve(src, tgt, None, exact=True)
    _solve(src, tgt, None, exact=True, guide=(np.array([0.0, 1.0]), np.array([0.0, 1.0])),
           band=3)
    small_src, small_tgt = _pair(rng, dp_multires.MULTIRES_MIN_NODES - 1)
    _solve(small_src, small_tgt, None)
    with pytest.raises(AssertionError, match="coarse pass"):
        _solve(src, tgt, None)


def test_a_band_that_binds_falls_back_to_the_full_grid(monkeypatch):
    """Keep only the coarse optimum's nodes: the band binds for some pairs, and there the
    full grid's answer is returned."""
    monkeypatch.setattr(dp_multires, "SLACK_REL", 0.0)
    monkeypatch.setattr(dp_multires, "SLACK_ABS", 0.0)
    monkeypatch.setattr(dp_multires, "MARGIN", 0)
    rng = np.random.default_rng(11)
    seen_bound = False
    for _ in range(8):
        src, tgt = _pair(rng, 420)
        fast = _solve(src, tgt, None)
        if fast.band_bound:
            seen_bound = True
            assert fast.cost == pytest.approx(_solve(src, tgt, None, exact=True).cost,
                                              rel=1e-12)
    assert seen_bound


def test_the_coarse_grid_is_the_same_polyline_resampled():
    rng = np.random.default_rng(3)
    src, tgt = _pair(rng, 401)
    same = coarse_grid(src.params, tgt.params, src.q, tgt.q, src.points, tgt.points, 1)
    np.testing.assert_allclose(same.q0, src.q, atol=1e-12)
    np.testing.assert_allclose(same.p1, tgt.points, atol=1e-15)
    coarse = coarse_grid(src.params, tgt.params, src.q, tgt.q, src.points, tgt.points, 4)
    assert len(coarse.t) == 101 and len(coarse.q1) == 100
    # the coarse polyline passes through every fourth node of the fine one
    nodes = np.vstack([[0, 0], np.cumsum(coarse.q0 * np.linalg.norm(coarse.q0, axis=1)[:, None]
                                         / 100, axis=0)])
    np.testing.assert_allclose(nodes, src.points[::4] - src.points[0], atol=1e-12)
