"""Curve validation, resampling, projection; Warp inverse and composition."""

import numpy as np
import pytest

import morph_app as ma
from morph_app.core.srv import srv_inverse, srv_norm2, srv_transform


@pytest.mark.parametrize(
    "points, message",
    [
        ([[0, 0], [np.nan, 1]], "not finite"),
        ([[0, 0]], "at least 2"),
        ([[1, 1], [1, 1], [1, 1]], "zero length"),
        ([0, 1, 2], "(N, d)"),
        ([["a", "b"], ["c", "d"]], "numbers"),
        (np.zeros((3, 2, 2)), "(N, d)"),
    ],
)
def test_bad_curves_raise_input_error(points, message):
    with pytest.raises(ma.InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        ma.Curve(points)


def test_input_error_is_value_error():
    assert issubclass(ma.InputError, ValueError)


def test_duplicates_dropped_keeping_parameters():
    c = ma.Curve([[0, 0], [0, 0], [1, 0], [2, 0], [2, 0]])
    assert len(c) == 3
    np.testing.assert_allclose(c.params, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(c.points, [[0, 0], [1, 0], [2, 0]])


def test_closed_curve_drops_repeated_first_point():
    sq = [[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]
    c = ma.Curve(sq, closed=True)
    assert len(c) == 4
    assert c.length() == pytest.approx(4.0)
    np.testing.assert_allclose(c.params, [0, 0.25, 0.5, 0.75])


def test_resampled_is_uniform_in_arc_length(make_curve):
    c = ma.Curve(make_curve(n=50))
    r = c.resampled(300)
    seg = np.linalg.norm(np.diff(r.points, axis=0), axis=1)
    # chords of a polyline resampled evenly in arc length: equal except at corners
    assert np.median(np.abs(seg - c.length() / 299)) < 1e-3 * c.length() / 299
    assert r.length() == pytest.approx(c.length(), rel=1e-2)  # chords cut corners
    # the map sends old parameters to normalized arc length
    m = c.arclength_map()
    assert m(0.0) == 0.0 and m(1.0) == pytest.approx(1.0)
    # new points sit on the old curve at the old parameters the inverse map gives
    np.testing.assert_allclose(c.sample(m.inverse()(r.params)), r.points, atol=1e-9)
    # and the new points are evenly spaced along the *old* curve's arc length
    np.testing.assert_allclose(m(m.inverse()(r.params)), r.params, atol=1e-12)


def test_project_snaps_to_nearest_parameter():
    c = ma.Curve([[0, 0], [1, 0], [1, 1]])
    assert c.project([0.5, 0.2]) == pytest.approx(0.25)
    assert c.project([1.3, 0.5]) == pytest.approx(0.75)
    circle = ma.Curve(np.c_[np.cos(np.linspace(0, 2 * np.pi, 100, endpoint=False)),
                            np.sin(np.linspace(0, 2 * np.pi, 100, endpoint=False))],
                      closed=True)
    assert circle.project([0.0, -2.0]) == pytest.approx(0.75, abs=1e-3)


def test_reversed_and_with_start_keep_the_shape():
    c = ma.Curve([[0, 0], [2, 0], [2, 1], [0, 1]], closed=True)
    r = c.reversed()
    np.testing.assert_allclose(r.sample([0.25]), c.sample([0.75]))
    s = c.with_start(0.375)
    np.testing.assert_allclose(s.sample([0.0, 0.5]), c.sample([0.375, 0.875]))
    assert s.length() == pytest.approx(c.length())


def test_srv_round_trip_and_zero_speed(make_curve):
    pts = make_curve(n=80)
    t = np.linspace(0, 1, 80)
    q = srv_transform(pts, t)
    back = srv_inverse(q, t, start=pts[0])
    np.testing.assert_allclose(back, pts, atol=1e-12)
    assert srv_norm2(q, t) == pytest.approx(ma.Curve(pts).length())
    q0 = srv_transform(np.array([[0.0, 0], [0, 0], [1, 0]]), np.array([0, 0.5, 1]))
    assert np.all(np.isfinite(q0)) and np.all(q0[0] == 0)


def test_warp_inverse_and_compose(rng):
    t = np.linspace(0, 1, 9)
    v = np.concatenate([[0], np.cumsum(rng.uniform(0.1, 1, 8))])
    v /= v[-1]
    w = ma.Warp(t, v)
    s = rng.uniform(0, 1, 50)
    np.testing.assert_allclose(w.inverse()(w(s)), s, atol=1e-12)
    g = ma.Warp([0, 0.3, 1], [0, 0.6, 1])
    comp = w.compose(g)
    np.testing.assert_allclose(comp(s), w(g(s)), atol=1e-12)


def test_circle_warp_inverse(rng):
    w = ma.Warp([0, 0.4, 1], [0.7, 1.1, 1.7], closed=True)
    inv = w.inverse()
    assert 0 <= inv.values[0] < 1
    s = rng.uniform(0, 1, 40)
    np.testing.assert_allclose(np.mod(inv(w(s)) - s + 0.5, 1) - 0.5, 0, atol=1e-12)


@pytest.mark.parametrize("angle", [0.3, 2.5, np.pi])
def test_rotation_power_is_a_geodesic_even_at_a_half_turn(angle, rng):
    from scipy.spatial.transform import Rotation

    from morph_app.core.rotation import rotation_power

    axis = rng.normal(size=3)
    rot = Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle).as_matrix()
    half = rotation_power(rot, 0.5)
    np.testing.assert_allclose(rotation_power(rot, 1.0), rot, atol=1e-12)
    np.testing.assert_allclose(half @ half, rot, atol=1e-12)
    np.testing.assert_allclose(half @ half.T, np.eye(3), atol=1e-12)
    q, _ = np.linalg.qr(rng.normal(size=(5, 5)))
    q *= np.sign(np.linalg.det(q))
    h5 = rotation_power(q, 0.5)
    np.testing.assert_allclose(h5 @ h5, q, atol=1e-12)


def test_closed_crossing_pairs():
    from morph_app.core.landmarks import crossing_pairs

    assert crossing_pairs(np.array([(0.2, 0.3), (0.5, 0.3), (0.7, 0.6)]), True) == [(0, 1)]
    assert crossing_pairs(np.array([(0.2, 0.3), (0.2, 0.4), (0.7, 0.6)]), True) == [(0, 1)]
    assert crossing_pairs(np.array([(0.1, 0.9), (0.5, 0.2), (0.8, 0.1)]), True) == [(1, 2)]
    assert crossing_pairs(np.array([(0.9, 0.05), (0.1, 0.3), (0.5, 0.6)]), True) == []


def test_circle_warp_inverse_with_a_flat_piece_at_the_seam():
    w = ma.Warp([0, 0.2, 0.4, 1], [0.56, 1.26, 1.56, 1.56], closed=True)
    inv = w.inverse()
    s = np.linspace(0, 1, 11)
    np.testing.assert_allclose(np.mod(w(inv(s)) - s + 0.5, 1) - 0.5, 0, atol=1e-9)


def test_sampling_polyline_is_made_once_read_only_and_not_pickled():
    import pickle

    rng = np.random.default_rng(5)
    pts = rng.normal(size=(12, 2)).cumsum(axis=0)
    c = ma.Curve(pts, closed=True)
    s = rng.uniform(-0.5, 1.5, 40)
    # a closed curve's samples: linear between nodes, the closing segment back to the start
    ext = np.vstack([pts, pts[:1]])
    par = np.append(np.arange(12) / 12, 1.0)
    ref = np.stack([np.interp(np.mod(s, 1.0), par, ext[:, k]) for k in range(2)], axis=-1)
    np.testing.assert_array_equal(c.sample(s), ref)
    nodes, params = c.nodes()
    assert nodes is c.nodes()[0] and not nodes.flags.writeable and not params.flags.writeable
    size = len(pickle.dumps(ma.Curve(pts, closed=True)))
    assert len(pickle.dumps(c)) == size  # the sampled curve pickles as small as a fresh one
    back = pickle.loads(pickle.dumps(c))
    assert back.closed and not back.points.flags.writeable
    np.testing.assert_array_equal(back.sample(s), ref)
