"""The closed-curve seed and rotation search against the exhaustive search (issue 11)."""

import itertools

import numpy as np
import pytest
from closed_families import FAMILIES, CountingCancel, family, rot2, star
from reference.closed import exhaustive
from reference.paths import hard_path_reachable

import morph_app as ma
from morph_app.core.closed import search as closed_search
from morph_app.core.closed.search import _ring_minima, hard_path_exists
from morph_app.core.errors import Cancelled
from morph_app.core.options import SolveOptions
from morph_app.core.problem import build_problem


def angle(rot):
    return np.degrees(np.arctan2(rot[1, 0], rot[0, 0]))


def assert_no_worse(res, ref):
    assert res.energy <= ref + 1e-9 * max(ref, 1.0), (res.energy, ref, res.energy / ref)


def run_family(name, k, n):
    rng = np.random.default_rng(7000 + k + 100 * FAMILIES.index(name))
    src, tgt, lm, kw = family(name, rng, n)
    res = ma.match(src, tgt, landmarks=lm, n_samples=n, **kw)
    ref = exhaustive(src, tgt, n, lm, kw.get("lam", 0.0), kw.get("landmark_mode", "soft"))
    return res, ref, lm, kw


# -- the case of the issue -------------------------------------------------------------------
def test_five_lobed_star_strongly_warped_finds_the_true_seed_and_rotation():
    # a five-lobed star with a small second harmonic, reparametrized by γ with γ' in
    # [0.6, 1.4], rotated by 40°, scaled and reseeded: the unwarped score ranks a wrong
    # shift first (the old search returned it with the rotation off by about 140°)
    n, shift, deg = 64, 0.37, 40.0
    shape = star(5, depth=0.3, defect=0.05, harmonic=2)
    u = np.arange(n) / n

    def gamma(x):
        return x + 0.4 * np.sin(2 * np.pi * x) / (2 * np.pi)

    src = ma.Curve(shape(u), closed=True)
    tgt = ma.Curve(2.5 * shape(shift + gamma(u)) @ rot2(deg).T + [1.0, -3.0], closed=True)
    res = ma.match(src, tgt, n_samples=n)
    assert_no_worse(res, exhaustive(src, tgt, n))
    # target(φ(t)) = source(t): shift + γ(φ(0)) = 0 (mod 1)
    fine = np.linspace(0.0, 1.0, 20001)
    true_seed = np.interp(np.mod(-shift, 1.0), gamma(fine), fine)
    assert abs(ma.core.landmarks.circle_residual(res.warp(0.0), true_seed)) < 2.0 / n
    assert abs((angle(res.rotation) + deg + 180.0) % 360.0 - 180.0) < 5.0


# -- families against the exhaustive search ---------------------------------------------------
@pytest.mark.parametrize("name, k", list(itertools.product(FAMILIES, range(10))))
def test_search_at_least_as_good_as_exhaustive(name, k):
    res, ref, lm, kw = run_family(name, k, 48 if k % 2 else 64)
    assert np.isfinite(ref)
    assert_no_worse(res, ref)
    if kw.get("landmark_mode") == "hard":
        pairs = np.asarray(lm)
        got = res.warp(pairs[:, 0])
        assert np.max(np.abs(ma.core.landmarks.circle_residual(got, pairs[:, 1]))) < 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("name, k", list(itertools.product(FAMILIES, range(10, 40))))
def test_search_at_least_as_good_as_exhaustive_sweep(name, k):
    res, ref, _, _ = run_family(name, k, (40, 56, 72, 80)[k % 4])
    assert_no_worse(res, ref)


@pytest.mark.parametrize("name", ["symmetric", "landmarks"])
def test_exact_is_the_exhaustive_search(name):
    rng = np.random.default_rng(31)
    n = 40
    src, tgt, lm, kw = family(name, rng, n)
    res = ma.match(src, tgt, landmarks=lm, n_samples=n, exact=True, **kw)
    ref = exhaustive(src, tgt, n, lm, kw.get("lam", 0.0))
    assert abs(res.energy - ref) <= 1e-9 * max(ref, 1.0)
    fast = ma.match(src, tgt, landmarks=lm, n_samples=n, **kw)
    assert fast.energy <= res.energy + 1e-9 * max(ref, 1.0)


def test_seed_invariance_of_the_result(rng):
    # rolling the target by whole samples only relabels the seeds: the same optimum
    src, tgt, _, _ = family("symmetric", rng, 60)
    base = ma.match(src, tgt, n_samples=60)
    for roll in (7, 31):
        rolled = ma.Curve(np.roll(tgt.points, roll, axis=0), closed=True)
        res = ma.match(src, rolled, n_samples=60)
        assert abs(res.energy - base.energy) < 1e-9 * max(base.energy, 1.0)


# -- pieces -----------------------------------------------------------------------------------
@pytest.mark.parametrize("k", [1, 2, 3, 5])
def test_hard_path_exists_matches_brute_force(k):
    for di in range(0, 9):
        for dj in range(0, 9):
            if di == 0 and dj == 0:
                continue
            # one forced interior node at (di, dj), the end far enough to be reachable
            got = hard_path_exists([di], [dj], di + 2, dj + 2, k)
            assert got == hard_path_reachable(di, dj, k), (di, dj, k)


def test_ring_minima():
    assert _ring_minima(np.array([3.0, 1.0, 2.0, 0.5, 4.0])) == [1, 3]
    assert _ring_minima(np.array([1.0, 2.0, 3.0])) == [0]        # wraps around
    assert _ring_minima(np.array([np.inf, 2.0, np.inf])) == [1]
    assert _ring_minima(np.array([2.0, 2.0, 2.0])) == [0]        # flat: one basin


def _ring_minima_reference(values):
    # position by position: a strict drop from the left, no drop to the right (a plateau
    # counts at its first position; one across the start at 0)
    n = len(values)
    out = [i for i in range(n) if np.isfinite(values[i]) and (
        n == 1 or values[i] < values[i - 1] and values[i] <= values[(i + 1) % n]
        or i == 0 and values[0] == values[-1] and values[0] <= values[1 % n])]
    if not out:
        out = [int(i) for i in np.flatnonzero(np.isfinite(values))[:1]]
    return out


def test_ring_minima_equal_the_loop_on_random_rings(rng):
    for _ in range(500):
        n = int(rng.integers(1, 12))
        values = rng.integers(0, 4, n).astype(float)  # many ties and plateaus
        values[rng.random(n) < 0.2] = np.inf
        assert _ring_minima(values) == _ring_minima_reference(values), values


def test_cancel_is_checked_before_every_dp(monkeypatch):
    # between two DP solves of the search there is always a cancel check, so a set flag
    # stops the search within one DP (the DP itself checks it while filling its grid)
    rng = np.random.default_rng(3)
    src, tgt, lm, kw = family("landmarks", rng, 64)
    events = []
    real = closed_search.solve_dp
    real_lean = closed_search.LeanDP.solve

    def counting(*args, **kwargs):
        events.append("dp")
        kwargs["cancel"] = None       # only the search's own checks are counted
        return real(*args, **kwargs)

    def counting_lean(self, *args, **kwargs):
        events.append("dp")
        kwargs["cancel"] = None
        return real_lean(self, *args, **kwargs)

    real_many = closed_search.LeanDP.solve_many

    def counting_many(self, *args, **kwargs):
        events.append("dp")           # a batch of screening solves (a few ms in all)
        kwargs["cancel"] = None
        return real_many(self, *args, **kwargs)

    monkeypatch.setattr(closed_search, "solve_dp", counting)
    monkeypatch.setattr(closed_search.LeanDP, "solve", counting_lean)
    monkeypatch.setattr(closed_search.LeanDP, "solve_many", counting_many)
    ma.match(src, tgt, landmarks=lm, n_samples=64, cancel=CountingCancel(events, 10 ** 9), **kw)
    dps = [i for i, e in enumerate(events) if e == "dp"]
    assert len(dps) > 20
    assert all("check" in events[a + 1:b] for a, b in itertools.pairwise(dps))
    events.clear()
    flag = CountingCancel(events, 40)
    with pytest.raises(Cancelled):
        ma.match(src, tgt, landmarks=lm, n_samples=64, cancel=flag, **kw)
    assert events.count("dp") <= flag.after


@pytest.mark.parametrize("name", ["warped", "landmarks"])
def test_batched_screen_equals_seed_by_seed(name):
    # Level.solve_many (each round's DPs in one kernel call) is Level.solve at every seed
    rng = np.random.default_rng(12)
    src, tgt, lm, kw = family(name, rng, 64)
    problem = build_problem(src, tgt, lm, SolveOptions(n_samples=64, **kw))
    search = closed_search.SeedSearch(problem, problem.target, problem.pairs[:, 1])
    level = search._screen_level()
    ms = list(range(0, 64, 3))
    seeds = [m / 64 for m in ms]
    rots = [search.scores.rotation[m] for m in ms]
    many = level.solve_many(ms, seeds, rots, 2, settle=closed_search.SCREEN_SETTLED)
    for m, seed, rot, got in zip(ms, seeds, rots, many, strict=True):
        ref = level.solve(m, seed, rot, 2, settle=closed_search.SCREEN_SETTLED)
        assert got.cost == ref.cost and got.settled_at == ref.settled_at
        np.testing.assert_array_equal(got.rotation, ref.rotation)
        np.testing.assert_array_equal(got.u, ref.u)


@pytest.mark.parametrize("n", [50, 100, 137])
def test_a_roll_to_a_grid_node_is_the_target_sampled_there_again(rng, n):
    # Level.rolled shifts one sampling for seeds on the grid; sampling afresh is the
    # reference (equal up to rounding)
    from morph_app.core.closed.search import Level, sample_rolled
    from morph_app.core.sampling import matching_grid

    pts = np.c_[np.cos(np.linspace(0, 2 * np.pi, 83, endpoint=False)),
                0.5 * np.sin(np.linspace(0, 2 * np.pi, 83, endpoint=False))]
    pts = pts * (1.0 + 0.2 * rng.random((83, 1))) + [3.0, -2.0]
    target = ma.Curve(pts, closed=True)
    source = ma.Curve(star(5)(np.arange(90) / 90), closed=True)
    problem = build_problem(source, target, None, SolveOptions(n_samples=n))
    level = Level(problem, target, np.zeros(0), n, None)
    grid = matching_grid(n, True)
    for m in [0, 1, n // 3, n - 1]:
        got, want = level.rolled(m / n), sample_rolled(target, m / n, grid)
        np.testing.assert_array_equal(got.params, want.params)
        np.testing.assert_allclose(got.points, want.points, atol=1e-13)
        np.testing.assert_allclose(got.q, want.q, atol=1e-12)
        np.testing.assert_allclose(got.offset, want.offset, atol=1e-12)
        assert got.scale == pytest.approx(want.scale, rel=1e-14)
    # a seed between the nodes is sampled there
    off = level.rolled(0.5 / n)
    np.testing.assert_allclose(off.points, sample_rolled(target, 0.5 / n, grid).points,
                               atol=1e-15)
