"""Closed curves: seed, rotation and warp over the circle group (DESIGN §2–3, issue 4)."""

import numpy as np
import pytest
from curve_factory import smooth_random_curve
from reference.closed import exhaustive_from_kabsch

import morph_app as ma
from morph_app.core.closed.match import landmark_seed, seed_scores
from morph_app.core.energy import evaluate_energy
from morph_app.core.landmarks import circle_residual
from morph_app.core.rotation import kabsch
from morph_app.core.sampling import matching_grid, sample_for_matching

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")


def rot2(deg):
    a = np.radians(deg)
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def blob(s, coef=((1.0, 0.0, 0.0, 0.0), (0.25, 0.1, 0.05, 0.1), (0.0, 0.12, 0.08, 0.0))):
    """A smooth closed curve evaluated at parameters ``s`` (period 1), (len(s), 2)."""
    s = np.asarray(s, dtype=float)
    x = np.zeros_like(s)
    y = np.zeros_like(s)
    for k, (a, b, c, d) in enumerate(coef, start=1):
        w = 2 * np.pi * k * s
        x += a * np.cos(w) + b * np.sin(w)
        y += c * np.cos(w) + (a if k == 1 else d) * np.sin(w)
    return np.c_[x, y]


def angle(rot):
    return np.degrees(np.arctan2(rot[1, 0], rot[0, 0]))


def related_pair(rng, n):
    """A random smooth closed curve and a rolled, warped, rotated, perturbed copy."""

    a = smooth_random_curve(rng, n=n, d=2, modes=3, closed=True)
    noise = smooth_random_curve(rng, n=n, d=2, modes=3, closed=True)
    b = np.roll(a, int(rng.integers(n)), axis=0) @ rot2(rng.uniform(-90, 90)).T + 0.15 * noise
    return ma.Curve(a, closed=True), ma.Curve(b, closed=True)


# -- seed scores -----------------------------------------------------------------------------
def test_seed_scores_match_direct_cross_covariance(rng):
    q0 = rng.normal(size=(24, 3))
    q1 = rng.normal(size=(24, 3))
    sc = seed_scores(q0, q1, rotation=True)
    for m in (0, 5, 23):
        cross = np.roll(q1, -m, axis=0).T @ q0 / 24
        np.testing.assert_allclose(sc.cross[m], cross, atol=1e-12)
        rot = kabsch(cross)
        np.testing.assert_allclose(sc.rotation[m], rot, atol=1e-10)
        assert abs(sc.score[m] - np.trace(rot @ cross)) < 1e-12
        assert abs(np.linalg.det(sc.rotation[m]) - 1.0) < 1e-12


def test_kabsch_closed_form_in_the_plane_equals_the_svd_solution(rng):
    for cross in [rng.normal(size=(2, 2)) for _ in range(50)] + [np.diag([1.0, -1.0])]:
        u, _, vt = np.linalg.svd(cross)
        fix = np.diag([1.0, np.sign(np.linalg.det(vt.T @ u.T)) or 1.0])
        ref = vt.T @ fix @ u.T
        got = kabsch(cross)
        assert abs(np.linalg.det(got) - 1.0) < 1e-12
        assert np.trace(got @ cross) >= np.trace(ref @ cross) - 1e-12


def test_landmark_seed_single_and_wrapped_pairs():
    assert abs(landmark_seed([[0.2, 0.5]]) - 0.3) < 1e-12
    assert abs(landmark_seed([[0.9, 0.1]]) - 0.2) < 1e-12
    # two pairs, slope two on the link from (0.75 - 1, 0.5 - 1) to (0.25, 0.0)... (span 0.5 / 0.5)
    assert abs(landmark_seed([[0.25, 0.0], [0.75, 0.5]]) - 0.75) < 1e-12


# -- exact seed ------------------------------------------------------------------------------
def test_roll_by_13_of_100_is_found_exactly():
    pts = blob(np.arange(100) / 100)
    src = ma.Curve(pts, closed=True)
    tgt = ma.Curve(np.roll(pts, 13, axis=0) @ rot2(40).T * 3.0 + [5.0, -2.0], closed=True)
    res = ma.match(src, tgt, n_samples=100)
    assert res.closed
    assert abs(res.warp(0.0) - 0.13) < 1e-12
    assert res.energy < 1e-14
    assert abs(angle(res.rotation) + 40.0) < 1e-8       # res.rotation is Oᵀ
    assert res.distance < 1e-8


def test_known_seed_rotation_and_warp_recovered():
    # c1(u) = s·O·c0(shift + γ(u)) + b  ⇒  φ(t) = γ⁻¹(t − shift mod 1), res.rotation ≈ Oᵀ
    n, shift, amp = 200, 0.3, 0.05

    def gamma(u):
        return u + amp * np.sin(2 * np.pi * u)

    u = np.arange(n) / n
    src = ma.Curve(blob(u), closed=True)
    tgt = ma.Curve(2.5 * blob(shift + gamma(u)) @ rot2(70).T + [1.0, 4.0], closed=True)
    res = ma.match(src, tgt, n_samples=n)
    t = np.linspace(0, 1, 401)
    fine = np.linspace(-0.5, 1.5, 40001)
    expected = np.interp(np.mod(t - shift, 1.0), gamma(fine), fine)   # γ⁻¹
    err = np.abs(circle_residual(res.warp(t), expected))
    assert err.max() < 0.01
    assert abs(res.warp(0.0) - expected[0]) < 0.01
    assert abs(angle(res.rotation) + 70.0) < 1.0
    assert res.energy < 1e-3


def test_three_dimensional_closed_curves_recover_rotation(rng):
    from scipy.spatial.transform import Rotation

    s = np.arange(60) / 60
    pts = np.c_[blob(s), 0.3 * np.sin(4 * np.pi * s)]
    rot = Rotation.from_rotvec([0.3, -0.5, 0.8]).as_matrix()
    tgt = ma.Curve(np.roll(pts, 7, axis=0) @ rot.T, closed=True)
    res = ma.match(ma.Curve(pts, closed=True), tgt, n_samples=60)
    assert abs(res.warp(0.0) - 7 / 60) < 1e-12
    np.testing.assert_allclose(res.rotation, rot.T, atol=1e-8)
    assert res.energy < 1e-16
    assert res.path(5).shape == (5, 60, 3)


@pytest.mark.parametrize("trial", range(6))
def test_fast_seed_search_equals_exhaustive(trial):
    rng = np.random.default_rng(100 + trial)
    n = 32 if trial % 2 else 40
    src, tgt = related_pair(rng, n)
    landmarks, lam = [], 0.0
    if trial >= 3:
        landmarks, lam = [[rng.uniform(), rng.uniform()]], 10.0
    res = ma.match(src, tgt, landmarks=landmarks, lam=lam, n_samples=n)
    ref = exhaustive_from_kabsch(src, tgt, n, landmarks, lam)
    assert res.energy <= ref + 1e-9 * max(ref, 1.0)


def test_reported_energy_is_the_evaluator_value(rng):
    src, tgt = related_pair(rng, 50)
    res = ma.match(src, tgt, landmarks=[[0.3, 0.6]], lam=5.0, n_samples=50)
    grid = matching_grid(50, True)
    term = ma.core.landmarks.LandmarkTerm(np.array([0.3]), np.array([0.6]), lam=5.0,
                                          circular=True)
    parts = evaluate_energy(sample_for_matching(src, grid), sample_for_matching(tgt, grid),
                            res.warp, rotation=res.rotation, landmarks=term)
    assert abs(parts.total - res.energy) < 1e-12
    assert abs(parts.landmark - res.landmark_energy) < 1e-12
    assert res.warp.closed and 0.0 <= res.warp.values[0] < 1.0
    assert abs(res.warp.values[-1] - res.warp.values[0] - 1.0) < 1e-12


# -- distance --------------------------------------------------------------------------------
def test_distance_zero_to_itself_and_invariant_to_similarity_and_seed(rng):
    n = 80
    src, tgt = related_pair(rng, n)
    assert ma.match(src, src, n_samples=n).distance < 1e-9
    moved = tgt.transformed(rot2(33) * 0.2, [3.0, 1.0])
    base = ma.match(src, tgt, n_samples=n).distance
    assert abs(ma.match(src, moved, n_samples=n).distance - base) < 1e-6 * base
    src_moved = src.transformed(rot2(-120) * 7.0, [-2.0, 0.5])
    assert abs(ma.match(src_moved, tgt, n_samples=n).distance - base) < 1e-6 * base
    # a different start point of either curve: the same shapes, so the same distance up to
    # the grid (the source's start is a DP node)
    rolled_t = ma.Curve(np.roll(tgt.points, 17, axis=0), closed=True)
    rolled_s = ma.Curve(np.roll(src.points, -9, axis=0), closed=True)
    assert abs(ma.match(src, rolled_t, n_samples=n).distance - base) < 1e-9 * base + 1e-12
    assert abs(ma.match(rolled_s, tgt, n_samples=n).distance - base) < 0.03 * base
    assert base ** 2 >= 0.98 * ma.match(src, tgt, n_samples=n).elastic_energy


# -- the path --------------------------------------------------------------------------------
def test_every_frame_closed_and_regular_at_the_seam(rng):
    n = 120
    src, tgt = related_pair(rng, n)
    res = ma.match(src, tgt, n_samples=n)
    frames = res.path(9)
    assert frames.shape == (9, n, 2)
    assert res.frame_params.shape == (n,)
    np.testing.assert_allclose(frames[0], src.sample(res.frame_params), atol=1e-9)
    np.testing.assert_allclose(frames[-1], tgt.sample(res.warp(res.frame_params)), atol=1e-9)
    shapes = res.geodesic.shapes(np.linspace(0, 1, 9))
    for k, frame in enumerate(frames):
        size = np.ptp(frame, axis=0).max()
        assert np.linalg.norm(shapes[k][-1] - shapes[k][0]) < 1e-9 * size   # closes
        seg = np.linalg.norm(np.diff(np.vstack([frame, frame[:1]]), axis=0), axis=1)
        seam = seg[-1]                      # from the last point back to the first
        near = 0.5 * (seg[-2] + seg[0])
        assert 0.5 < seam / near < 2.0      # no spike or gap at the seam
        assert seg.min() > 0.0


def test_closed_path_at_equals_path(rng):
    src, tgt = related_pair(rng, 50)
    res = ma.match(src, tgt, n_samples=50)
    np.testing.assert_allclose(res.path(6), res.path_at(np.linspace(0, 1, 6)), atol=1e-12)
    taus = np.array([0.0, 0.05, 0.5, 0.95, 1.0]) ** 2
    frames = res.path_at(taus)
    assert frames.shape == (5, 50, 2)
    np.testing.assert_allclose(frames[0], src.sample(res.frame_params), atol=1e-9)
    np.testing.assert_allclose(frames[-1], tgt.sample(res.warp(res.frame_params)), atol=1e-9)
    # a time between the straightened path's curves: interpolated and closed again
    mid = res.path_at([0.37])[0]
    shape = res.geodesic.shapes([0.37])[0]
    assert np.linalg.norm(shape[-1] - shape[0]) < 1e-9 * np.ptp(mid, axis=0).max()


# -- landmarks on the circle -----------------------------------------------------------------
def _distinct_pair():
    u = np.arange(90) / 90
    a = ma.Curve(blob(u), closed=True)
    b = ma.Curve(blob(u, ((1.0, 0.0, 0.0, 0.0), (0.0, 0.3, 0.2, 0.0), (0.15, 0.0, 0.0, 0.1))),
                 closed=True)
    return a, b


def test_soft_landmark_across_the_seam_is_honoured():
    a, b = _distinct_pair()
    free = ma.match(a, b, n_samples=90)
    assert abs(circle_residual(free.warp(0.95), 0.10)) > 0.03   # elastic alone goes elsewhere
    res = ma.match(a, b, landmarks=[(0.95, 0.10)], lam=1e4, n_samples=90)
    assert abs(circle_residual(res.warp(0.95), 0.10)) < 0.005
    assert res.landmark_energy < 1e4 * 0.005 ** 2


def test_hard_landmarks_across_the_seam_are_exact():
    a, b = _distinct_pair()
    pairs = [(0.95, 0.10), (0.4, 0.55)]
    res = ma.match(a, b, landmarks=pairs, landmark_mode="hard", n_samples=90)
    for s0, s1 in pairs:
        assert abs(circle_residual(res.warp(s0), s1)) < 1e-9
    # a hard pair at the source's start fixes the seed
    res0 = ma.match(a, b, landmarks=[(0.0, 0.37)], landmark_mode="hard", n_samples=90)
    assert abs(res0.warp(0.0) - 0.37) < 1e-9
    assert res0.path(3).shape == (3, 90, 2)


def test_reversal_tries_the_backwards_target():
    a, _ = _distinct_pair()
    back = a.reversed().transformed(rot2(25))
    plain = ma.match(a, back, n_samples=90)
    res = ma.match(a, back, n_samples=90, allow_reversal=True)
    assert res.reversed and not plain.reversed
    assert res.energy < 1e-14 < 0.05 < plain.energy
    # the warp refers to the reversed target: a.reversed() ∘ φ = a
    np.testing.assert_allclose(back.reversed().sample(res.warp(res.frame_params)) @ rot2(-25).T,
                               a.sample(res.frame_params), atol=1e-9)


def test_gradient_refines_the_dp_seed_freely(rng):
    src, tgt = related_pair(rng, 60)
    dp = ma.match(src, tgt, n_samples=60)
    both = ma.match(src, tgt, n_samples=60, method="dp+gradient", max_iter=50)
    assert both.energy <= dp.energy + 1e-12
    assert both.warp.closed and 0.0 <= both.warp.values[0] < 1.0


def test_gradient_alone_starts_from_the_scored_seed():
    pts = blob(np.arange(100) / 100)
    tgt = ma.Curve(np.roll(pts, 13, axis=0) @ rot2(-50).T, closed=True)
    res = ma.match(ma.Curve(pts, closed=True), tgt, n_samples=100, method="gradient",
                   max_iter=20)
    assert abs(circle_residual(res.warp(0.0), 0.13)) < 1e-6
    assert res.energy < 1e-10
    assert abs(angle(res.rotation) - 50.0) < 1e-4


@pytest.mark.parametrize("trial", range(6))
def test_fast_seed_search_equals_exhaustive_on_unrelated_shapes(trial):
    # far-apart shapes make the seed landscape rough: the coarse sweep must catch the basin
    rng = np.random.default_rng(500 + trial)
    n = 32 if trial % 2 else 40
    src = ma.Curve(smooth_random_curve(rng, n=n, closed=True), closed=True)
    tgt = ma.Curve(smooth_random_curve(rng, n=n, closed=True), closed=True)
    res = ma.match(src, tgt, n_samples=n)
    ref = exhaustive_from_kabsch(src, tgt, n)
    assert res.energy <= ref + 1e-9 * max(ref, 1.0)


def test_hard_landmarks_skip_infeasible_seeds_and_reversal():
    th = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    circle = ma.Curve(np.c_[np.cos(th), np.sin(th)], closed=True)
    blob = ma.Curve(np.c_[np.cos(th) * (1 + 0.3 * np.cos(3 * th)), np.sin(th)], closed=True)
    for pairs in ([(0.5, 0.0)], [(0.99, 0.01)], [(0.2, 0.1), (0.4, 0.3), (0.6, 0.5)]):
        res = ma.match(circle, blob, landmarks=pairs, landmark_mode="hard", n_samples=40)
        got = res.warp(np.array(pairs)[:, 0])
        assert np.max(np.abs(circle_residual(got, np.array(pairs)[:, 1]))) < 1e-9
        assert np.all(np.isin(np.round(np.array(pairs)[:, 0], 12),
                              np.round(res.frame_params, 12)))
    res = ma.match(circle, blob, landmarks=[(0.95, 0.05), (0.05, 0.15)], landmark_mode="hard",
                   allow_reversal=True, n_samples=40)
    assert not res.reversed
