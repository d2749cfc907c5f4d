"""Hard landmarks make every method a DP solve, and the result says which ran."""

import numpy as np
import pytest

import morph_app as ma


@pytest.mark.parametrize("method", ["dp", "gradient", "dp+gradient"])
def test_hard_landmarks_report_the_dp_solve_that_ran(method):
    x = np.linspace(0, 1, 60)
    a = ma.Curve(np.c_[x, 0.3 * np.sin(3 * np.pi * x)])
    b = ma.Curve(np.c_[x, 0.3 * np.sin(3 * np.pi * x ** 1.3)])
    hard = ma.match(a, b, landmarks=[(0.5, 0.6)], landmark_mode="hard", method=method,
                    n_samples=60)
    dp = ma.match(a, b, landmarks=[(0.5, 0.6)], landmark_mode="hard", n_samples=60)
    assert hard.method == "dp"
    assert hard.energy == dp.energy
    assert float(hard.warp(0.5)) == pytest.approx(0.6, abs=1e-12)
    # soft landmarks keep the method asked for
    soft = ma.match(a, b, landmarks=[(0.5, 0.6)], lam=1.0, method=method, n_samples=60)
    assert soft.method == method
