"""``pairs_to_move``: the landmark pairs the app flags are those some largest uncrossed set
leaves out, checked against a brute force over every subset (with the core's own crossing
rule as the oracle), and the kernels against a plain longest-run reference."""

from __future__ import annotations

import numpy as np
import pytest
from reference.landmarks import pairs_to_move_brute_force

from morph_app.core.landmarks import crossing_pairs, pairs_to_move
from morph_app.core.order_kernels import lis_lengths


@pytest.mark.parametrize("closed", [False, True])
def test_against_every_subset_on_random_pairs(closed):
    rng = np.random.default_rng(7 + closed)
    for trial in range(300):
        n = int(rng.integers(2, 8))
        pairs = rng.random((n, 2))
        if trial % 3 == 0:  # mostly in order, one or two pairs displaced (a drag)
            pairs = np.sort(rng.random((n, 2)), axis=0)
            k = int(rng.integers(n))
            pairs[k, 1] = rng.random()
        if trial % 7 == 0:  # shared points: ties on one side
            pairs[1, 0] = pairs[0, 0]
        if trial % 11 == 0:
            pairs = np.round(pairs * 4) / 4  # coarse values: ties on both sides, repeats
            if closed:
                pairs = np.mod(pairs, 1.0)  # 1 is 0 on the circle
        got = set(np.flatnonzero(pairs_to_move(pairs, closed=closed)).tolist())
        assert got == pairs_to_move_brute_force(pairs, closed), (pairs, closed)
        assert (not got) == (not crossing_pairs(pairs, closed=closed))


def test_one_dragged_pair_is_the_only_one_to_move():
    s = np.linspace(0.03, 0.97, 60)
    pairs = np.c_[s, s]
    pairs[0, 1] = 0.09  # the first pair's target dragged past two others
    for closed in (False, True):
        assert np.flatnonzero(pairs_to_move(pairs, closed=closed)).tolist() == [0]
    # crossing_pairs, cut at the first pair on the circle, names everything else
    assert len({k for p in crossing_pairs(pairs, closed=True) for k in p}) > 50


def test_a_swap_flags_both_and_three_in_wrong_cyclic_order_flag_all():
    assert pairs_to_move([(0.2, 0.3), (0.4, 0.25), (0.8, 0.9)]).tolist() == [True, True,
                                                                              False]
    wrong = [(0.1, 0.3), (0.5, 0.1), (0.9, 0.6)]
    assert pairs_to_move(wrong, closed=True).tolist() == [True, True, True]
    shifted = [(0.1, 0.6), (0.4, 0.9), (0.7, 0.2)]  # a cyclic shift: nothing crosses
    assert not pairs_to_move(shifted, closed=True).any()
    assert pairs_to_move(shifted, closed=False).tolist() == [False, False, True]


def test_longest_run_kernel_against_a_quadratic_reference():
    rng = np.random.default_rng(3)
    for _ in range(50):
        x = np.round(rng.random(int(rng.integers(1, 40))) * 10)  # with repeats
        valid = rng.random(len(x)) > 0.2
        ref = np.zeros(len(x), dtype=int)
        for i in range(len(x)):
            if valid[i]:
                ref[i] = 1 + max([ref[j] for j in range(i) if valid[j] and x[j] < x[i]],
                                 default=0)
        np.testing.assert_array_equal(lis_lengths(x, valid), ref)
