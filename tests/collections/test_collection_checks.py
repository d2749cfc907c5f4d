"""No silent mistakes in a collection: degenerate closed curves are refused by name,
identical curves are reported."""

import warnings

import numpy as np
import pytest

import morph_app as ma
from morph_app import InputError
from morph_app.collections import distance_matrix
from morph_app.collections.inputs import DuplicateCurvesWarning, as_collection, duplicate_groups


@pytest.mark.parametrize("pts", [[[0, 0], [1, 0]], [[0, 0], [1, 0], [0, 0]],
                                 [[0, 0], [1, 0], [1, 0], [0, 0], [1, 0]]])
def test_a_closed_curve_of_fewer_than_three_distinct_points_is_refused(pts, make_curve):
    good = make_curve(n=30, modes=3, closed=True)
    with pytest.raises(InputError, match=r"bad\.csv: a closed curve needs at least 3 distinct"):
        as_collection([good, np.array(pts, float)], closed=True, names=["ok.csv", "bad.csv"])


def test_an_open_two_point_curve_is_still_a_curve(make_curve):
    coll = as_collection([np.array([[0.0, 0], [1, 0]]), make_curve(n=30)])
    assert len(coll) == 2


def test_identical_curves_are_reported_by_name(make_curve):
    a, b = make_curve(n=30, modes=3), make_curve(n=30, modes=3)
    items = [a, b, a.copy(), ma.Curve(b)]
    coll = as_collection(items, names=["a.csv", "b.csv", "a2.csv", "b2.csv"])
    assert duplicate_groups(coll) == [("a.csv", "a2.csv"), ("b.csv", "b2.csv")]
    with pytest.warns(DuplicateCurvesWarning, match="a.csv = a2.csv; b.csv = b2.csv"):
        D = distance_matrix(items, n_samples=20, jobs=1,
                            names=["a.csv", "b.csv", "a2.csv", "b2.csv"])
    assert D.distance("a.csv", "a2.csv") == pytest.approx(0.0, abs=1e-9)


def test_no_warning_without_duplicates(make_curve):
    items = [make_curve(n=30, modes=3) for _ in range(3)]
    with warnings.catch_warnings():
        warnings.simplefilter("error", DuplicateCurvesWarning)
        distance_matrix(items, n_samples=20, jobs=1)


def _outline(rng, n=60):
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 1 + 0.2 * np.cos(3 * th + rng.uniform(0, 6))
    return np.c_[r * np.cos(th), r * np.sin(th)]


def test_outlines_matched_as_open_curves_are_warned_of(rng):
    from morph_app.collections.inputs import OpenOutlinesWarning

    outlines = [_outline(rng) for _ in range(3)]
    with pytest.warns(OpenOutlinesWarning, match="closed=True"):
        distance_matrix(outlines, n_samples=20, jobs=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", OpenOutlinesWarning)
        distance_matrix(outlines, n_samples=20, jobs=1, closed=False)  # said: no warning
        distance_matrix(outlines, n_samples=20, jobs=1, closed=True)


def test_open_curves_are_not_outlines(make_curve, rng):
    from morph_app.collections.inputs import OpenOutlinesWarning

    t = np.linspace(0, 1, 50)
    items = [np.c_[t, np.sin(2 * np.pi * w * t)] for w in (1.0, 1.3)] + [_outline(rng)]
    with warnings.catch_warnings():
        warnings.simplefilter("error", OpenOutlinesWarning)
        distance_matrix(items, n_samples=20, jobs=1)
