"""``MatchResult.seed_costs``: the closed seed search's screen, as the start-point strip
shows it (issue 32): the costs it reports are the costs of matches from those seeds, the
chosen seed is the result's, and a click's landmark pair forces that seed."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from closed_families import mpeg7_outlines
from reference.closed import exhaustive

import morph_app as ma


def _outline(c, i):
    return ma.Curve(mpeg7_outlines()[c, i], closed=True)


def test_exact_search_reports_every_seeds_cost_as_the_reference_finds_it():
    n = 24
    for src, tgt in ((_outline(0, 0), _outline(0, 3)), (_outline(2, 1), _outline(7, 4))):
        res = ma.match(src, tgt, n_samples=n, exact=True)
        sc = res.seed_costs
        ref = exhaustive(src, tgt, n, per_seed=True)
        np.testing.assert_allclose(sc.seeds, np.arange(n) / n)
        assert sc.samples == n
        # the same alternation from the same start: the same value at every seed (the
        # search stops alternating on its own tolerance, hence the relative slack)
        np.testing.assert_allclose(sc.costs, ref, rtol=2e-3)
        assert sc.costs.min() == pytest.approx(res.energy, rel=1e-9)
        assert sc.chosen == pytest.approx(np.mod(res.warp.values[0], 1.0), abs=1e-12)
        assert np.argmin(sc.costs) == int(round(sc.chosen * n)) % n


def test_a_reseeded_copy_is_found_at_its_shift_on_the_screen_and_the_rigid_score():
    src = _outline(5, 2)
    n = 100
    shift = 37
    tgt = ma.Curve(np.roll(src.points, -shift, axis=0) * 1.7 + 3.0, closed=True)
    res = ma.match(src, tgt, n_samples=n)
    sc = res.seed_costs
    expect = (n - shift) / n  # the source's start sits at the copy's sample n - shift
    assert sc.chosen == pytest.approx(expect, abs=1.5 / n)
    assert abs(sc.rigid_seeds[np.argmin(sc.rigid)] - expect) < 1.5 / n
    assert sc.rigid.min() < 1e-6 and sc.rigid.shape == (n,)
    # the screen ran on its coarse grid: its best seed is the nearest screened one
    gap = np.min(np.abs(np.mod(sc.seeds - expect + 0.5, 1.0) - 0.5))
    best = sc.seeds[np.argmin(sc.costs)]
    assert abs(np.mod(best - expect + 0.5, 1.0) - 0.5) <= gap + 1.0 / len(sc.seeds)
    assert sc.samples < n and np.all(np.diff(sc.seeds) > 0)
    assert np.any(np.abs(sc.refined - sc.chosen) <= 2.0 / n)  # the winner was refined


def test_the_forced_pair_of_a_seed_makes_a_hard_match_start_there():
    src, tgt = _outline(3, 0), _outline(3, 4)
    res = ma.match(src, tgt, n_samples=48)
    sc = res.seed_costs
    other = float(sc.seeds[np.argsort(sc.costs)[len(sc.costs) // 2]])  # a middling seed
    pair = sc.forced_pair(other)
    forced = ma.match(src, tgt, n_samples=48, landmarks=[pair], landmark_mode="hard")
    assert np.mod(forced.warp.values[0], 1.0) == pytest.approx(pair[1], abs=1e-9)
    assert forced.energy >= res.energy - 1e-12  # the search's choice was the better one
    assert forced.seed_costs is None  # the pair fixed the seed: no search ran


def test_forced_pair_reads_a_reversed_seed_on_the_target_as_given():
    src = _outline(4, 1)
    tgt = src.reversed()
    res = ma.match(src, tgt, n_samples=40, allow_reversal=True)
    assert res.reversed and res.seed_costs.reversed
    s0, s1 = res.seed_costs.forced_pair(0.25)
    assert (s0, s1) == (0.0, 0.75)
    assert res.seed_costs.forced_pair(0.0) == (0.0, 0.0)


def test_no_screen_for_open_curves_or_descent_from_the_identity():
    a = mpeg7_outlines()[1, 0]
    assert ma.match(ma.Curve(a), ma.Curve(a[::-1].copy())).seed_costs is None
    res = ma.match(_outline(1, 0), _outline(1, 2), n_samples=32, method="gradient")
    assert res.seed_costs is None


def test_seed_costs_survive_pickling_as_the_solver_process_sends_them():
    res = ma.match(_outline(6, 0), _outline(6, 1), n_samples=32)
    sc = res.seed_costs
    back = pickle.loads(pickle.dumps(sc))
    for name in ("seeds", "costs", "rigid", "rigid_seeds", "refined"):
        np.testing.assert_array_equal(getattr(back, name), getattr(sc, name))
    assert (back.chosen, back.samples, back.reversed) == (sc.chosen, sc.samples, sc.reversed)
