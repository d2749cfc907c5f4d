"""Closed-curve projection (Theorem 2) and path-straightened geodesics."""

import numpy as np
import pytest

import morph_app as ma
from morph_app.core.closed.geodesic import (
    ClosedGeodesic,
    closure_residual,
    path_energy,
    path_straighten,
    project_closed,
    straight_line_path,
    tangent_project,
)
from morph_app.core.geodesic import normalized_shape
from morph_app.core.srv import srv_inverse, srv_transform


def closed_srv(rng, n=120, d=2, modes=4):
    from curve_factory import smooth_random_curve

    pts = smooth_random_curve(rng, n=n, d=d, modes=modes, closed=True)
    pts = np.vstack([pts, pts[:1]])
    grid = np.arange(n + 1) / n
    return srv_transform(normalized_shape(pts), grid), grid


def normal_basis(q):
    """Plain eq. (11): U_i(q) = (q_i q + |q|² e_i) / |q|, (d, M, d)."""
    r = np.linalg.norm(q, axis=1)
    d = q.shape[1]
    return np.stack([(q[:, i:i + 1] * q + (r ** 2)[:, None] * np.eye(d)[i]) / r[:, None]
                     for i in range(d)])


def l2(a, b, grid):
    return float(np.sum(np.sum(a * b, axis=-1) * np.diff(grid)))


@pytest.mark.parametrize("d", [2, 3])
def test_projection_closes_a_perturbed_curve(rng, d):
    q, grid = closed_srv(rng, d=d)
    assert np.abs(closure_residual(q, grid)).max() < 1e-12
    bent = q + 0.2 * rng.normal(size=q.shape) * np.linspace(0, 1, len(q))[:, None]
    assert np.abs(closure_residual(bent, grid)).max() > 1e-3
    res = project_closed(bent, grid)
    assert res.converged
    assert np.abs(closure_residual(res.q, grid)).max() < 1e-11
    # the polyline rebuilt from the projected SRV comes back to its start
    pts = srv_inverse(res.q, grid)
    assert np.linalg.norm(pts[-1] - pts[0]) < 1e-11
    # the move is along the normal basis of Theorem 2 and modest
    basis = normal_basis(bent)
    gram = np.array([[l2(a, b, grid) for b in basis] for a in basis])
    coef = np.linalg.solve(gram, [l2(a, res.q - bent, grid) for a in basis])
    along = np.tensordot(coef, basis, axes=1)
    assert np.sqrt(l2(res.q - bent, res.q - bent, grid)) < 0.5
    # Newton steps at successive points, so only approximately one normal step
    rel = np.sqrt(l2(res.q - bent - along, res.q - bent - along, grid)
                  / l2(res.q - bent, res.q - bent, grid))
    assert rel < 0.2


def test_projection_leaves_closed_curves_alone(rng):
    q, grid = closed_srv(rng)
    res = project_closed(q, grid)
    np.testing.assert_allclose(res.q, q, atol=1e-14)
    assert res.iterations == 0


@pytest.mark.parametrize("d", [2, 3])
def test_tangent_projection_matches_plain_reference(rng, d):
    q, grid = closed_srv(rng, d=d)
    v = rng.normal(size=q.shape)
    got = tangent_project(q, v, grid)
    basis = normal_basis(q)
    gram = np.array([[l2(a, b, grid) for b in basis] for a in basis])
    # J = ∫ |q|² I + 3 q qᵀ (Theorem 2's basis), with ∫ |q|² = 1 for a unit-length curve
    second = (q * np.diff(grid)[:, None]).T @ q
    np.testing.assert_allclose(gram, np.eye(d) + 3 * second, atol=1e-12)
    coef = np.linalg.solve(gram, [l2(u, v, grid) for u in basis])
    expected = v - np.tensordot(coef, basis, axes=1)
    np.testing.assert_allclose(got, expected, atol=1e-12)
    assert max(abs(l2(u, got, grid)) for u in basis) < 1e-12


@pytest.mark.parametrize("d", [2, 3])
def test_path_straightening_beats_the_projected_line(rng, d):
    q0, grid = closed_srv(rng, d=d)
    q1, _ = closed_srv(rng, d=d)
    line = straight_line_path(q0, q1, grid, n_steps=12)
    path = path_straighten(q0, q1, grid, n_steps=12)
    assert path.converged
    assert path.energy <= path_energy(line, grid) + 1e-15
    assert path.history[0] == pytest.approx(path_energy(line, grid))
    assert np.all(np.diff(path.history) <= 0)
    np.testing.assert_array_equal(path.q[0], q0)
    np.testing.assert_array_equal(path.q[-1], q1)
    for q in path.q:
        assert np.abs(closure_residual(q, grid)).max() < 1e-10
    # a geodesic runs at constant speed (2E = (Σ step chords)²); it stays on the unit-length
    # curves, so its length (the steps' angles) is at least the great-circle angle of the ends
    steps = [np.sqrt(l2(b - a, b - a, grid))
             for a, b in zip(path.q[:-1], path.q[1:], strict=True)]
    assert 2 * path.energy == pytest.approx(sum(steps) ** 2, rel=1e-3)
    assert path.length == pytest.approx(sum(2 * np.arcsin(np.array(steps) / 2)), rel=1e-12)
    for q in path.q:
        assert l2(q, q, grid) == pytest.approx(1.0, abs=1e-12)
    chord = np.sqrt(l2(q1 - q0, q1 - q0, grid))
    assert path.length >= 2 * np.arcsin(chord / 2) - 1e-12


def test_path_between_equal_shapes_is_constant(rng):
    q0, grid = closed_srv(rng)
    path = path_straighten(q0, q0, grid, n_steps=6)
    assert path.length < 1e-12
    assert np.abs(path.q - q0).max() < 1e-12


def test_closed_geodesic_frames_start_and_end_on_the_inputs(rng):
    from curve_factory import smooth_random_curve

    a = ma.Curve(smooth_random_curve(rng, n=80, closed=True), closed=True)
    b = ma.Curve(5.0 * smooth_random_curve(rng, n=80, closed=True) + 3.0, closed=True)
    warp = ma.Warp([0.0, 0.5, 1.0], [0.2, 0.6, 1.2], closed=True)
    ang = np.radians(30)
    rot = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
    params = np.arange(60) / 60
    geo = ClosedGeodesic(a, b, warp, rot, params, n_steps=8)
    frames = geo.frames(7)
    np.testing.assert_allclose(frames[0], a.sample(params), atol=1e-9)
    np.testing.assert_allclose(frames[-1], b.sample(warp(params)), atol=1e-9)
    lengths = [ma.Curve(f, closed=True).length() for f in frames]
    # size is interpolated linearly between the inputs' lengths
    np.testing.assert_allclose(lengths, np.linspace(lengths[0], lengths[-1], 7), rtol=1e-9)
    with pytest.raises(ma.InputError):
        geo.frames(1)
