"""crossing_pairs (vectorised) against the plain double loop it replaced, pair for pair and
in the same order."""

import numpy as np
import pytest
from reference.landmarks import naive_crossing_pairs

from morph_app.core import landmarks
from morph_app.core.landmarks import crossing_pairs

KINDS = ["continuous", "ties", "nearly ordered", "cyclic"]


def _random_pairs(rng, n, kind):
    if kind == "continuous":
        return rng.random((n, 2))
    if kind == "ties":  # a coarse grid: many equal s0, equal s1, and repeated pairs
        return rng.integers(0, 6, size=(n, 2)) / 5.0
    if kind == "nearly ordered":  # a few crossings among increasing pairs
        s0 = np.sort(rng.random(n))
        s1 = np.clip(s0 + rng.normal(0, 0.02, n), 0, 1)
        return np.c_[s0, s1]
    # "cyclic": increasing in cyclic order, with the target rotated, and some ties
    s0 = np.round(np.sort(rng.random(n)), 2)
    s1 = np.mod(s0 + 0.37 + rng.normal(0, 0.01, n), 1.0)
    return rng.permutation(np.c_[s0, s1])


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("kind", KINDS)
def test_same_pairs_in_the_same_order_as_the_double_loop(closed, kind):
    rng = np.random.default_rng([int(closed), KINDS.index(kind)])
    for n in [0, 1, 2, 3, 4, 5, 7, 12, 30, 61]:
        for _ in range(4):
            pairs = _random_pairs(rng, n, kind)
            got = crossing_pairs(pairs, closed=closed)
            assert got == naive_crossing_pairs(pairs, closed=closed)
            assert all(type(i) is int and type(j) is int for i, j in got)


@pytest.mark.parametrize("closed", [False, True])
def test_row_blocks_join_up(monkeypatch, closed):
    """Blocks of a few rows (down to one row) give the same answer as one block."""
    rng = np.random.default_rng(7)
    pairs = rng.integers(0, 9, size=(40, 2)) / 8.0
    want = naive_crossing_pairs(pairs, closed=closed)
    assert want  # the case is not trivial
    for block in [1, 39, 40, 41, 100, 1000]:
        monkeypatch.setattr(landmarks, "_BLOCK_PAIRS", block)
        assert crossing_pairs(pairs, closed=closed) == want


def test_tiny_differences_follow_the_same_arithmetic():
    """The product of two tiny differences underflows to zero in both implementations."""
    pairs = np.array([[0.5, 0.5], [0.5 + 1e-200, 0.5 - 1e-200], [0.5 - 5e-324, 0.5]])
    for closed in (False, True):
        assert crossing_pairs(pairs, closed) == naive_crossing_pairs(pairs, closed)


def test_known_cases():
    assert crossing_pairs([(0.1, 0.2), (0.3, 0.1), (0.5, 0.6)]) == [(0, 1)]
    assert crossing_pairs([(0.1, 0.1), (0.1, 0.2)]) == [(0, 1)]
    assert crossing_pairs([(0.1, 0.1), (0.1, 0.1)]) == []  # the same pair twice
    assert crossing_pairs(np.zeros((0, 2)), closed=True) == []
    # closed: a wrap-around target order is fine, a reversed one is not
    assert crossing_pairs([(0.1, 0.8), (0.4, 0.95), (0.7, 0.2)], closed=True) == []
    assert crossing_pairs([(0.1, 0.2), (0.4, 0.1), (0.7, 0.5)], closed=True) == [(1, 2)]


def test_a_thousand_landmarks_in_order_have_no_crossings():
    s = np.linspace(0.0, 1.0, 1000, endpoint=False)
    assert crossing_pairs(np.c_[s, np.mod(s + 0.25, 1.0)], closed=True) == []
    assert crossing_pairs(np.c_[s, s ** 2]) == []
    reversed_pairs = crossing_pairs(np.c_[s, 1.0 - s])
    assert len(reversed_pairs) == 1000 * 999 // 2
    assert reversed_pairs[:2] == [(0, 1), (0, 2)] and reversed_pairs[-1] == (998, 999)
