"""Karcher means in the SRV shape space: midpoints, invariance, monotone history, landmarks."""

import numpy as np
import pytest

from morph_app import Curve, InputError
from morph_app.collections import elastic_mean
from morph_app.collections.mean import MeanNotConverged
from morph_app.core.match import match


def _arc(chord):
    """Great-circle angle of unit vectors a chord apart (open curves: distance = chord)."""
    return 2.0 * np.arcsin(np.asarray(chord) / 2.0)


def _theta(a, b, n):
    return float(_arc(np.sqrt(match(a, b, n_samples=n).elastic_energy)))


def _blob(th, bumps):
    r = 1.0 + sum(a * np.cos(k * th + p) for k, a, p in bumps)
    return np.c_[r * np.cos(th), 0.8 * r * np.sin(th)]


@pytest.fixture
def two_open():
    t = np.linspace(0.0, 1.0, 150)
    return [np.c_[t, 0.3 * np.sin(2 * np.pi * t)],
            np.c_[t, 0.3 * np.sin(2 * np.pi * t ** 1.5) + 0.1 * t]]


def test_mean_of_two_open_curves_is_their_geodesic_midpoint(two_open):
    n = 200
    m = elastic_mean(two_open, n_samples=n, jobs=1, tol=1e-6)
    assert m.converged and m.gradient_norms[-1] < 1e-6
    a, b = (Curve(c) for c in two_open)
    r0, r1 = match(m.mean, a, n_samples=n), match(m.mean, b, n_samples=n)
    d01 = match(a, b, n_samples=n).distance
    # θ is exactly the angle behind the elastic energy match reports (core/energy.py)
    np.testing.assert_allclose(2 - 2 * np.cos(m.distances),
                               [r0.elastic_energy, r1.elastic_energy], rtol=1e-9)
    assert r0.distance == pytest.approx(r1.distance, rel=0.02)  # equidistant ...
    # ... and between: the two angles add up to the angle between the curves
    assert _arc(r0.distance) + _arc(r1.distance) == pytest.approx(_arc(d01), rel=0.01)


def test_mean_of_two_closed_curves_is_their_geodesic_midpoint():
    th = np.linspace(0, 2 * np.pi, 120, endpoint=False)
    a = Curve(np.c_[np.cos(th), 0.6 * np.sin(th)], closed=True)
    b = Curve(_blob(th, [(3, 0.2, 0.0)]), closed=True)
    n = 100
    m = elastic_mean([a, b], n_samples=n, jobs=1, tol=1e-5)
    assert m.converged and m.mean.closed
    d0, d1 = match(m.mean, a, n_samples=n).distance, match(m.mean, b, n_samples=n).distance
    d01 = match(a, b, n_samples=n).distance
    # closed distances are the great-circle angles the mean balances (m.distances, issue 34):
    # the projected, resampled mean is equidistant to 2.6 % here
    np.testing.assert_allclose([d0, d1], m.distances, rtol=1e-9)
    assert d0 == pytest.approx(d1, rel=0.03)
    assert d0 + d1 == pytest.approx(d01, rel=0.015)
    assert min(d0, d1) > 0.4 * d01  # not one of the two


def test_mean_of_transformed_copies_is_the_shape(rng):
    th = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    shape = _blob(th, [(2, 0.15, 0.3), (3, 0.1, 1.0)])
    base = Curve(shape, closed=True)
    copies = []
    for _ in range(4):
        u = np.linspace(0, 1, 200, endpoint=False)
        gamma = u + 0.04 * np.sin(2 * np.pi * u) * rng.uniform(-1, 1)  # reparametrized
        seed = rng.uniform(0, 1)                                          # reseeded
        pts = base.sample(np.mod(gamma + seed, 1.0))
        ang = rng.uniform(-np.pi, np.pi)                                  # rotated
        rot = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
        copies.append(rng.uniform(0.5, 3.0) * pts @ rot.T + rng.normal(size=2))  # rescaled
    n = 80
    m = elastic_mean(copies, closed=True, n_samples=n, jobs=1, tol=1e-4)
    # on this grid a copy is this far from the shape (the DP's rounding of the warps) ...
    floor = max(match(base, Curve(c, closed=True), n_samples=n).distance for c in copies)
    assert floor < 0.05
    # ... and the mean is as close as the copies are, far closer than another shape
    assert match(m.mean, base, n_samples=n).distance < 1.25 * floor
    other = Curve(_blob(th, [(2, 0.3, 0.3)]), closed=True)
    assert match(m.mean, other, n_samples=n).distance > 3 * floor


def test_history_monotone_and_mean_beats_every_member(rng):
    th = np.linspace(0, 2 * np.pi, 100, endpoint=False)
    curves = [Curve(_blob(th, [(2, rng.uniform(0.05, 0.2), rng.uniform(0, 6)),
                               (3, rng.uniform(0.0, 0.1), rng.uniform(0, 6))]), closed=True)
              for _ in range(5)]
    n = 60
    m = elastic_mean(curves, n_samples=n, jobs=1, tol=1e-4)
    assert m.converged
    assert np.all(np.diff(m.history) <= 1e-15)
    assert m.history[-1] == pytest.approx(0.5 * np.mean(m.distances ** 2))
    for j, member in enumerate(curves):
        f_member = 0.5 * np.mean([_theta(member, c, n) ** 2 for c in curves])
        assert m.history[-1] < f_member, j
    # the outputs line up with the curves
    assert len(m.aligned) == len(m.warps) == len(m.rotations) == len(m.distances) == 5
    assert m.shooting.shape == (5, n, 2)


@pytest.mark.parametrize("mode", ["hard", "soft"])
def test_landmarks_of_the_mean_sit_at_the_aligned_labelled_points(mode):
    t = np.linspace(0.0, 1.0, 120)
    curves, labels = [], []
    for k, p in enumerate((1.0, 1.4, 0.7)):
        curves.append(np.c_[t, 0.3 * np.sin(2 * np.pi * t ** p) + 0.05 * k * t])
        peak = 0.25 ** (1.0 / p)  # where sin(2π t^p) peaks
        labels.append({"peak": peak, "end": 0.9, "only-here": 0.5} if k == 0
                      else {"peak": peak, "end": 0.9})
    with pytest.warns(UserWarning, match="only-here"):
        m = elastic_mean(curves, landmarks=labels, n_samples=80, jobs=1, tol=1e-4,
                         landmark_mode=mode, lam=200.0)
    assert set(m.landmarks) == {"peak", "end"}
    tol = 1e-9 if mode == "hard" else 0.02
    for warp, lab in zip(m.warps, labels, strict=True):
        for name, s_mean in m.landmarks.items():
            assert float(warp.inverse()(lab[name])) == pytest.approx(s_mean, abs=tol)
    # the labelled peaks line up on the mean: its own peak is at the label
    ys = m.mean.sample(np.linspace(0, 1, 401)) @ np.array([0.0, 1.0])
    assert abs(np.linspace(0, 1, 401)[np.argmax(ys)] - m.landmarks["peak"]) < 0.03


def test_not_converging_says_so(two_open):
    with pytest.warns(MeanNotConverged, match="max_steps"):
        m = elastic_mean(two_open, n_samples=40, jobs=1, tol=0.0, max_steps=1)
    assert not m.converged and "max_steps" in m.message


def test_bad_settings_refused():
    t = np.linspace(0, 1, 30)
    curves = [np.c_[t, t ** 2], np.c_[t, t ** 3]]
    with pytest.raises(InputError, match="tol"):
        elastic_mean(curves, tol=-1.0, jobs=1)
    with pytest.raises(InputError, match="max_steps"):
        elastic_mean(curves, max_steps=0, jobs=1)
    with pytest.raises(InputError, match="unknown solver setting"):
        elastic_mean(curves, samples=30, jobs=1)
    with pytest.raises(InputError, match="empty"):
        elastic_mean([], jobs=1)


def test_closed_mean_carries_landmarks_on_the_circle(rng):
    from morph_app.core.landmarks import circle_residual

    curves, labels = [], []
    for k in range(3):
        shift = rng.uniform(0, 1)  # each curve starts elsewhere: the label moves with it
        t = 2 * np.pi * np.mod(np.linspace(0, 1, 90, endpoint=False) + shift, 1.0)
        curves.append(_blob(t, [(2, 0.15 + 0.03 * k, 0.0), (3, 0.05, 0.5)]))
        labels.append({"tip": float(np.mod(-shift, 1.0))})  # where the angle 0 now sits
    m = elastic_mean(curves, closed=True, landmarks=labels, landmark_mode="hard", lam=1.0,
                     n_samples=60, jobs=1, tol=1e-4)
    assert m.closed and set(m.landmarks) == {"tip"}
    for warp, lab in zip(m.warps, labels, strict=True):
        back = float(warp.inverse()(lab["tip"]))
        assert abs(float(circle_residual(back, m.landmarks["tip"]))) < 1e-9
