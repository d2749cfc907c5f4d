"""Tangent PCA at the mean: orthonormal modes, variances of the scores, ±2σ shapes."""

import numpy as np
import pytest

from morph_app import InputError
from morph_app.collections import elastic_mean, shape_modes
from morph_app.collections.shape_space import Grid, inner


@pytest.fixture(scope="module")
def family():
    """Ellipses whose aspect ratio varies (one mode) plus a little of a second bump."""
    rng = np.random.default_rng(7)
    th = np.linspace(0, 2 * np.pi, 80, endpoint=False)
    curves = []
    for _ in range(7):
        aspect = rng.uniform(0.4, 0.9)
        r = 1.0 + 0.02 * rng.normal() * np.cos(3 * th)
        curves.append(np.c_[r * np.cos(th), aspect * r * np.sin(th)])
    return curves


@pytest.fixture(scope="module")
def mean(family):
    return elastic_mean(family, closed=True, n_samples=50, jobs=1, tol=1e-4)


def test_modes_are_orthonormal_and_ordered(family, mean):
    modes = shape_modes(family, mean=mean, k=3)
    grid = Grid(params=mean.grid, closed=True)
    gram = np.array([[inner(a, b, grid) for b in modes.components] for a in modes.components])
    np.testing.assert_allclose(gram, np.eye(3), atol=1e-10)
    assert np.all(np.diff(modes.variances) <= 0)
    # the variance of each mode is the variance of the curves' scores on it
    np.testing.assert_allclose(modes.scores.var(axis=0, ddof=1), modes.variances, rtol=1e-10)
    # every direction is tangent at the mean (to the sphere and to the closed curves)
    for e in modes.components:
        assert abs(inner(e, mean.srv, grid)) < 1e-8


def test_one_dominant_mode_for_a_one_parameter_family(family, mean):
    modes = shape_modes(family, mean=mean, k=2)
    assert modes.explained[0] > 0.9
    # along it the aspect ratio changes monotonically, and ±2σ sit on either side
    def aspect(c):
        p = c.points - c.points.mean(axis=0)
        ev = np.linalg.eigvalsh(p.T @ p)
        return float(np.sqrt(ev[0] / ev[1]))

    ratios = [aspect(c) for c in modes.shapes[0]]
    assert np.all(np.diff(ratios) > 0) or np.all(np.diff(ratios) < 0)
    assert modes.shapes[0][2].points == pytest.approx(mean.mean.points, abs=1e-9)
    assert all(c.closed for row in modes.shapes for c in row)
    np.testing.assert_allclose(modes.along(0, 2.0).points, modes.shapes[0][4].points)


def test_scores_reconstruct_the_tangent_vectors(family, mean):
    n = len(family)
    modes = shape_modes(mean=mean, k=n - 1)
    v = mean.shooting - mean.shooting.mean(axis=0)
    rebuilt = np.einsum("nk,kmd->nmd", modes.scores, modes.components)
    np.testing.assert_allclose(rebuilt, v, atol=1e-10)


def test_bad_requests(family, mean):
    with pytest.raises(InputError, match="k must be between 1 and 6"):
        shape_modes(mean=mean, k=7)
    with pytest.raises(InputError, match="ElasticMean"):
        shape_modes(family, mean="mean")
    with pytest.raises(InputError, match="drop"):
        shape_modes(family, mean=mean, n_samples=40)
    with pytest.raises(InputError, match="curves or a mean"):
        shape_modes()


def test_other_curves_are_aligned_to_the_given_mean(family, mean):
    from morph_app.collections.modes import _shooting

    # a part of the collection is aligned afresh: the same tangent vectors as the mean's own
    part = _shooting(family[:4], mean, jobs=1, client=None, cancel=None)
    np.testing.assert_allclose(part, mean.shooting[:4], atol=1e-12)
    modes = shape_modes(family[:4], mean=mean, k=2, jobs=1)
    assert modes.scores.shape == (4, 2)
    # the scores are those four tangent vectors, centred, projected on the modes
    grid = Grid(params=mean.grid, closed=True)
    v = part - part.mean(axis=0)
    want = np.array([[inner(x, e, grid) for e in modes.components] for x in v])
    np.testing.assert_allclose(modes.scores, want, atol=1e-10)
