"""The proxy level of the closed search (``PROXY_*`` in core/closed/search.py): the
full-resolution stages search with steps up to ``PROXY_NEIGHBORHOOD``, and their best
candidates are solved again with the problem's own steps."""

from __future__ import annotations

import numpy as np
import pytest
from closed_families import mpeg7_pairs, star

import morph_app as ma
from morph_app.core.closed import search as closed_search
from morph_app.core.closed.search import Level, SeedSearch
from morph_app.core.dp import kernel_tier
from morph_app.core.dp.solve import solve_dp
from morph_app.core.errors import InternalError
from morph_app.core.options import SolveOptions
from morph_app.core.problem import build_problem
from morph_app.core.rotation import path_rotation, turned
from morph_app.core.tolerances import COST_TIE, ROTATION_SAME


def _search(src, tgt, landmarks=None, **options) -> SeedSearch:
    problem = build_problem(src, tgt, landmarks, SolveOptions(**options))
    s1 = problem.pairs[:, 1] if len(problem.pairs) else np.zeros(0)
    return SeedSearch(problem, problem.target, s1)


def _pair(k=0):
    src, tgt, _ = mpeg7_pairs(np.random.default_rng(34), k + 1)[k]
    return src, tgt


@pytest.mark.parametrize("polish", [True, False])
def test_the_search_settles_with_fewer_steps_and_returns_the_problems_own_solve(polish,
                                                                             monkeypatch):
    # without the polish the result is the confirmation's (the banded solve with the
    # problem's steps); with it, the full grid's at the result's rotation
    monkeypatch.setattr(closed_search, "SETTLE_POLISH", polish)
    src, tgt = _pair(3)
    search = _search(src, tgt, n_samples=100)
    assert search.top is not search.fine
    assert search.top.problem.neighborhood == closed_search.PROXY_NEIGHBORHOOD
    assert search.fine.problem.neighborhood == 7
    best = search.run()
    assert best is not None and best.index >= 0
    roll = search.fine.rolled(best.seed)
    full = solve_dp(search.fine.src.params, roll.params, search.fine.src.q,
                    turned(roll.q, best.rotation), neighborhood=7, exact=True)
    if polish:
        assert full.cost == pytest.approx(best.cost, rel=1e-12, abs=1e-13)
    else:
        assert full.cost <= best.cost + 1e-13
    # the steps up to 6 alone do worse at that seed and rotation, even on the full grid: the
    # result is not the proxy level's own
    fewer = solve_dp(search.fine.src.params, roll.params, search.fine.src.q,
                     turned(roll.q, best.rotation), neighborhood=6, exact=True)
    assert fewer.cost > best.cost


def test_the_batched_solves_are_the_solves_one_by_one(monkeypatch):
    # Level.solve_each against Level.solve on two fresh levels: the same paths, rotations,
    # values and DP counts, an ask solved before answered from the remembered solves, the
    # others in one kernel call (the fused kernels, whatever tier the run is on)
    monkeypatch.setitem(kernel_tier._state, "quick", False)
    calls = []
    batch = closed_search.solve_plane_many
    monkeypatch.setattr(closed_search, "solve_plane_many",
                        lambda lean, q1s, *a, **k: calls.append(len(q1s))
                        or batch(lean, q1s, *a, **k))
    src, tgt = _pair(1)
    problem = build_problem(src, tgt, None, SolveOptions(n_samples=100))
    levels = [Level(problem, problem.target, np.zeros(0), 100, None) for _ in range(2)]
    guide = levels[0].solve(10, 0.10, None, 0)
    twin = levels[1].solve(10, 0.10, None, 0)
    assert guide is not None and twin is not None
    asks = [(m, m / 100, guide.rotation, guide) for m in (9, 11, 12)]
    asks += [(30, 0.30, None, None), (10, 0.10, None, None)]  # the last one asked before
    one_by_one = [levels[0].solve(m, seed, rot, 10, guide=g, settle=0.0)
                  for m, seed, rot, g in asks]
    calls.clear()
    batched = levels[1].solve_each(asks, 10, settle=0.0)
    assert calls == [4]
    assert levels[0].solves == levels[1].solves
    for a, b in zip(one_by_one, batched, strict=True):
        assert a is not None and b is not None
        assert (a.index, a.seed, a.cost, a.settled_at) == (b.index, b.seed, b.cost, b.settled_at)
        np.testing.assert_array_equal(a.t, b.t)
        np.testing.assert_array_equal(a.u, b.u)
        np.testing.assert_array_equal(a.rotation, b.rotation)


@pytest.mark.parametrize("k", range(6))
def test_the_proxy_search_is_within_half_a_percent_of_the_search_on_the_problems_steps(
        k, monkeypatch):
    # the same pair searched with the proxy and without it: the proxy's result is within
    # 0.5 % of the other's (on 370 real pairs the worst excess over the exhaustive search was
    # the same with it and without it)
    src, tgt = _pair(k)
    with_proxy = ma.match(src, tgt, n_samples=100).energy
    monkeypatch.setattr(closed_search, "PROXY_NEIGHBORHOOD", None)
    without = ma.match(src, tgt, n_samples=100).energy
    assert with_proxy <= without * 1.005, (with_proxy, without)


@pytest.mark.parametrize("options, landmarks", [
    ({"n_samples": 100, "exact": True}, None),          # the exhaustive search itself
    ({"n_samples": 100, "neighborhood": 6}, None),      # no smaller step set to search with
    ({"n_samples": 40}, None),                          # the screen covers every seed
    ({"n_samples": 100, "landmark_mode": "hard"}, [[0.2, 0.25], [0.6, 0.55]]),
])
def test_no_proxy_where_it_cannot_save_anything(options, landmarks):
    src = ma.Curve(star(5)(np.arange(90) / 90), closed=True)
    tgt = ma.Curve(star(5)(np.mod(np.arange(90) / 90 + 0.1, 1.0)), closed=True)
    search = _search(src, tgt, landmarks, **options)
    assert search.top is search.fine


def test_only_levels_of_one_target_on_one_grid_share_rolls():
    src, tgt = _pair(0)
    problem = build_problem(src, tgt, None, SolveOptions(n_samples=100))
    fine = Level(problem, problem.target, np.zeros(0), 100, None)
    coarse = Level(problem, problem.target, np.zeros(0), 50, None)
    with pytest.raises(InternalError):
        coarse.share_rolls(fine)
    other = Level(problem, problem.target, np.zeros(0), 100, None)
    other.share_rolls(fine)
    assert other.rolled(0.25) is fine.rolled(0.25)


@pytest.mark.parametrize("k", [0, 3, 5])
def test_the_winner_alternates_to_the_end_whatever_the_candidates_stopped_at(k, monkeypatch):
    # every candidate stops after a round gaining up to half its value (SETTLE_GAIN); the
    # winner must still be a fixed point of the alternation: a Procrustes step from its path
    # and the DP at that rotation (banded around it, as the rounds solve) gain nothing
    monkeypatch.setattr(closed_search, "SETTLE_GAIN", 0.5)
    monkeypatch.setattr(closed_search, "SETTLE_POLISH", False)
    src, tgt = _pair(k)
    search = _search(src, tgt, n_samples=100)
    best = search.run()
    fine = search.fine
    rolled = fine.rolled(best.seed)
    rot = path_rotation(fine.src, rolled, best.t, best.u)
    if np.max(np.abs(rot - best.rotation)) > ROTATION_SAME:
        again = fine.dp(rolled, best.seed, rot, best)
        assert again.cost >= best.cost - COST_TIE, (again.cost, best.cost)
