"""End-to-end behaviour of match() on open curves."""

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import morph_app as ma
from morph_app.core.energy import evaluate_energy
from morph_app.core.sampling import matching_grid, sample_for_matching
from morph_app.core.srv import srv_transform


def _f(t):
    return np.c_[np.cos(3 * t) + t, np.sin(5 * t) + 0.3 * t**2]


def _gamma(u, a=0.5):
    return u - a * np.sin(2 * np.pi * u) / (2 * np.pi)


def test_known_warp_recovered():
    u = np.linspace(0, 1, 200)
    src = ma.Curve(_f(u))
    tgt = ma.Curve(_f(_gamma(u)))  # target = f ∘ γ, so target ∘ γ⁻¹ = source
    res = ma.match(src, tgt)
    s = np.linspace(0, 1, 1001)
    expected = ma.Warp(u, _gamma(u)).inverse()(s)
    assert np.max(np.abs(res.warp(s) - expected)) < 0.01
    assert res.elastic_energy < 1e-3


def test_distinct_shapes_no_worse_than_fdasrsf(make_curve):
    cf = pytest.importorskip("fdasrsf.curve_functions")
    n = 100
    for _ in range(4):
        a, b = make_curve(n=n), make_curve(n=n)
        res = ma.match(a, b, n_samples=n, neighborhood=12)  # fdasrsf allows slopes up to 10
        assert res.energy > 1e-3  # genuinely different shapes
        q1 = cf.curve_to_q(a.T)[0]
        q2 = cf.curve_to_q(b.T)[0]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            gam = cf.optimum_reparam_curve(q1, q2, 0.0, "DP")
        g = matching_grid(n, False)
        src = sample_for_matching(ma.Curve(a), g)
        tgt = sample_for_matching(ma.Curve(b), g)
        theirs = evaluate_energy(src, tgt, ma.Warp(np.linspace(0, 1, n), gam)).elastic
        assert res.energy <= theirs * (1 + 1e-9)


def test_reported_energy_is_the_evaluator(make_curve):
    a, b = make_curve(n=120), make_curve(n=90)
    res = ma.match(a, b, landmarks=[(0.3, 0.4)], lam=2.0, n_samples=80)
    g = matching_grid(80, False)
    src, tgt = sample_for_matching(ma.Curve(a), g), sample_for_matching(ma.Curve(b), g)
    from morph_app.core.landmarks import LandmarkTerm

    term = LandmarkTerm(s0=np.array([0.3]), s1=np.array([0.4]), lam=2.0)
    parts = evaluate_energy(src, tgt, res.warp, landmarks=term)
    assert res.elastic_energy == pytest.approx(parts.elastic, rel=1e-12)
    assert res.landmark_energy == pytest.approx(parts.landmark, rel=1e-12)
    assert res.energy == pytest.approx(parts.total, rel=1e-12)
    assert res.distance == pytest.approx(np.sqrt(parts.elastic))


def test_geodesic_midpoint_is_srv_midpoint_not_point_blend(make_curve):
    a, b = make_curve(n=80), make_curve(n=80) * 3.0 + 5.0
    res = ma.match(a, b, n_samples=80)
    frames = res.path(3)
    tp = res.frame_params
    np.testing.assert_allclose(frames[0], ma.Curve(a).sample(tp), atol=1e-9)
    np.testing.assert_allclose(frames[-1], ma.Curve(b).sample(res.warp(tp)), atol=1e-9)

    def unit_srv(pts):
        q = srv_transform(pts, tp)
        return q / np.sqrt(np.sum(np.sum(q * q, axis=1) * np.diff(tp)))

    mid = unit_srv(frames[0]) + unit_srv(frames[-1])
    mid /= np.sqrt(np.sum(np.sum(mid * mid, axis=1) * np.diff(tp)))
    np.testing.assert_allclose(unit_srv(frames[1]), mid, atol=1e-8)
    blend = 0.5 * (frames[0] + frames[-1])
    assert np.max(np.abs(unit_srv(blend) - mid)) > 0.05
    # position and size interpolate separately: the midpoint frame's length is the mean
    length = np.linalg.norm(np.diff(frames, axis=1), axis=2).sum(axis=1)
    assert length[1] == pytest.approx(0.5 * (length[0] + length[2]), rel=1e-9)


def test_soft_landmark_residual_shrinks_with_lambda(make_curve):
    a, b = make_curve(n=100), make_curve(n=100)
    free = ma.match(a, b, n_samples=100)
    s0 = 0.5
    s1 = float(np.clip(free.warp(s0) + 0.25, 0.05, 0.95))
    residuals = [abs(ma.match(a, b, landmarks=[(s0, s1)], lam=lam, n_samples=100).warp(s0) - s1)
                 for lam in (0.0, 0.1, 1.0, 10.0, 1000.0)]
    assert all(r2 <= r1 + 1e-12 for r1, r2 in zip(residuals, residuals[1:], strict=False))
    assert residuals[-1] < 0.02 < residuals[0]


def test_invariances(make_curve, rng):
    a, b = make_curve(n=100), make_curve(n=100)
    base = ma.match(a, b, n_samples=100)
    moved = ma.match(a * 2.5 + [3, -1], b * 0.1 - 7, n_samples=100)
    s = np.linspace(0, 1, 301)
    np.testing.assert_allclose(moved.warp(s), base.warp(s), atol=1e-9)
    assert moved.distance == pytest.approx(base.distance, rel=1e-9)
    assert ma.match(a, a, n_samples=100).distance == pytest.approx(0.0, abs=1e-7)


@pytest.mark.parametrize("method", ["dp", "auto"])
def test_reparametrizing_the_source_composes_the_warp(method):
    u = np.linspace(0, 1, 300)
    f = _f(u)
    g = np.c_[np.sin(2 * u) * 2, np.cos(4 * u) - u]
    src, tgt = ma.Curve(f), ma.Curve(g)
    base = ma.match(src, tgt, n_samples=300, method=method)
    gam = ma.Warp(u, _gamma(u, 0.3))
    src2 = ma.Curve(src.sample(gam(u)))  # source ∘ γ
    res = ma.match(src2, tgt, n_samples=300, method=method)
    s = np.linspace(0, 1, 401)
    # the DP's grid optimum composes to the grid's resolution; the polish of "auto" may
    # settle in a neighbouring smooth minimum of the same energy
    limit = 0.03 if method == "dp" else 0.06
    assert np.max(np.abs(res.warp(s) - base.warp(gam(s)))) < limit
    assert res.distance == pytest.approx(base.distance, rel=0.05)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"landmarks": [(1.2, 0.5)]}, "outside"),
        ({"landmarks": [(0.2,)]}, "pairs"),
        ({"lam": -1}, "lam"),
        ({"method": "magic"}, "unknown method"),
        ({"landmark_mode": "firm"}, "landmark_mode"),
        ({"n_samples": 2}, "n_samples"),
        ({"neighborhood": 0}, "neighborhood"),
    ],
)
def test_bad_arguments(make_curve, kwargs, message):
    with pytest.raises(ma.InputError, match=message):
        ma.match(make_curve(n=20), make_curve(n=20), **kwargs)


def test_mismatched_curves_are_input_errors(make_curve):
    with pytest.raises(ma.InputError, match="2-D"):
        ma.match(make_curve(n=20), make_curve(n=20, d=3))
    with pytest.raises(ma.InputError, match="closed"):
        ma.match(ma.Curve(make_curve(n=20)), ma.Curve(make_curve(n=20), closed=True))


def test_any_dimension(make_curve):
    a, b = make_curve(n=60, d=7), make_curve(n=60, d=7)
    res = ma.match(a, b, n_samples=60)
    assert res.path(4).shape == (4, 60, 7)
    one = ma.match(np.linspace(0, 1, 30)[:, None] ** 2, np.linspace(0, 1, 30)[:, None],
                   n_samples=30)
    assert one.elastic_energy < 1e-2


def test_cancel_before_start_and_callback(make_curve):
    import threading

    ev = threading.Event()
    ev.set()
    with pytest.raises(ma.Cancelled):
        ma.match(make_curve(n=30), make_curve(n=30), cancel=ev)
    seen = []
    res = ma.match(make_curve(n=30), make_curve(n=30), callback=lambda k, e: seen.append(e))
    assert seen and seen[-1] == pytest.approx(res.energy)


coeffs = st.lists(st.floats(-2, 2, allow_nan=False), min_size=8, max_size=8)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(ca=coeffs, cb=coeffs, lam=st.floats(0, 100), s0=st.floats(0, 1), s1=st.floats(0, 1))
def test_property_random_smooth_curves(ca, cb, lam, s0, s1):
    t = np.linspace(0, 1, 40)

    def curve(c):
        x = t + c[0] * np.sin(np.pi * t) + c[1] * np.sin(2 * np.pi * t) + 0.3 * c[2] * t**2
        y = c[3] * t + c[4] * np.sin(3 * t) + c[5] * np.cos(2 * np.pi * t) + c[6] * t**3
        return np.c_[x, y + 1e-3 * c[7] * t]

    a, b = curve(ca), curve(cb)
    if ma.Curve(a).length() < 1e-6 or ma.Curve(b).length() < 1e-6:
        return
    res = ma.match(a, b, landmarks=[(s0, s1)], lam=lam, n_samples=30, neighborhood=4)
    v = res.warp.values
    assert np.all(np.isfinite(v)) and np.all(np.diff(v) >= 0)
    assert v[0] == 0.0 and v[-1] == 1.0
    assert res.energy >= 0 and np.isfinite(res.energy)
    assert np.all(np.isfinite(res.path(3)))


@pytest.mark.parametrize("method", ["gradient", "dp+gradient"])
def test_hard_landmarks_hold_for_every_method(make_curve, method):
    res = ma.match(make_curve(n=60), make_curve(n=60), landmarks=[(0.4, 0.7)],
                   landmark_mode="hard", method=method, n_samples=60)
    assert res.warp(0.4) == pytest.approx(0.7, abs=1e-12)


def test_hard_landmarks_with_reversal_keep_the_feasible_orientation(make_curve):
    res = ma.match(make_curve(n=50), make_curve(n=50), landmarks=[(0.3, 0.4), (0.6, 0.7)],
                   landmark_mode="hard", allow_reversal=True, n_samples=50)
    assert not res.reversed
    np.testing.assert_allclose(res.warp([0.3, 0.6]), [0.4, 0.7], atol=1e-12)


@pytest.mark.parametrize("angle", [0.5, 2.5, 3.0])
def test_open_rotation_recovered_at_large_angles(angle):
    u = np.linspace(0, 1, 200)
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    src = ma.Curve(_f(u))
    tgt = ma.Curve(_f(u**1.5) @ rot.T)
    res = ma.match(src, tgt, rotation=True)
    assert res.elastic_energy < 5e-3
    np.testing.assert_allclose(res.rotation, rot.T, atol=0.02)


@pytest.mark.parametrize("bad", ["abc", None, float("inf"), float("nan"), 4.5, True])
def test_numeric_options_are_input_errors(make_curve, bad):
    with pytest.raises(ma.InputError, match="n_samples"):
        ma.match(make_curve(n=20), make_curve(n=20), n_samples=bad)


def test_huge_coordinates_are_an_input_error():
    with pytest.raises(ma.InputError, match="too large"):
        ma.Curve([[0.0, 0.0], [1e200, 1e200], [2e200, 0.0]])


# -- frames at arbitrary path times ------------------------------------------------------------
def test_path_at_equals_path_and_takes_any_times(make_curve):
    a, b = make_curve(n=90), make_curve(n=70) * 2.0 + 1.0
    res = ma.match(a, b, n_samples=60, rotation=True)
    np.testing.assert_allclose(res.path(7), res.path_at(np.linspace(0, 1, 7)), atol=1e-12)
    eased = 0.5 - 0.5 * np.cos(np.pi * np.linspace(0, 1, 5))      # ease in and out
    frames = res.path_at(eased)
    assert frames.shape == (5, 60, 2)
    np.testing.assert_allclose(frames[0], ma.Curve(a).sample(res.frame_params), atol=1e-9)
    # independently of path(): frame τ lies the fraction τ of the geodesic's angle from the
    # source (angles from match distances, every one matched towards ``a``: the forward match
    # a → b alternates rotation and warp and stops at MAX_ROUNDS a few per cent above the
    # reverse one, which rounding alone moved across this tolerance; the DP's grid costs a
    # few hundredths)
    angles = [2.0 * np.arcsin(ma.match(frame, a, n_samples=60, rotation=True).distance / 2.0)
              for frame in frames[1:]]
    theta = angles[-1]                                  # the end frame is b itself
    assert theta == pytest.approx(2.0 * np.arcsin(res.distance / 2.0), rel=0.1)
    for tau, angle in zip(eased[1:], angles, strict=True):
        assert angle / theta == pytest.approx(tau, abs=0.05), tau
    # any order, repeats: frame k is the frame at times[k]
    again = res.path_at([0.3, 0.0, 0.3])
    np.testing.assert_allclose(again[0], again[2], atol=1e-15)
    np.testing.assert_allclose(again[1], frames[0], atol=1e-12)
    np.testing.assert_allclose(res.path_at([0.3])[0], again[0], atol=1e-12)


@pytest.mark.parametrize("bad", [[1.5], [-0.1], [np.nan], [], [[0.1, 0.2]], ["a"]])
def test_path_at_bad_times_are_input_errors(make_curve, bad):
    res = ma.match(make_curve(n=40), make_curve(n=40), n_samples=30)
    with pytest.raises(ma.InputError, match="path times"):
        res.path_at(bad)
