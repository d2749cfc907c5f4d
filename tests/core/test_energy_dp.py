"""The exact evaluator and the numba DP against plain references."""


import numpy as np
import pytest
from reference.dp import all_paths, reference_dp

import morph_app as ma
from morph_app.core.dp.solve import solve_dp, step_set
from morph_app.core.energy import evaluate_energy
from morph_app.core.landmarks import LandmarkKind, LandmarkTerm
from morph_app.core.sampling import matching_grid, sample_for_matching


def _prepared(pts0, pts1, n):
    g = matching_grid(n, False)
    return (sample_for_matching(ma.Curve(pts0), g), sample_for_matching(ma.Curve(pts1), g))


def _dense_energy(src, tgt, warp, rot=None, m=400_000):
    """Midpoint-rule quadrature of ∫|q0 − √φ' O q1∘φ|² on a very fine grid."""
    t = (np.arange(m) + 0.5) / m
    h = 1e-7
    slope = (warp(np.minimum(t + h, 1)) - warp(np.maximum(t - h, 0))) / (
        np.minimum(t + h, 1) - np.maximum(t - h, 0))
    i0 = np.clip(np.searchsorted(src.params, t, side="right") - 1, 0, len(src.q) - 1)
    i1 = np.clip(np.searchsorted(tgt.params, warp(t), side="right") - 1, 0, len(tgt.q) - 1)
    q1 = tgt.q[i1] if rot is None else tgt.q[i1] @ rot.T
    diff = src.q[i0] - np.sqrt(np.maximum(slope, 0))[:, None] * q1
    return np.mean(np.sum(diff**2, axis=1))


def test_evaluator_matches_dense_quadrature(make_curve, rng):
    src, tgt = _prepared(make_curve(n=40), make_curve(n=55), 23)
    t = np.linspace(0, 1, 8)
    v = np.concatenate([[0], np.cumsum(rng.uniform(0.2, 1.0, 7))])
    warp = ma.Warp(t, v / v[-1])
    exact = evaluate_energy(src, tgt, warp).elastic
    assert exact == pytest.approx(_dense_energy(src, tgt, warp), rel=2e-4)


def test_evaluator_identity_of_same_curve_is_zero(make_curve):
    pts = make_curve(n=60)
    src, tgt = _prepared(pts, pts, 60)
    assert evaluate_energy(src, tgt, ma.Warp.identity()).elastic == pytest.approx(0, abs=1e-14)


def test_landmark_part(make_curve):
    src, tgt = _prepared(make_curve(n=30), make_curve(n=30), 30)
    warp = ma.Warp([0, 0.5, 1], [0, 0.3, 1])
    term = LandmarkTerm(s0=np.array([0.25, 0.5]), s1=np.array([0.2, 0.5]), lam=3.0)
    parts = evaluate_energy(src, tgt, warp, landmarks=term)
    assert parts.landmark == pytest.approx(3.0 * ((0.15 - 0.2) ** 2 + (0.3 - 0.5) ** 2))
    circ = LandmarkTerm(s0=np.array([0.5]), s1=np.array([0.95]), lam=1.0, circular=True)
    w = ma.Warp([0, 1], [0.55, 1.55], closed=True)  # φ(0.5) = 1.05 ≡ 0.05
    from morph_app.core.energy import landmark_energy

    assert landmark_energy(src, tgt, w, circ) == pytest.approx(0.1**2)


@pytest.mark.parametrize("use_landmarks", [False, True])
def test_kernel_matchesreference_dp(make_curve, use_landmarks):
    src, tgt = _prepared(make_curve(n=40), make_curve(n=40), 14)
    term = (LandmarkTerm(s0=np.array([0.3, 0.71]), s1=np.array([0.55, 0.8]), lam=5.0)
            if use_landmarks else None)
    cost, t_ref, u_ref = reference_dp(src, tgt, 4, term)
    res = solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=4, landmarks=term)
    assert res.cost == pytest.approx(cost, rel=1e-10, abs=1e-12)
    np.testing.assert_allclose(res.t, t_ref)
    np.testing.assert_allclose(res.u, u_ref)
    # and the DP's cost is the evaluator's energy of its warp
    parts = evaluate_energy(src, tgt, ma.Warp(res.t, res.u), landmarks=term)
    assert parts.total == pytest.approx(res.cost, rel=1e-10)


def test_dp_equals_brute_force_optimum(make_curve):
    src, tgt = _prepared(make_curve(n=30, modes=3), make_curve(n=30, modes=3), 8)
    steps = [tuple(s) for s in step_set(3)]
    term = LandmarkTerm(s0=np.array([0.5]), s1=np.array([0.35]), lam=2.0)
    best = min(
        evaluate_energy(src, tgt, ma.Warp(src.params[[p[0] for p in path]],
                                           tgt.params[[p[1] for p in path]]),
                        landmarks=term).total
        for path in all_paths(8, 8, steps))
    res = solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=3, landmarks=term)
    assert res.cost == pytest.approx(best, rel=1e-10)


def test_point_landmark_term_is_reported_exactly(make_curve):
    src, tgt = _prepared(make_curve(n=50), make_curve(n=50), 40)
    term = LandmarkTerm(s0=np.array([0.4]), s1=np.array([0.6]), lam=50.0,
                        kind=LandmarkKind.POINT, symmetric=True)
    res = solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=5, landmarks=term,
                   p0=src.points, p1=tgt.points)
    parts = evaluate_energy(src, tgt, ma.Warp(res.t, res.u), landmarks=term)
    assert parts.total == pytest.approx(res.cost, rel=1e-9)
    free = solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=5)
    free_parts = evaluate_energy(src, tgt, ma.Warp(free.t, free.u), landmarks=term)
    assert parts.landmark < free_parts.landmark


def test_hard_landmarks_force_nodes(make_curve):
    pts0, pts1 = make_curve(n=50), make_curve(n=50)
    res = ma.match(pts0, pts1, landmarks=[(0.33, 0.61), (0.7, 0.77)], landmark_mode="hard",
                   n_samples=60)
    np.testing.assert_allclose(res.warp([0.33, 0.7]), [0.61, 0.77], atol=1e-12)
    assert res.landmark_energy == pytest.approx(0.0, abs=1e-20)


def test_hard_crossing_pairs_are_an_input_error(make_curve):
    with pytest.raises(ma.InputError, match="pairs 1 and 2"):
        ma.match(make_curve(n=30), make_curve(n=30), landmarks=[(0.2, 0.6), (0.5, 0.3)],
                 landmark_mode="hard")


def test_banded_dp_equals_full_or_falls_back(make_curve):
    src, tgt = _prepared(make_curve(n=80), make_curve(n=80), 120)
    full = solve_dp(src.params, tgt.params, src.q, tgt.q)
    near = solve_dp(src.params, tgt.params, src.q, tgt.q, guide=(full.t, full.u), band=4)
    assert near.cost == pytest.approx(full.cost, rel=1e-12)
    np.testing.assert_allclose(near.u, full.u)
    # a guide far from the optimum binds the band: the full grid is solved instead
    wrong = (np.array([0.0, 0.5, 1.0]), np.array([0.0, 0.05, 1.0]))
    far = solve_dp(src.params, tgt.params, src.q, tgt.q, guide=wrong, band=2)
    assert far.cost == pytest.approx(full.cost, rel=1e-12)
