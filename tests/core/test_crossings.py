"""Self-crossings of plane polylines: the grid against all pairs (issue 21, item 2)."""

from fractions import Fraction

import numpy as np
import pytest
from reference.crossings import reference_crossings, segments_meet

from morph_app.animation.crossings import in_between_crossings, self_crossings
from morph_app.core.curve import Curve
from morph_app.core.errors import InputError
from morph_app.core.match import match
from morph_app.core.synthetic import random_smooth_curve

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")


def pairs_of(crossings):
    return [(c.i, c.j) for c in crossings]


def figure_eight(n=200):
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.c_[np.sin(t), np.sin(t) * np.cos(t)]


# -- constructed cases ---------------------------------------------------------------------
def test_figure_eight_crosses_once_at_its_centre_and_a_circle_never():
    found = self_crossings(figure_eight(201), closed=True)
    assert len(found) == 1
    assert np.allclose(found[0].point, 0.0, atol=1e-3)
    t = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    assert self_crossings(np.c_[np.cos(t), np.sin(t)], closed=True) == []
    assert self_crossings(np.c_[np.cos(t), np.sin(t)], closed=False) == []


def test_crossing_point_and_indices_are_exact_for_a_bow_tie():
    bow = [[0, 0], [2, 2], [2, 0], [0, 2]]
    (c,) = self_crossings(bow, closed=True)
    assert (c.i, c.j) == (0, 2) and np.allclose(c.point, [1, 1])
    # open: the closing segment is not there, the other two still cross
    assert pairs_of(self_crossings(bow, closed=False)) == [(0, 2)]


def test_fold_back_touch_and_repeated_points():
    spike = [[0, 0], [2, 0], [1, 0], [1, 1]]  # segment 1 retraces segment 0 …
    assert pairs_of(self_crossings(spike)) == [(0, 1), (0, 2)]  # … and 2 leaves from on it
    assert pairs_of(self_crossings(spike)) == reference_crossings(spike, False)
    touch = [[0, 0], [2, 0], [2, 1], [1, 0], [1, -1]]  # the third segment touches the first
    assert pairs_of(self_crossings(touch)) == [(0, 2), (0, 3)]
    # a repeated point is one point: no zero-length segment, the input's indices are kept
    doubled = [[0, 0], [2, 2], [2, 2], [2, 0], [0, 2], [0, 2]]
    assert pairs_of(self_crossings(doubled, closed=True)) == [(0, 3)]
    assert pairs_of(self_crossings(doubled, closed=True)) == reference_crossings(doubled, True)


def test_in_between_frames_that_cross_while_neither_key_does():
    # a closed curve passes through a figure-eight between simple ovals
    t = np.linspace(0, 2 * np.pi, 120, endpoint=False)
    a = np.c_[np.cos(t), 0.5 * np.sin(t)]
    b = np.c_[np.cos(t), -0.5 * np.sin(t)]
    eight = np.c_[np.cos(t), 0.5 * np.sin(2 * t)]
    frames = np.stack([a, 1.1 * a, eight, 1.1 * b, b])
    found = in_between_crossings(frames, closed=True)
    assert sorted(found) == [2]
    assert np.allclose(found[2][0].point, 0.0, atol=1e-2)
    # when a key crosses itself already, the morph is not to blame
    assert in_between_crossings(frames[2:], closed=True) == {}
    # and a straight morph between two simple shapes: nothing
    assert in_between_crossings(np.stack([a, 0.5 * (a + 1.2 * a), 1.2 * a]), True) == {}


def test_a_real_morph_that_loops_between_two_simple_keys():
    # two random simple closed curves (seed found by search) whose geodesic loops midway;
    # whether it loops is the solver's business, that every frame agrees with all pairs ours
    rng = np.random.default_rng(27)
    a = random_smooth_curve(rng, n=80, modes=3, closed=True)
    b = random_smooth_curve(rng, n=80, modes=3, closed=True)
    res = match(Curve(a, closed=True), Curve(b, closed=True), n_samples=80)
    frames = res.path(11)
    found = in_between_crossings(frames, closed=True)
    assert 0 not in found and 10 not in found
    for f in range(len(frames)):
        brute = reference_crossings(frames[f], True)
        assert pairs_of(self_crossings(frames[f], closed=True)) == brute
        if 0 < f < len(frames) - 1:
            assert (f in found) == bool(brute)


# -- against the reference -----------------------------------------------------------------
@pytest.mark.parametrize("closed", [False, True])
def test_random_walks_match_all_pairs(rng, closed):
    for n in (3, 4, 7, 30, 120):
        pts = np.cumsum(rng.normal(size=(n, 2)), axis=0)
        assert pairs_of(self_crossings(pts, closed)) == reference_crossings(pts, closed), n


@pytest.mark.parametrize("closed", [False, True])
def test_integer_grids_with_collinear_and_touching_segments_match_all_pairs(rng, closed):
    for _ in range(40):
        pts = rng.integers(0, 4, size=(int(rng.integers(3, 12)), 2)).astype(float)
        assert pairs_of(self_crossings(pts, closed)) == reference_crossings(pts, closed), pts


def test_long_random_curve_with_many_crossings_matches_all_pairs(rng):
    t = np.linspace(0, 1, 260)
    pts = np.c_[np.cos(25 * t) + 0.015 * rng.normal(size=260), np.sin(23 * t) + t]
    assert pairs_of(self_crossings(pts, True)) == reference_crossings(pts, True)


def test_large_simple_curve_is_fast_enough_to_be_routine():
    # 200 000 points of a simple spiral: the grid finds nothing (all pairs would be 2e10)
    t = np.linspace(0.0, 40 * np.pi, 200_000)
    spiral = np.c_[t * np.cos(t), t * np.sin(t)]
    assert self_crossings(spiral) == []
    spiral[150_000] = [0.0, 0.0]  # a spike back to the centre crosses many turns
    found = pairs_of(self_crossings(spiral))
    # only the spike's two segments can meet anything: all pairs for those two, exactly,
    # on the segments whose bounding box overlaps theirs (the others cannot touch them)
    spike = (149_999, 150_000)
    lo, hi = np.minimum(spiral[:-1], spiral[1:]), np.maximum(spiral[:-1], spiral[1:])
    exact = [tuple(Fraction(float(c)) for c in p) for p in spiral[149_999:150_002]]
    expected = set()
    for k, (a, b) in zip(spike, ((exact[0], exact[1]), (exact[1], exact[2])), strict=True):
        near = np.all((lo <= hi[k]) & (hi >= lo[k]), axis=1)
        for m in np.flatnonzero(near):
            if abs(int(m) - k) <= 1:
                continue  # the neighbours share an end point, and do not fold back here
            p, q = (tuple(Fraction(float(c)) for c in spiral[m + d]) for d in (0, 1))
            if segments_meet(a, b, p, q):
                expected.add((min(k, int(m)), max(k, int(m))))
    assert len(expected) > 20  # about fifteen turns, crossed on the way in and out
    assert found == sorted(expected)


@pytest.mark.parametrize("points, words", [
    (np.zeros((5, 3)), "plane"), ([[0, 0], [1, np.nan], [2, 0]], "finite"), ("abc", "array"),
])
def test_bad_points(points, words):
    with pytest.raises(InputError, match=words):
        self_crossings(points)


def test_bad_closed_flag_and_tiny_inputs():
    with pytest.raises(InputError, match="closed"):
        self_crossings([[0, 0], [1, 0], [1, 1]], closed="yes")
    assert self_crossings([[0, 0], [1, 1]]) == []
    assert self_crossings([[0, 0], [0, 0], [0, 0]], closed=True) == []
