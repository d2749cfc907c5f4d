"""The app's keyframe chain model: keys, reorder, remove, landmarks per neighbouring pair."""

from __future__ import annotations

import numpy as np
import pytest

import morph_app as ma
from morph_app.model.curves.key_chain import KeyChain

T = np.linspace(0, 1, 40)


def key(a):
    return ma.Curve(np.c_[T, a * np.sin(np.pi * T)])


@pytest.fixture
def chain():
    c = KeyChain().added(key(0.2)).added(key(0.6), [(0.3, 0.4)]).added(key(0.1),
                                                                      [(0.5, 0.5), (0.7, 0.6)])
    return c


def test_added_keys_and_their_pairs_landmarks(chain):
    assert len(chain) == 3 and chain.landmark_counts() == [1, 2]
    np.testing.assert_array_equal(chain.landmarks(0), [[0.3, 0.4]])
    np.testing.assert_array_equal(chain.landmarks(1), [[0.5, 0.5], [0.7, 0.6]])
    assert KeyChain().added(key(0.2)).all_landmarks() == []


def test_moving_keeps_the_landmarks_of_pairs_that_stay_neighbours(chain):
    # 0 1 2 -> 2 1 0: both pairs stay neighbours, turned round
    turned = chain.moved(2, 0).moved(1, 2)
    assert [id_ for id_ in turned.ids] == [chain.ids[2], chain.ids[1], chain.ids[0]]
    np.testing.assert_array_equal(turned.landmarks(0), [[0.5, 0.5], [0.6, 0.7]])
    np.testing.assert_array_equal(turned.landmarks(1), [[0.4, 0.3]])
    # 0 1 2 -> 1 0 2: (0, 1) stays (turned round), (1, 2) is parted, (0, 2) is new
    swapped = chain.moved(0, 1)
    assert swapped.landmark_counts() == [1, 0]
    np.testing.assert_array_equal(swapped.landmarks(0), [[0.4, 0.3]])
    # moved back: the parted pair's landmarks are back
    back = swapped.moved(1, 0)
    assert back.ids == chain.ids and back.landmark_counts() == [1, 2]
    # the chain itself is unchanged (immutable: an undo step is the chain before)
    assert chain.landmark_counts() == [1, 2]


def test_removing_a_key_drops_its_pairs(chain):
    short = chain.removed(1)
    assert len(short) == 2 and short.landmark_counts() == [0]
    assert short.keys == (chain.keys[0], chain.keys[2]) and short.pair_landmarks == {}
    end = chain.removed(2)
    assert end.landmark_counts() == [1]


def test_solve_is_match_chain_with_each_pairs_landmarks(chain):
    res = chain.solve(n_samples=40, lam=5.0)
    want = ma.match_chain(list(chain.keys), [np.array([[0.3, 0.4]]),
                                             np.array([[0.5, 0.5], [0.7, 0.6]])],
                          n_samples=40, lam=5.0)
    np.testing.assert_allclose(res.path(7), want.path(7), atol=1e-12)
    np.testing.assert_allclose(res.path_at(res.key_times)[1],
                               chain.keys[1].sample(res.key_params[1]), atol=1e-9)


def test_with_landmarks_and_replaced(chain):
    c = chain.with_landmarks(0, [(0.1, 0.2), (0.9, 0.8)])
    assert c.landmark_counts() == [2, 2]
    c = c.with_landmarks(1, np.zeros((0, 2)))
    assert c.landmark_counts() == [2, 0]
    r = chain.replaced(1, key(0.9))
    assert r.landmark_counts() == [1, 2] and r.keys[1] is not chain.keys[1]


@pytest.mark.parametrize("change, words", [
    (lambda c: c.added(ma.Curve(np.c_[np.cos(T * 6), np.sin(T * 6)][:-1], closed=True)),
     "keys are open"),
    (lambda c: c.added(np.zeros((5, 2))), "a key must be a Curve"),
    (lambda c: c.removed(3), "key 3 is not one of 0..2"),
    (lambda c: c.moved(0, -1), "key -1"),
    (lambda c: c.landmarks(2), "pair 2 is not one of 0..1"),
    (lambda c: c.with_landmarks(0, [(0.1, 1.5)]), "1.5"),
    (lambda c: KeyChain().added(key(0.1), [(0.1, 0.2)]), "no key before it"),
    (lambda c: KeyChain().added(key(0.1)).solve(), "at least 2 keys"),
])
def test_bad_changes_are_refused(chain, change, words):
    with pytest.raises(ma.InputError, match=words):
        change(chain)
