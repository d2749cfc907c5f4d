"""The default open match (``method="auto"``): never worse than the plain DP, and at least
as good as the best of fdasrsf's DP, DP2 and RBFGS on smooth pairs (issue 27).

Every warp is scored twice: by the exact evaluator (``core/energy.py``) and by an
independent midpoint quadrature of the functional on 20 000 points.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import morph_app as ma
from morph_app.core.curve import Curve
from morph_app.core.energy import evaluate_energy
from morph_app.core.sampling import matching_grid, sample_for_matching
from morph_app.core.synthetic import random_smooth_function
from morph_app.core.warp import Warp

N = 200


def _pair(rng, family):
    """The pairs of benchmarks/bench_gradient.py: similar (a smooth curve against a deformed,
    reparametrised copy) or distinct (two random smooth curves)."""
    u = np.linspace(0.0, 1.0, N)
    f, g = random_smooth_function(rng), random_smooth_function(rng)
    if family == "distinct":
        return f(u), g(u)
    amp = 0.25 * rng.uniform(-1.0, 1.0)
    fine = np.linspace(0.0, 1.0, 8001)
    back = np.interp(u, fine + amp * np.sin(np.pi * fine) * (1.0 - fine), fine)
    return f(u), f(back) + 0.2 * g(back)


def _pairs():
    out = []
    for family in ("similar", "distinct"):
        rng = np.random.default_rng(1000 + N)
        out += [(family, k, *_pair(rng, family)) for k in range(3)]
    return out


PAIRS = _pairs()


def _sampled(a, b):
    grid = matching_grid(N, False)
    return sample_for_matching(Curve(a), grid), sample_for_matching(Curve(b), grid)


def _quadrature(src, tgt, warp, m=20_000):
    """∫|q0 − √φ' q1∘φ|² by the midpoint rule on ``m`` points, φ' by central differences."""
    t = (np.arange(m) + 0.5) / m
    h = 0.25 / m
    lo, hi = np.maximum(t - h, 0.0), np.minimum(t + h, 1.0)
    slope = (warp(hi) - warp(lo)) / (hi - lo)
    i0 = np.clip(np.searchsorted(src.params, t, side="right") - 1, 0, len(src.q) - 1)
    i1 = np.clip(np.searchsorted(tgt.params, warp(t), side="right") - 1, 0, len(tgt.q) - 1)
    diff = src.q[i0] - np.sqrt(np.maximum(slope, 0.0))[:, None] * tgt.q[i1]
    return float(np.mean(np.sum(diff ** 2, axis=1)))


def _fdasrsf_warps(a, b, src, tgt):
    cf = pytest.importorskip("fdasrsf.curve_functions")
    dp2 = pytest.importorskip("optimum_reparamN2")
    out = {}
    q1 = cf.curve_to_q(np.ascontiguousarray(a.T))[0]
    q2 = cf.curve_to_q(np.ascontiguousarray(b.T))[0]
    for method in ("DP", "RBFGS"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # RBFGS divides by zero steps
            out[method] = cf.optimum_reparam_curve(q1, q2, 0.0, method)
    # DP2 on our own piecewise-constant SRVs (the last segment repeated), our grid
    s1 = np.ascontiguousarray(np.vstack([src.q, src.q[-1:]]).T)
    s2 = np.ascontiguousarray(np.vstack([tgt.q, tgt.q[-1:]]).T)
    out["DP2"] = dp2.coptimum_reparam_curve(s1, src.params.copy(), s2, 0.0, 7, 0)
    warps = {}
    for name, gam in out.items():
        gam = np.maximum.accumulate(np.clip(np.asarray(gam, dtype=float), 0.0, 1.0))
        gam = (gam - gam[0]) / (gam[-1] - gam[0])
        warps[name] = Warp(np.linspace(0.0, 1.0, len(gam)), gam)
    return warps


@pytest.mark.parametrize("family, k, a, b", PAIRS, ids=[f"{p[0]}-{p[1]}" for p in PAIRS])
def test_default_match_is_at_least_fdasrsfs_best(family, k, a, b):
    src, tgt = _sampled(a, b)
    res = ma.match(a, b, n_samples=N)
    assert res.method == "auto"
    ours = evaluate_energy(src, tgt, res.warp).total
    assert ours == pytest.approx(res.energy, rel=1e-9)
    peers = {name: evaluate_energy(src, tgt, w).total
             for name, w in _fdasrsf_warps(a, b, src, tgt).items()}
    best = min(peers, key=peers.get)
    assert ours <= peers[best] * (1 + 1e-9), (peers, ours)
    # the independent quadrature ranks them alike (to its own accuracy, about 2e-3)
    quad_ours = _quadrature(src, tgt, res.warp)
    quad_best = _quadrature(src, tgt, _fdasrsf_warps(a, b, src, tgt)[best])
    assert quad_ours == pytest.approx(ours, rel=2e-3)
    assert quad_ours <= quad_best * (1 + 2e-3)


@pytest.mark.parametrize("family, k, a, b", PAIRS, ids=[f"{p[0]}-{p[1]}" for p in PAIRS])
def test_default_is_never_worse_than_the_plain_dp(family, k, a, b):
    auto = ma.match(a, b, n_samples=N)
    dp = ma.match(a, b, n_samples=N, method="dp")
    assert dp.method == "dp" and dp.iterations == 0
    assert auto.energy <= dp.energy * (1 + 1e-12)


def test_default_polish_keeps_soft_landmarks_in_the_functional():
    a, b = PAIRS[0][2], PAIRS[0][3]
    lm = [(0.3, 0.4), (0.7, 0.65)]
    auto = ma.match(a, b, landmarks=lm, lam=5.0, n_samples=N)
    dp = ma.match(a, b, landmarks=lm, lam=5.0, n_samples=N, method="dp")
    assert auto.energy <= dp.energy * (1 + 1e-12)
    assert auto.landmark_energy > 0.0
    src, tgt = _sampled(a, b)
    assert auto.elastic_energy == pytest.approx(evaluate_energy(src, tgt, auto.warp).elastic,
                                                rel=1e-9)


def test_closed_curves_and_hard_landmarks_run_the_plain_dp():
    th = np.linspace(0.0, 2 * np.pi, 50, endpoint=False)
    c = ma.Curve(np.c_[np.cos(th), np.sin(th)], closed=True)
    d = ma.Curve(np.c_[np.cos(th), 0.6 * np.sin(th)], closed=True)
    assert ma.match(c, d, n_samples=40).method == "dp"
    a, b = PAIRS[0][2], PAIRS[0][3]
    assert ma.match(a, b, landmarks=[(0.5, 0.5)], landmark_mode="hard",
                    n_samples=60).method == "dp"
