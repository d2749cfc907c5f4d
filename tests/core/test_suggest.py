"""Salient points and suggested landmark pairs (issue 20)."""

import numpy as np
import pytest

from morph_app.core.curve import Curve
from morph_app.core.errors import InputError
from morph_app.core.landmarks import crossing_pairs
from morph_app.core.salient import (
    CORNER_TURNING,
    salient_points,
    scale_space_curvature,
)
from morph_app.core.suggest import MATCH_RADIUS, suggest_landmarks
from morph_app.examples import example_path
from morph_app.io import load_project

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

# an irregular, non-convex polygon: no symmetry the match could trade one corner for another
POLYGON = np.array([[0, 0], [2, 0], [2.2, 0.8], [1.2, 0.9], [1.0, 2.0], [0.3, 1.6],
                    [0.4, 0.8], [-0.3, 0.5]], dtype=float)
STRETCH = np.diag([1.35, 0.8])  # not a similarity


def circ(x):
    return (np.asarray(x) + 0.5) % 1.0 - 0.5


def worst_miss(found, expected):
    """Largest circle distance from an expected parameter to the nearest found one."""
    d = np.abs(circ(np.asarray(found)[None, :] - np.asarray(expected, dtype=float)[:, None]))
    return float(d.min(axis=1).max())


def gamma_closed(s):
    return np.asarray(s, dtype=float) + 0.03 * np.sin(2 * np.pi * np.asarray(s, dtype=float))


def gamma_open(s):
    s = np.asarray(s, dtype=float)
    return s + 0.12 * np.sin(np.pi * s) ** 2 * np.cos(np.pi * s)


def warped_stretched_polygon(rng=None, noise=0.0, n=300):
    """Source polygon (arc-length parameter) and target(γ(s)) = A·source(s) (+ noise)."""
    src = Curve(POLYGON, closed=True).resampled(n)
    s = np.arange(20 * n) / (20 * n)
    u = np.arange(n) / n
    s_of_u = np.interp(u, gamma_closed(s), s, period=1.0)
    pts = src.sample(s_of_u) @ STRETCH.T
    if noise:
        pts = pts + noise * rng.normal(size=pts.shape)
    return src, Curve(pts, closed=True)


def wave_pair(n=240):
    """An open wave and target(γ(s)) = A·source(s): its extrema are mirror-symmetric, so
    the axis-aligned stretch keeps them extrema."""
    s = np.linspace(0.0, 1.0, n)
    src = np.c_[s, 0.3 * np.sin(3 * np.pi * s)]
    s_of_u = np.interp(np.linspace(0.0, 1.0, n), gamma_open(s), s)
    tgt = np.c_[s_of_u, 0.3 * np.sin(3 * np.pi * s_of_u)] @ STRETCH.T
    return Curve(src), Curve(tgt)


# -- salient points ------------------------------------------------------------------------
def test_square_has_four_corners_at_its_vertices():
    pts = salient_points(Curve([[0, 0], [1, 0], [1, 1], [0, 1]], closed=True))
    assert len(pts) == 4 and all(p.corner for p in pts)
    assert worst_miss([p.s for p in pts], [0, 0.25, 0.5, 0.75]) < 0.005
    # each corner turns the tangent a quarter turn, to the left (counter-clockwise)
    for p in pts:
        assert p.turning == pytest.approx(np.pi / 2, abs=0.05)
        assert p.sign == 1


def test_ellipse_extrema_are_its_vertices_and_noise_moves_none_of_them(rng):
    th = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    clean = np.c_[2.0 * np.cos(th), np.sin(th)]
    noisy = clean + 0.003 * rng.normal(size=clean.shape)
    for pts in (clean, noisy):
        sal = salient_points(Curve(pts, closed=True))
        # the ends of the major axis are sharp enough to count; the flat sides are not
        found = np.array([p.s for p in sal])
        assert len(found) == 2, found
        # a broad peak: noise may shift it a little, never by a fiftieth of the curve
        assert worst_miss(found, [0.0, 0.5]) < 0.02
        assert not any(p.corner for p in sal)


def test_noise_creates_no_features_on_a_circle(rng):
    th = np.linspace(0, 2 * np.pi, 500, endpoint=False)
    pts = np.c_[np.cos(th), np.sin(th)] * (1 + 0.002 * rng.normal(size=(500, 1)))
    assert salient_points(Curve(pts, closed=True)) == []
    # at a scale far below the noise's, the noise is what one sees
    assert len(salient_points(Curve(pts, closed=True), scale=0.0005)) > 10


def test_scale_space_curvature_of_a_circle_is_two_pi():
    th = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    ssc = scale_space_curvature(Curve(np.c_[np.cos(th), np.sin(th)], closed=True))
    # unit length: radius 1 / (2π), curvature 2π (smoothing a circle shrinks it a little)
    assert np.allclose(ssc.curvature, 2 * np.pi, rtol=0.01)


def test_open_curve_ends_are_not_features_and_3d_curves_work():
    x = np.linspace(0, 1, 200)
    v = Curve(np.c_[x, np.abs(x - 0.5)])  # a V: one corner in the middle
    sal = salient_points(v)
    assert len(sal) == 1 and sal[0].corner and sal[0].s == pytest.approx(0.5, abs=0.005)
    helix_kink = Curve(np.c_[x, np.abs(x - 0.5), 0.1 * np.sin(x)])
    sal3 = salient_points(helix_kink)
    assert len(sal3) == 1 and sal3[0].sign == 0 and sal3[0].turning > CORNER_TURNING


@pytest.mark.parametrize("kwargs, words", [({"scale": 0.5}, "scale"),
                                           ({"scale": -1}, "scale"),
                                           ({"max_points": 0}, "max_points")])
def test_salient_bad_settings(kwargs, words):
    with pytest.raises(InputError, match=words):
        salient_points(Curve([[0, 0], [1, 0], [1, 1]]), **kwargs)


# -- suggestions ---------------------------------------------------------------------------
@pytest.mark.parametrize("noise", [0.0, 0.004])
def test_suggestions_on_a_warped_stretched_polygon_follow_the_true_warp(rng, noise):
    source, target = warped_stretched_polygon(rng, noise)
    out = suggest_landmarks(source, target, k=4, n_samples=150)
    assert len(out) == 4
    conf = [s.confidence for s in out]
    assert conf == sorted(conf, reverse=True) and 0.0 < conf[-1] <= conf[0] <= 1.0
    s0 = np.array([s.s0 for s in out])
    s1 = np.array([s.s1 for s in out])
    assert np.max(np.abs(circ(s1 - gamma_closed(s0)))) < 0.02
    # not an arc-length pairing: that would miss the true correspondence here
    assert np.max(np.abs(circ(s1 - s0))) > 0.02
    assert all(s.corner for s in out)
    assert not crossing_pairs(np.c_[s0, s1], closed=True)


def test_suggestions_on_a_warped_stretched_open_wave_are_its_extrema():
    source, target = wave_pair()
    out = suggest_landmarks(source, target, k=3, n_samples=120)
    assert len(out) == 3
    s0 = np.array([s.s0 for s in out])
    assert np.max(np.abs(np.sort(s0) - [1 / 6, 1 / 2, 5 / 6])) < 0.01
    assert np.max(np.abs(np.array([s.s1 for s in out]) - gamma_open(s0))) < 0.02


def test_existing_pairs_are_not_suggested_again_nor_crossed(rng):
    source, target = warped_stretched_polygon(rng)
    first = suggest_landmarks(source, target, k=8, n_samples=150)
    taken = [first[0].as_pair(), first[1].as_pair()]
    again = suggest_landmarks(source, target, k=8, existing=taken, n_samples=150)
    assert again
    arc0 = source.arclength_map()
    for s in again:
        assert np.min(np.abs(circ(arc0(s.s0) - arc0(np.array(taken)[:, 0])))) >= MATCH_RADIUS
    everything = np.vstack([taken, [s.as_pair() for s in again]])
    assert not crossing_pairs(everything, closed=True)
    assert np.max(np.abs(circ([s.s1 - gamma_closed(s.s0) for s in again]))) < 0.02


def test_hands_suggestions_include_the_papers_right_fingertips():
    project = load_project(example_path("hands-fingertips"))
    out = suggest_landmarks(project.source, project.target, k=5,
                            options=_options(project.settings))
    pairs = np.array([s.as_pair() for s in out])
    for s0, s1 in project.landmarks:  # index and ring fingertips (Fig. 4)
        d = np.abs(circ(pairs[:, 0] - s0)) + np.abs(circ(pairs[:, 1] - s1))
        assert d.min() < 0.02


def _options(settings):
    from morph_app.core.options import SolveOptions

    return SolveOptions.from_mapping(settings)


@pytest.mark.parametrize("kwargs, words", [({"k": 0}, "k"), ({"k": 2.5}, "k"),
                                           ({"lam": -1}, "lam"), ({"nsamples": 3}, "nsamples"),
                                           ({"existing": [(0.2, 2.0)]}, "outside")])
def test_suggest_bad_input_fails_before_work(kwargs, words):
    source, target = wave_pair(60)
    with pytest.raises(InputError, match=words):
        suggest_landmarks(source, target, **kwargs)
