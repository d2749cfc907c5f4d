"""``nearest``: the k nearest members, equal to brute force over ``match``."""

import numpy as np
import pytest
from solver_calls import solved_pairs

from morph_app import Curve, InputError
from morph_app.collections import distance_matrix, nearest
from morph_app.core.match import match

N = 20


@pytest.mark.slow  # 100 queries against a brute force: ~25 s
def test_equal_to_brute_force_on_100_queries(rng, make_curve):
    collection = [make_curve(n=30, modes=3) for _ in range(6)]
    queries = [make_curve(n=30, modes=3) for _ in range(100)]
    members = [Curve(c) for c in collection]
    for q in queries:
        hits = nearest(q, collection, k=3, n_samples=N, neighborhood=3, jobs=1)
        brute = sorted((match(Curve(q), m, n_samples=N, neighborhood=3).distance, j)
                       for j, m in enumerate(members))
        assert [(h.index, h.distance) for h in hits] == [(j, d) for d, j in brute[:3]]


def test_a_member_finds_itself_first(make_curve):
    collection = [make_curve(n=40, modes=3, closed=True) for _ in range(4)]
    hits = nearest(collection[2], collection, k=4, closed=True, n_samples=N, jobs=1)
    assert hits[0].index == 2 and hits[0].distance < 1e-6
    assert [h.distance for h in hits] == sorted(h.distance for h in hits)
    index, distance = hits[1]  # plain tuples too
    assert index == hits[1].index


def test_query_is_the_source_of_every_pair(make_curve):
    collection = [make_curve(n=40, modes=3) for _ in range(3)]
    D = distance_matrix([collection[0]] + collection[1:], n_samples=N, jobs=1)
    hits = nearest(collection[0], collection[1:], k=2, n_samples=N, jobs=1)
    assert sorted(h.distance for h in hits) == sorted(D[0, 1:])


def test_query_landmarks(make_curve):
    collection = [make_curve(n=40, modes=3) for _ in range(3)]
    q = make_curve(n=40, modes=3)
    labels = [{"a": 0.3}, {"a": 0.5}, {}]
    hits = nearest(q, collection, k=3, landmarks=labels, query_landmarks={"a": 0.4},
                   lam=30.0, n_samples=N, jobs=1)
    got = {h.index: h.distance for h in hits}
    ref = match(Curve(q), Curve(collection[1]), landmarks=[(0.4, 0.5)], lam=30.0,
                n_samples=N).distance
    assert got[1] == pytest.approx(ref, rel=1e-12)


def test_bad_queries(make_curve):
    collection = [make_curve(n=40, modes=3) for _ in range(3)]
    assert len(nearest(collection[0], collection, k=5, n_samples=N, jobs=1)) == 3
    for k in (0, 2.5, "3"):
        with pytest.raises(InputError, match="k must be"):
            nearest(collection[0], collection, k=k, jobs=1)
    with pytest.raises(InputError, match="mixes open and closed"):
        nearest(Curve(make_curve(n=40, closed=True), closed=True), collection, jobs=1)
    with pytest.raises(InputError, match="empty"):
        nearest(collection[0], [], jobs=1)
    with pytest.raises(InputError, match="mixes dimensions"):
        nearest(np.c_[collection[0], collection[0][:, 0]], collection, k=1, jobs=1)


# -- answering from what was computed before (issue 35) ----------------------------------------


def test_nearest_from_a_matrix_solves_nothing(make_curve, monkeypatch):
    from morph_app.collections import DistanceMatrix, nearest_in_matrix

    D = DistanceMatrix([[0, 3, 1, 2], [3, 0, 4, 5], [1, 4, 0, 1], [2, 5, 1, 0]],
                       names=["a", "b", "c", "d"])
    solved = solved_pairs(monkeypatch)
    hits = nearest("a", distances=D, k=2)
    assert hits == [(2, 1.0), (3, 2.0)] and solved == []  # rows of the matrix
    assert nearest_in_matrix(D, 2, k=5) == [(0, 1.0), (3, 1.0), (1, 4.0)]  # ties: lower row
    assert nearest_in_matrix(D, "c", ["d", "b", "c"], k=2) == [(2, 0.0), (0, 1.0)]
    assert nearest_in_matrix(np.asarray(D), 1, k=1) == [(0, 3.0)]  # a plain array


@pytest.mark.parametrize("call, words", [
    (lambda D: nearest("z", distances=D), "no item named 'z'"),
    (lambda D: nearest(7, distances=D), "row 7 is outside"),
    (lambda D: nearest(True, distances=D), "a name or a row"),
    (lambda D: nearest("a", distances=D, n_samples=30), "n_samples would not be used"),
    (lambda D: nearest("a", distances=D, cache="x.cache"), "cache would not be used"),
    (lambda D: nearest("a", "b", distances=D), "list of names"),
    (lambda D: nearest("a", [], distances=D), "among is empty"),
    (lambda D: nearest("a"), "needs a collection"),
])
def test_nearest_from_a_matrix_mistakes(call, words):
    from morph_app.collections import DistanceMatrix

    D = DistanceMatrix([[0, 1], [1, 0]], names=["a", "b"])
    with pytest.raises(InputError, match=words):
        call(D)


def test_nearest_reads_the_pairs_distances_cached_in_either_direction(make_curve, tmp_path,
                                                                      monkeypatch):
    collection = [make_curve(n=40, modes=3) for _ in range(4)]
    cache = tmp_path / "d.cache"
    D = distance_matrix(collection, n_samples=N, jobs=1, cache=cache)  # (i, j), i < j
    solved = solved_pairs(monkeypatch)
    hits = nearest(collection[2], collection, k=4, n_samples=N, jobs=1, cache=cache)
    assert solved == [(0, 3)]  # only the query against itself, which no matrix holds
    got = {h.index: h.distance for h in hits}
    assert hits[0].index == 2 and got[2] < 1e-6
    assert [got[j] for j in (0, 1, 3)] == [D[2, j] for j in (0, 1, 3)]  # exactly the matrix's
    solved.clear()
    assert nearest(collection[2], collection, k=4, n_samples=N, jobs=1, cache=cache) == hits
    assert solved == []  # and now the self pair is cached too
    # other settings are not mixed in
    nearest(collection[2], collection, k=1, n_samples=N, neighborhood=3, jobs=1, cache=cache)
    assert len(solved) == 4
