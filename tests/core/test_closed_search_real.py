"""The default seed and rotation search against the exhaustive one on real outlines
(MPEG-7 CE-Shape-1, pairs of one class and of two classes; issue 34): within 0.5 % of the
exhaustive search's value on at least 95 % of pairs, never more than 2 % above."""

from __future__ import annotations

import numpy as np
import pytest
from closed_families import mpeg7_pairs
from reference.closed import exhaustive

import morph_app as ma


def _excess(rng, count, n):
    out = []
    for src, tgt, _ in mpeg7_pairs(rng, count):
        ref = exhaustive(src, tgt, n)
        got = ma.match(src, tgt, n_samples=n)
        out.append(got.energy / ref - 1.0)
    return np.array(out)


def test_default_search_matches_exhaustive_on_real_outlines(rng):
    excess = _excess(rng, 12, 64)
    assert np.max(excess) <= 0.02, excess
    assert np.mean(excess <= 0.005) >= 11 / 12, excess


@pytest.mark.slow
def test_default_search_matches_exhaustive_on_real_outlines_at_their_sampling():
    excess = _excess(np.random.default_rng(34), 40, 100)
    assert np.max(excess) <= 0.02, excess
    assert np.mean(excess <= 0.005) >= 0.95, excess


@pytest.mark.parametrize("seed, count, which, one_class", [
    # a band around the 50-sample screen's warp kept the full-resolution solve of the optimal
    # seed in a worse path wholly inside the band (+3.3 % above the exhaustive search until
    # the first level after the screen solved on the full grid)
    (2026, 10, 9, False),
    # the optimal seed's basin reached the settle as a runner-up 1.3 % above the winner, two
    # seeds from the optimum (+2.3 % until runners-up within SETTLE_CLIMB climbed too)
    (4242, 20, 19, False),
    # 100 fresh pairs (session of 24 Dec, evening): the optimal seed two samples from the
    # winner, the seed between them worse than both (+4.95 % until the winner's settle
    # climb reached ±2), and a winner whose banded rounds stopped short of the full-grid
    # rounds' rotation at the same seed (+2.32 % until the full-grid polish)
    (777, 7, 6, True),
    (777, 93, 92, True),
    # pairs of two classes whose optimum the screen of each seed's own unwarped Procrustes
    # rotation missed and the rotation ring finds (session of 25 Dec; +6.61 %, +3.64 % and
    # +4.63 % above the exhaustive search before): the last one only through a second
    # rotation basin of a seed whose best rotation lost to its neighbour's
    (781, 90, 89, False),
    (780, 76, 75, False),
    (783, 36, 35, False),
    # a pair of one class (drawn again as (789, 54)) whose optimum sat next to a settled
    # runner-up 7.7 % above the winner, which climbed only within 3 % (+5.39 % until the
    # runners-up within 10 % climbed, SETTLE_CLIMB; session of 25 Dec, morning)
    (788, 61, 60, True),
])
def test_held_out_real_pairs_the_search_once_missed(seed, count, which, one_class):
    src, tgt, same = mpeg7_pairs(np.random.default_rng(seed), count)[which]
    assert same == one_class  # the pair drawn is the one described
    ref = exhaustive(src, tgt, 100)
    got = ma.match(src, tgt, n_samples=100)
    assert got.energy <= ref * 1.005, (got.energy, ref)


def test_runners_up_near_the_winner_restart_from_their_unwarped_rotation(monkeypatch):
    # (786, 1): the optimal seed settles as a runner-up 0.6 % above the winner, 14 degrees
    # off the optimum's rotation, and its banded rounds do not turn it: without the
    # runners-up's restarts 3.82 % above the exhaustive search, with them at its value. On
    # the 48-seed screen it was found on (64 seeds reach it without the restart)
    from morph_app.core.closed import search as closed_search

    monkeypatch.setattr(closed_search, "SCREEN_SEEDS", 48)
    src, tgt, same = mpeg7_pairs(np.random.default_rng(786), 2)[1]
    assert not same
    ref = exhaustive(src, tgt, 100)
    assert ma.match(src, tgt, n_samples=100).energy <= ref * 1.005
    monkeypatch.setattr(closed_search, "SETTLE_RESTARTS_RUNNERS", ())
    assert ma.match(src, tgt, n_samples=100).energy > ref * 1.02


def test_fft_seeds_near_the_best_alternate_before_the_settle(monkeypatch):
    # (787, 27): the optimal seed is an FFT seed whose settle rounds stop short of the
    # optimum's rotation (+3.00 % without early rounds); its first DP is within
    # FFT_TRY_MARGIN of the best survivor, so it alternates first and reaches the optimum. A
    # limit below every first DP (-1: none alternates) gives what no early rounds give. On
    # the 48-seed screen it was found on (64 seeds reach it without the early rounds)
    from morph_app.core.closed import search as closed_search

    monkeypatch.setattr(closed_search, "SCREEN_SEEDS", 48)
    src, tgt, same = mpeg7_pairs(np.random.default_rng(787), 28)[27]
    ref = exhaustive(src, tgt, 100)
    assert ma.match(src, tgt, n_samples=100).energy <= ref * 1.005
    monkeypatch.setattr(closed_search, "FFT_TRY_MARGIN", -1.0)
    gated = ma.match(src, tgt, n_samples=100)
    monkeypatch.setattr(closed_search, "FFT_ROUNDS", 0)
    plain = ma.match(src, tgt, n_samples=100)
    assert gated.energy == plain.energy > ref * 1.02
    np.testing.assert_array_equal(gated.warp.values, plain.warp.values)


def test_the_winners_second_neighbours_restart_where_their_first_dp_is_near(monkeypatch):
    # (789, 9): the optimal seed is the winner's +2 neighbour, which the settle climb tries
    # from the winner's rotation, 17 degrees off (+2.76 % without the restart); restarted
    # from its unwarped rotation and alternated (its first DP within RESTART_TRY_MARGIN of
    # the winner's) it reaches the optimum. Closing the limit (0: never alternated) or
    # dropping the restart gives the miss back. On the 48-seed screen it was found on (64
    # seeds reach it without the restart)
    from morph_app.core.closed import search as closed_search

    monkeypatch.setattr(closed_search, "SCREEN_SEEDS", 48)
    src, tgt, _ = mpeg7_pairs(np.random.default_rng(789), 10)[9]
    ref = exhaustive(src, tgt, 100)
    assert ma.match(src, tgt, n_samples=100).energy <= ref * 1.005
    monkeypatch.setattr(closed_search, "RESTART_TRY_MARGIN", 0.0)
    assert ma.match(src, tgt, n_samples=100).energy > ref * 1.02
    monkeypatch.setattr(closed_search, "RESTART_TRY_MARGIN", None)
    monkeypatch.setattr(closed_search, "SETTLE_RESTARTS", (0,))
    assert ma.match(src, tgt, n_samples=100).energy > ref * 1.02
