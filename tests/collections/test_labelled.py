"""Labelled distance matrices: names kept where the matrix stays itself, condensed form,
DataFrame, pickling, and distance_matrix's names."""

import pickle

import numpy as np
import pytest
from scipy.spatial.distance import squareform

from morph_app import InputError
from morph_app.collections import DistanceMatrix, distance_matrix


@pytest.fixture
def D():
    x = np.array([0.0, 1.0, 3.0, 7.0])
    return DistanceMatrix(np.abs(x[:, None] - x[None]), names=["a", "b", "c", "d"])


def test_condensed_is_scipys_squareform(D):
    np.testing.assert_array_equal(D.condensed(), squareform(np.asarray(D)))
    np.testing.assert_array_equal(squareform(D.condensed()), D)


def test_names_kept_by_arithmetic_dropped_by_indexing(D):
    assert (D / D.max()).names == D.names
    assert D.T.names == D.names
    assert type(D[:2]) is np.ndarray and type(D[0]) is np.ndarray
    assert type(D.sum(axis=0)) is np.ndarray
    assert isinstance(D.max(), float) and D.max() == 7.0
    assert D[1, 2] == 2.0


def test_lookups_and_subsets(D):
    assert D.distance("d", "b") == 6.0
    sub = D.subset(["d", "a"])
    assert sub.names == ("d", "a")
    np.testing.assert_array_equal(sub, [[0, 7], [7, 0]])
    assert D.subset([2, 1]).names == ("c", "b")
    with pytest.raises(InputError, match="no item named 'z'"):
        D.distance("a", "z")
    twice = DistanceMatrix(np.zeros((2, 2)), names=["x", "x"])
    with pytest.raises(InputError, match="2 items are named 'x'"):
        twice.index("x")


def test_frame_is_labelled(D):
    pd = pytest.importorskip("pandas")
    frame = D.frame()
    assert isinstance(frame, pd.DataFrame)
    assert list(frame.index) == list(D.names) == list(frame.columns)
    assert frame.loc["b", "d"] == 6.0


def test_pickle_and_npy_keep_the_values(D, tmp_path):
    back = pickle.loads(pickle.dumps(D))
    assert back.names == D.names
    np.testing.assert_array_equal(back, D)
    np.save(tmp_path / "d.npy", D, allow_pickle=False)
    np.testing.assert_array_equal(np.load(tmp_path / "d.npy"), D)


@pytest.mark.parametrize("values, words", [
    (np.zeros((2, 3)), "square"), ([[0, 1], [3, 0]], "not symmetric"),
    ([[0, -1], [-1, 0]], "negative"), ([["a", "b"], ["c", "d"]], "numbers"),
])
def test_not_a_distance_matrix(values, words):
    with pytest.raises(InputError, match=words):
        DistanceMatrix(values)


def test_wrong_number_of_names():
    with pytest.raises(InputError, match="3 names given for a 2 × 2"):
        DistanceMatrix(np.zeros((2, 2)), names=["a", "b", "c"])


def test_distance_matrix_keeps_the_items_names(make_curve):
    curves = [make_curve(n=40, modes=3) for _ in range(3)]
    D = distance_matrix(curves, n_samples=30, jobs=1, names=["x.csv", "y.csv", "z.csv"])
    assert isinstance(D, DistanceMatrix)
    assert D.names == ("x.csv", "y.csv", "z.csv")
    assert distance_matrix(curves, n_samples=30, jobs=1).names == ("curve 0", "curve 1",
                                                                   "curve 2")
    with pytest.raises(InputError, match="2 names given for 3 items"):
        distance_matrix(curves, n_samples=30, jobs=1, names=["x", "y"])
