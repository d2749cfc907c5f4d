"""Distance matrices: every entry is a ``match`` distance, bad collections refused early."""

import numpy as np
import pytest

from morph_app import Curve, InputError
from morph_app.collections import distance_matrix
from morph_app.core.match import match  # the function (ma.match), not the module

N = 40  # grid per curve: small, the entries are compared with match at the same size


@pytest.fixture
def open_curves(make_curve):
    return [make_curve(n=50, modes=3) for _ in range(4)]


@pytest.fixture
def closed_curves(make_curve):
    return [make_curve(n=50, modes=3, closed=True) for _ in range(3)]


def _pairs(n):
    return [(i, j) for i in range(n) for j in range(i + 1, n)]


def test_entries_are_match_distances_open(open_curves):
    D = distance_matrix(open_curves, n_samples=N, jobs=1)
    assert D.shape == (4, 4)
    assert np.all(np.diag(D) == 0.0)
    np.testing.assert_array_equal(D, D.T)
    for i, j in _pairs(4):
        ref = match(Curve(open_curves[i]), Curve(open_curves[j]), n_samples=N).distance
        assert D[i, j] == pytest.approx(ref, rel=1e-12, abs=1e-15)
    assert np.all(D[np.triu_indices(4, 1)] > 0.0)


def test_entries_are_match_distances_closed(closed_curves):
    D = distance_matrix(closed_curves, closed=True, n_samples=N, jobs=1)
    for i, j in _pairs(3):
        ref = match(Curve(closed_curves[i], closed=True), Curve(closed_curves[j], closed=True),
                    n_samples=N).distance
        assert D[i, j] == pytest.approx(ref, rel=1e-12)


@pytest.mark.parametrize("rule", ["min", "mean"])
def test_both_direction_rules(open_curves, rule):
    curves = open_curves[:3]
    D = distance_matrix(curves, n_samples=N, rule=rule, jobs=1, method="dp")
    for i, j in _pairs(3):
        fwd = match(Curve(curves[i]), Curve(curves[j]), n_samples=N, method="dp").distance
        bwd = match(Curve(curves[j]), Curve(curves[i]), n_samples=N, method="dp").distance
        want = min(fwd, bwd) if rule == "min" else 0.5 * (fwd + bwd)
        assert D[i, j] == pytest.approx(want, rel=1e-12)
        assert D[j, i] == D[i, j]


def test_landmarks_use_the_labels_both_curves_carry(open_curves):
    curves = open_curves[:3]
    labels = [{"a": 0.2, "b": 0.7}, {"a": 0.3}, {"a": 0.25, "b": 0.6, "c": 0.9}]
    D = distance_matrix(curves, landmarks=labels, lam=20.0, n_samples=N, jobs=1)
    want = {(0, 1): [(0.2, 0.3)], (0, 2): [(0.2, 0.25), (0.7, 0.6)], (1, 2): [(0.3, 0.25)]}
    for (i, j), lm in want.items():
        ref = match(Curve(curves[i]), Curve(curves[j]), landmarks=lm, lam=20.0,
                    n_samples=N).distance
        assert D[i, j] == pytest.approx(ref, rel=1e-12)
    plain = distance_matrix(curves, n_samples=N, jobs=1)
    assert not np.allclose(plain, D)  # the landmarks did change the alignments


def test_invariant_under_rigid_motion_and_scale(closed_curves):
    c = np.asarray(closed_curves[0])
    ang = 0.7
    rot = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
    moved = [3.0 * c @ rot.T + [5.0, -2.0], np.roll(c, 10, axis=0), closed_curves[1]]
    D = distance_matrix([c] + moved, closed=True, n_samples=N, jobs=1)
    assert D[0, 1] < 1e-6
    assert D[0, 2] < 0.05 * D[0, 3]  # a reseed onto a grid node is free


def test_progress_reports_every_pair(open_curves):
    calls = []
    distance_matrix(open_curves, n_samples=N, jobs=1, progress=lambda d, t: calls.append((d, t)))
    assert calls[0] == (0, 6) and calls[-1] == (6, 6)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)


@pytest.mark.parametrize("curves, kwargs, words", [
    ([], {}, "empty"),
    ([np.eye(3)[:, :2]], {}, "at least 2"),
    ("curves.csv", {}, "sequence"),
])
def test_bad_collections(curves, kwargs, words):
    with pytest.raises(InputError, match=words):
        distance_matrix(curves, jobs=1, **kwargs)


def test_mixed_kinds_and_options_refused_before_work(open_curves, closed_curves):
    seen = []

    def progress(done, total):
        seen.append(done)

    mixed = [Curve(open_curves[0]), Curve(closed_curves[0], closed=True)]
    with pytest.raises(InputError, match="mixes open and closed"):
        distance_matrix(mixed, jobs=1, progress=progress)
    with pytest.raises(InputError, match="mixes dimensions"):
        distance_matrix([open_curves[0], np.c_[open_curves[1], open_curves[1][:, 0]]], jobs=1,
                        progress=progress)
    with pytest.raises(InputError, match="unknown solver setting"):
        distance_matrix(open_curves, jobs=1, n_sample=50, progress=progress)
    with pytest.raises(InputError, match="n_samples"):
        distance_matrix(open_curves, jobs=1, n_samples=2, progress=progress)
    with pytest.raises(InputError, match="jobs"):
        distance_matrix(open_curves, jobs=0, progress=progress)
    with pytest.raises(InputError, match="pair rule"):
        distance_matrix(open_curves, jobs=1, rule="max", progress=progress)
    with pytest.raises(InputError, match="landmarks are given for 2 curves"):
        distance_matrix(open_curves, jobs=1, landmarks=[{}, {}], progress=progress)
    with pytest.raises(InputError, match="outside the reference parameter range"):
        distance_matrix(open_curves, jobs=1, landmarks=[{"a": 1.5}, {}, {}, {}],
                        progress=progress)
    with pytest.raises(InputError, match="closed"):
        distance_matrix([Curve(open_curves[0]), open_curves[1]], closed=True, jobs=1)
    with pytest.raises(InputError, match="different orders"):
        distance_matrix(open_curves[:2], jobs=1, landmark_mode="hard", lam=1.0,
                        landmarks=[{"a": 0.2, "b": 0.8}, {"a": 0.7, "b": 0.3}],
                        progress=progress)
    assert seen == []  # nothing started


def test_options_object_or_keywords_not_both(open_curves):
    from morph_app import SolveOptions

    opts = SolveOptions(n_samples=N)
    D = distance_matrix(open_curves[:2], options=opts, jobs=1)
    assert D[0, 1] == pytest.approx(distance_matrix(open_curves[:2], n_samples=N, jobs=1)[0, 1])
    with pytest.raises(InputError, match="not both"):
        distance_matrix(open_curves[:2], options=opts, n_samples=N, jobs=1)


def test_min_rule_is_invariant_under_reordering(open_curves):
    order = [2, 0, 3, 1]
    D = distance_matrix(open_curves, n_samples=N, rule="min", jobs=1)
    P = distance_matrix([open_curves[k] for k in order], n_samples=N, rule="min", jobs=1)
    np.testing.assert_array_equal(P, D[np.ix_(order, order)])


@pytest.mark.parametrize("both", [False, True])
@pytest.mark.parametrize("seed", range(6))
def test_pair_table_group_pairs_join_the_same_groups_as_every_pair(both, seed):
    """The crossing check of hard landmarks sees one pair per pair of label orders: the
    groups it joins are exactly those the job's pairs join, for any grouping."""
    from morph_app.collections.pairs import MatrixPairs

    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 12))
    group = rng.integers(0, int(rng.integers(1, 5)), size=n).tolist()
    table = MatrixPairs(n, both)
    every = {(group[i], group[j]) for i, j in table.pairs()}
    reps = list(table.group_pairs(group))
    assert {(group[i], group[j]) for i, j in reps} == every
    assert len(reps) == len(every)  # one pair each
    assert set(reps) <= set(table.pairs())  # pairs of the job itself


def test_crossing_hard_landmarks_are_found_among_many_curves(open_curves):
    items = open_curves * 5  # 20 curves, labels in two orders: c8 crosses every other
    labels = [{"a": 0.2, "b": 0.8}] * 20
    labels[8] = {"a": 0.7, "b": 0.3}
    names = [f"c{k}" for k in range(20)]
    with pytest.raises(InputError, match="c0 and c8 are in different orders"):
        distance_matrix(items, jobs=1, landmark_mode="hard", lam=1.0, landmarks=labels,
                        names=names)
