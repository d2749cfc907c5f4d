"""Amplitude and phase: the warp's Fisher–Rao distance from the identity against its
definition, a reparametrized copy (amplitude ≈ 0, phase as computed by hand), and
distance matrices of either kind."""

import numpy as np
import pytest

import morph_app as ma
from morph_app import InputError, Warp
from morph_app.collections import distance_matrix
from morph_app.core.phase import phase_distance


def _quadrature(phi_prime, n=200_001):
    t = np.linspace(0, 1, n)
    return float(np.arccos(np.clip(np.trapezoid(np.sqrt(phi_prime(t)), t), -1, 1)))


def test_identity_shift_and_constant():
    assert phase_distance(Warp.identity()) == 0.0
    assert phase_distance(Warp([0, 1], [0.3, 1.3], closed=True)) == 0.0  # a seed shift
    assert phase_distance(Warp([0, 0.5, 1], [0.5, 0.5, 0.5])) == pytest.approx(np.pi / 2)


def test_piecewise_linear_against_quadrature():
    rng = np.random.default_rng(0)
    t = np.r_[0, np.sort(rng.uniform(size=8)), 1]
    v = np.r_[0, np.sort(rng.uniform(size=8)), 1]
    w = Warp(t, v)
    slopes = np.diff(v) / np.diff(t)

    def phi_prime(s):
        return slopes[np.clip(np.searchsorted(t, s, side="right") - 1, 0, len(slopes) - 1)]

    assert phase_distance(w) == pytest.approx(_quadrature(phi_prime), abs=2e-5)


def test_symmetric_under_inversion():
    w = Warp([0, 0.2, 0.7, 1], [0, 0.5, 0.6, 1])
    assert phase_distance(w.inverse()) == pytest.approx(phase_distance(w), rel=1e-12)


def test_reparametrized_copy_is_all_phase():
    t = np.linspace(0, 1, 200)

    def c(s):
        return np.c_[np.cos(3 * s), np.sin(2 * s) + s]

    source, copy = ma.Curve(c(t)), ma.Curve(c(t ** 1.5))  # copy(u) = c(u^1.5)
    res = ma.match(source, copy, n_samples=100)
    assert res.amplitude_distance == res.distance < 0.05
    # copy ∘ φ = c needs φ = t^(2/3): arccos ∫ √(2/3) t^(-1/6) dt = arccos(6/5 · √(2/3))
    want = np.arccos(1.2 * np.sqrt(2 / 3))
    assert res.phase_distance == pytest.approx(want, abs=0.01)
    same = ma.match(source, source, n_samples=100)
    assert same.amplitude_distance == pytest.approx(0.0, abs=1e-9)
    assert same.phase_distance == pytest.approx(0.0, abs=1e-9)


def test_a_seed_shift_costs_no_phase(make_curve):
    pts = make_curve(n=80, modes=3, closed=True)
    a = ma.Curve(pts, closed=True)
    b = ma.Curve(np.roll(pts, 20, axis=0), closed=True)
    res = ma.match(a, b, n_samples=80)
    assert res.phase_distance < 1e-6 and res.distance < 1e-6


def test_distance_matrix_of_either_kind(make_curve, tmp_path):
    curves = [make_curve(n=40, modes=3) for _ in range(3)]
    amp = distance_matrix(curves, n_samples=30, jobs=1, cache=tmp_path / "c.npz")
    phase = distance_matrix(curves, n_samples=30, jobs=1, kind="phase",
                            cache=tmp_path / "c.npz")  # the cache keeps the kinds apart
    for i in range(3):
        for j in range(i + 1, 3):
            res = ma.match(ma.Curve(curves[i]), ma.Curve(curves[j]), n_samples=30)
            assert amp[i, j] == pytest.approx(res.distance, rel=1e-12)
            assert phase[i, j] == pytest.approx(res.phase_distance, rel=1e-12)
    assert not np.allclose(amp, phase)
    np.testing.assert_array_equal(
        distance_matrix(curves, n_samples=30, jobs=1, cache=tmp_path / "c.npz"), amp)
    with pytest.raises(InputError, match="unknown distance kind"):
        distance_matrix(curves, n_samples=30, jobs=1, kind="timing")
