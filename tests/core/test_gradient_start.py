"""Gradient descent from the identity: several smooth starts, coarse to fine (issue 11)."""

import numpy as np
import pytest

import morph_app as ma
from morph_app.core.energy import evaluate_energy
from morph_app.core.gradient.descent import gradient_descent
from morph_app.core.gradient.start import (
    FINEST_COARSE,
    coarse_levels,
    descend_from_identity,
    on_grid,
    start_warps,
)
from morph_app.core.sampling import matching_grid, sample_for_matching
from morph_app.core.synthetic import random_smooth_function
from morph_app.core.warp import Warp


def distinct_pair(rng, n):
    u = np.linspace(0.0, 1.0, n)
    return random_smooth_function(rng)(u), random_smooth_function(rng)(u)


@pytest.mark.parametrize("k", range(10))
def test_gradient_from_identity_within_5_percent_of_dp_on_distinct_shapes(k):
    rng = np.random.default_rng(50 + k + 100)       # the bench_gradient "distinct" family
    a, b = distinct_pair(rng, 100)
    dp = ma.match(a, b, n_samples=100, method="dp")
    grad = ma.match(a, b, n_samples=100, method="gradient")
    assert grad.energy <= 1.05 * dp.energy
    # the reported number is the evaluator's on the problem's own grids
    g = matching_grid(100, False)
    src, tgt = sample_for_matching(ma.Curve(a), g), sample_for_matching(ma.Curve(b), g)
    assert evaluate_energy(src, tgt, grad.warp).total == pytest.approx(grad.energy, rel=1e-12)


def test_plain_descent_from_identity_stalls_where_the_schedule_does_not():
    # the reason for the schedule: on this pair one descent from the identity stops in a
    # local minimum well above the DP's value
    rng = np.random.default_rng(50 + 3 + 100)
    a, b = distinct_pair(rng, 100)
    g = matching_grid(100, False)
    src, tgt = sample_for_matching(ma.Curve(a), g), sample_for_matching(ma.Curve(b), g)
    dp = ma.match(a, b, n_samples=100, method="dp").energy
    plain = gradient_descent(src, tgt, Warp.identity(), relax=False).energy.total
    scheduled = descend_from_identity(src, tgt).energy.total
    assert plain > 1.1 * dp
    assert scheduled <= 1.05 * dp


def test_start_warps_are_increasing_and_keep_the_ends():
    base = Warp(np.array([0.0, 1.0]), np.array([0.3, 1.3]), closed=True)
    for warp in start_warps(base):
        v = warp.values
        assert np.all(np.diff(v) > 0)
        assert abs(v[0] - 0.3) < 1e-12 and abs(v[-1] - 1.3) < 1e-12
    assert coarse_levels(100, 16) == [16, 32]
    assert coarse_levels(100, 8) == [8, 16, 32]
    assert coarse_levels(20, 16) == []


def test_never_worse_than_the_start_and_callback_nonincreasing(rng):
    a, b = distinct_pair(rng, 80)
    seen = []
    res = ma.match(a, b, n_samples=80, method="gradient",
                   callback=lambda step, e: seen.append((step, e)))
    g = matching_grid(80, False)
    src, tgt = sample_for_matching(ma.Curve(a), g), sample_for_matching(ma.Curve(b), g)
    assert res.energy <= evaluate_energy(src, tgt, Warp.identity()).total
    steps = [s for s, _ in seen]
    energies = [e for _, e in seen]
    assert steps == sorted(steps) and len(set(steps)) == len(steps)
    assert all(e2 <= e1 for e1, e2 in zip(energies, energies[1:], strict=False))


def test_closed_gradient_alone_with_the_schedule(rng):
    th = np.arange(80) / 80
    a = random_smooth_function(rng, closed=True)(th)
    b = random_smooth_function(rng, closed=True)(th)
    dp = ma.match(ma.Curve(a, closed=True), ma.Curve(b, closed=True), n_samples=80)
    grad = ma.match(ma.Curve(a, closed=True), ma.Curve(b, closed=True), n_samples=80,
                    method="gradient")
    assert grad.warp.closed and 0.0 <= grad.warp.values[0] < 1.0
    assert np.isfinite(grad.energy) and grad.energy < 2.0 * dp.energy


def test_the_ladder_stops_at_the_finest_coarse_level():
    assert coarse_levels(1000, 8) == [8, 16, 32, 64]
    assert coarse_levels(1000, 16) == [16, 32, 64]
    assert max(coarse_levels(10 ** 6, 8)) == FINEST_COARSE


@pytest.mark.parametrize("closed", [False, True])
def test_final_descent_runs_on_the_problem_grid(rng, closed):
    # the coarse warp is handed over interpolated on the source grid, so the final descent
    # keeps an even node grid (FFT smoother) and returns a warp on exactly that grid
    n = 120
    u = np.arange(n) / n if closed else np.linspace(0.0, 1.0, n)
    a = random_smooth_function(rng, closed=closed)(u)
    b = random_smooth_function(rng, closed=closed)(u)
    g = matching_grid(n, closed)
    src = sample_for_matching(ma.Curve(a, closed=closed), g)
    tgt = sample_for_matching(ma.Curve(b, closed=closed), g)
    res = descend_from_identity(src, tgt)
    np.testing.assert_array_equal(res.warp.t, src.params)
    start = evaluate_energy(src, tgt, Warp.identity(closed=closed)).total
    assert res.energy.total <= start


def test_on_grid_interpolates_the_warp():
    warp = start_warps(Warp.identity())[1]                 # t ** 0.5 on 65 nodes
    grid = np.linspace(0.0, 1.0, 200)
    moved = on_grid(warp, grid)
    np.testing.assert_array_equal(moved.t, grid)
    np.testing.assert_allclose(moved.values, warp(grid), rtol=0, atol=0)
    # between nodes of both grids it is the linear interpolation of the finer one
    assert abs(moved(0.5) - warp(0.5)) < 1e-3
