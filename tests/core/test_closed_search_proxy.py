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
from morph_app.core.dp.solve import solve_dp
from morph_app.core.errors import InternalError
from morph_app.core.options import SolveOptions
from morph_app.core.problem import build_problem
from morph_app.core.rotation import turned


def _search(src, tgt, landmarks=None, **options) -> SeedSearch:
    problem = build_problem(src, tgt, landmarks, SolveOptions(**options))
    s1 = problem.pairs[:, 1] if len(problem.pairs) else np.zeros(0)
    return SeedSearch(problem, problem.target, s1)


def _pair(k=0):
    src, tgt, _ = mpeg7_pairs(np.random.default_rng(34), k + 1)[k]
    return src, tgt


def test_the_search_settles_with_fewer_steps_and_returns_the_problems_own_solve():
    src, tgt = _pair(3)
    search = _search(src, tgt, n_samples=100)
    assert search.top is not search.fine
    assert search.top.problem.neighborhood == closed_search.PROXY_NEIGHBORHOOD
    assert search.fine.problem.neighborhood == 7
    best = search.run()
    assert best is not None and best.index >= 0
    # the value is the problem's step set's: the full-grid DP with steps up to 7 at the
    # winner's seed and rotation is its value (the polish alternated it on the full grid,
    # or its banded path was the full grid's optimum already)
    roll = search.fine.rolled(best.seed)
    full = solve_dp(search.fine.src.params, roll.params, search.fine.src.q,
                    turned(roll.q, best.rotation), neighborhood=7, exact=True)
    assert full.cost == pytest.approx(best.cost, rel=1e-12, abs=1e-13)
    # the steps up to 6 alone do worse there: the result is not the proxy's own
    fewer = solve_dp(search.fine.src.params, roll.params, search.fine.src.q,
                     turned(roll.q, best.rotation), neighborhood=6, exact=True)
    assert fewer.cost > best.cost


@pytest.mark.parametrize("k", range(6))
def test_the_proxy_loses_nothing_against_the_search_on_the_problems_steps(k, monkeypatch):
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
