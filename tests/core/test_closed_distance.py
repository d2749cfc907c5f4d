"""The closed-curve distance on real outlines (issue 34, docs/design.md §2): the great-circle
angle of the aligned pair — zero on moved, turned, scaled and re-seeded copies, symmetric
between the two directions, never below the chord, and what ``distance_matrix`` reports."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from closed_families import mpeg7_outlines, mpeg7_pairs, rot2

import morph_app as ma
from morph_app.collections import distance_matrix
from morph_app.core.closed.match import great_circle_distance

N = 100  # the outlines' own sampling


def test_great_circle_distance_is_the_angle_of_the_chord():
    for angle in (0.0, 1e-4, 0.3, 1.5, np.pi):
        chord2 = (2.0 * np.sin(angle / 2.0)) ** 2
        assert great_circle_distance(chord2) == pytest.approx(angle, abs=1e-12)
    assert great_circle_distance(-1e-17) == 0.0 and great_circle_distance(4.0 + 1e-15) == np.pi


def test_copies_of_real_outlines_are_at_distance_zero(rng):
    shapes = mpeg7_outlines()
    for c in (0, 4, 9, 12):
        points = shapes[c, int(rng.integers(6))]
        src = ma.Curve(points, closed=True)
        for deg, scale, shift, roll in ((0, 1.0, 0, 0), (37, 0.05, 3, 11), (-150, 40.0, -7, 63),
                                        (90, 1.0, 0, 99)):
            copy = np.roll(points, roll, axis=0) @ rot2(deg).T * scale + shift
            res = ma.match(src, ma.Curve(copy, closed=True), n_samples=N)
            assert res.distance <= 1e-6


def test_distance_is_the_angle_of_the_aligned_pair_and_symmetric_on_real_pairs(rng):
    rel = []
    for src, tgt, _ in mpeg7_pairs(rng, 20):
        ab = ma.match(src, tgt, n_samples=N)
        ba = ma.match(tgt, src, n_samples=N)
        for res in (ab, ba):
            assert res.distance == great_circle_distance(res.elastic_energy)
            assert res.distance >= np.sqrt(res.elastic_energy)
        rel.append(abs(ab.distance - ba.distance) / max(ab.distance, ba.distance))
    rel = np.array(rel)
    assert np.mean(rel <= 0.01) >= 0.95, rel
    assert np.max(rel) < 0.05, rel


def test_distance_matrix_of_real_outlines_is_symmetric_with_zero_diagonal():
    shapes = mpeg7_outlines()
    curves = [ma.Curve(shapes[c, i], closed=True) for c, i in ((0, 0), (0, 1), (7, 0), (7, 3))]
    D = distance_matrix(curves, n_samples=50, jobs=1)
    assert np.array_equal(D, D.T) and np.all(np.diag(D) == 0.0)
    assert D[0, 2] == ma.match(curves[0], curves[2], n_samples=50).distance
    # one class is nearer than the other for each shape
    assert D[0, 1] < min(D[0, 2], D[0, 3]) and D[2, 3] < min(D[0, 2], D[1, 2])


def test_geodesic_is_straightened_on_request_and_travels_with_the_result():
    shapes = mpeg7_outlines()
    res = ma.match(ma.Curve(shapes[3, 0], closed=True), ma.Curve(shapes[3, 1], closed=True),
                   n_samples=60)
    assert res.geodesic._path is None  # the distance needed no path
    sent = pickle.loads(pickle.dumps(res))
    assert sent.geodesic._path is not None
    np.testing.assert_array_equal(sent.path(5), res.path(5))
    assert res.geodesic.length == sent.geodesic.length > 0.0


def test_cancelled_geodesic_raises_and_is_not_kept():
    import threading

    shapes = mpeg7_outlines()
    flag = threading.Event()
    res = ma.match(ma.Curve(shapes[5, 0], closed=True), ma.Curve(shapes[6, 1], closed=True),
                   n_samples=40, cancel=flag)
    flag.set()
    with pytest.raises(ma.Cancelled):
        res.path(5)
    assert res.geodesic._path is None
    flag.clear()
    assert res.path(5).shape == (5, 40, 2)


def test_geodesic_runs_between_the_matched_polylines_and_is_no_shorter_than_the_angle(rng):
    for src, tgt, _ in mpeg7_pairs(rng, 4):
        res = ma.match(src, tgt, n_samples=80)
        geo = res.geodesic
        q0, q1 = geo.endpoint_srvs
        h = np.diff(geo._grid)
        # the ends are the matched pair exactly: their chord is the match's √E
        chord2 = float(np.sum(np.sum((q0 - q1) ** 2, axis=1) * h))
        assert chord2 == pytest.approx(res.elastic_energy, rel=1e-9)
        # straightened on the unit-length closed curves: at least the great-circle angle
        assert geo.length >= res.distance * (1.0 - 1e-9)
        assert geo.length <= 1.05 * res.distance


def test_the_geodesic_grid_carries_its_srvs_for_a_new_straightening():
    from morph_app.core.closed.geodesic import path_straighten

    th = np.linspace(0.0, 2.0 * np.pi, 60, endpoint=False)
    a = ma.Curve(np.c_[np.cos(th), 0.6 * np.sin(th)], closed=True)
    b = ma.Curve(np.c_[(1.0 + 0.2 * np.cos(3 * th)) * np.cos(th), np.sin(th)], closed=True)
    geo = ma.match(a, b, n_samples=60).geodesic
    grid = geo.grid  # read first: the ends are laid out on first use, whatever it is
    q0, q1 = geo.endpoint_srvs
    assert grid.shape == (len(q0) + 1,) and np.all(np.diff(grid) > 0)
    again = path_straighten(q0, q1, geo.grid, n_steps=8)
    assert again.length == pytest.approx(geo.length, rel=0.02)
