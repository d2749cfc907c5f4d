"""Elastic depth: the definition against a naive loop, the box-plot fence, and a planted
shape of another class found among real MPEG-7 outlines."""

import numpy as np
import pytest
from mpeg7_sets import N_SAMPLES, five_by_six, outlines

from morph_app import InputError
from morph_app.collections import (
    DistanceMatrix,
    depth_from_distances,
    distance_matrix,
    elastic_depth,
)


def _naive_depth(D):
    n = len(D)
    out = []
    for i in range(n):
        others = sorted(D[i, j] for j in range(n) if j != i)
        m = len(others)
        med = others[m // 2] if m % 2 else 0.5 * (others[m // 2 - 1] + others[m // 2])
        out.append(1.0 / (1.0 + med))
    return np.array(out)


def test_depth_is_the_inverse_median_distance():
    rng = np.random.default_rng(5)
    pts = rng.normal(size=(9, 2))
    D = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    res = depth_from_distances(D)
    np.testing.assert_allclose(res.depth, _naive_depth(D), rtol=1e-14)
    assert np.all(np.diff(res.depth[res.ranking]) >= 0)
    assert sorted(res.ranking.tolist()) == list(range(9))
    assert res.median == int(np.argmax(res.depth))
    q1, q3 = np.percentile(res.depth, [25, 75])
    assert res.fence == pytest.approx(q1 - 1.5 * (q3 - q1))
    assert all(res.depth[i] < res.fence for i in res.outliers)
    assert all(res.depth[i] >= res.fence for i in set(range(9)) - set(res.outliers))


def test_fence_flags_the_far_point_only():
    x = np.r_[np.linspace(0.0, 1.0, 10), 6.0]
    res = depth_from_distances(np.abs(x[:, None] - x[None]))
    assert res.outliers.tolist() == [10]
    assert res.least_deep(2)[0] == 10
    # a wider whisker flags nothing
    assert depth_from_distances(np.abs(x[:, None] - x[None]), whisker=100.0).outliers.size == 0


def test_names_follow(make_curve):
    D = DistanceMatrix(np.abs(np.arange(4.0)[:, None] - np.arange(4.0)[None]) ** 2,
                       names=["a", "b", "c", "d"])
    res = depth_from_distances(D)
    assert res.names == D.names
    assert res.outlier_names() == [D.names[i] for i in res.outliers]


def test_elastic_depth_is_the_depth_of_distance_matrix(make_curve):
    curves = [make_curve(n=40, modes=3) for _ in range(4)]
    res = elastic_depth(curves, n_samples=30, jobs=1)
    D = distance_matrix(curves, n_samples=30, jobs=1)
    np.testing.assert_array_equal(res.distances, D)
    np.testing.assert_allclose(res.depth, _naive_depth(np.asarray(D)))


@pytest.mark.parametrize("call", [
    lambda: depth_from_distances(np.zeros((2, 2))),
    lambda: depth_from_distances(np.zeros((3, 3)), whisker=-1.0),
    lambda: elastic_depth([np.eye(2), np.eye(2)[::-1]]),
])
def test_mistakes(call):
    with pytest.raises(InputError):
        call()


def test_planted_shape_ranks_last_among_real_outlines():
    # 12 outlines of class 2 and one of class 9: the stranger is the least deep and flagged
    curves = outlines()
    items = [curves[2, s] for s in range(12)] + [curves[9, 0]]
    res = elastic_depth(items, closed=True, n_samples=N_SAMPLES, jobs=2)
    assert res.ranking[0] == 12
    assert res.outliers.tolist()[:1] == [12]
    assert res.depth[12] < res.depth[:12].min()


def test_planted_shapes_in_the_mpeg7_subset():
    # every class of the 5 x 6 subset with one shape of another class planted in it
    _, truth, D = five_by_six()
    for c in range(5):
        for other in sorted(set(range(5)) - {c}):
            rows = list(np.flatnonzero(truth == c)) + [int(np.flatnonzero(truth == other)[2])]
            res = depth_from_distances(D.subset(rows))
            assert res.ranking[0] == 6, (c, other)


def test_phase_depth_is_rescaled_like_fdasrvf():
    x = np.array([0.0, 0.1, 0.2, 0.3, 1.5])
    D = np.abs(x[:, None] - x[None])
    amp = depth_from_distances(D)
    phase = depth_from_distances(D, kind="phase")
    want = (2 + np.pi) / np.pi * (amp.depth - 2 / (2 + np.pi))
    np.testing.assert_allclose(phase.depth, want)
    assert phase.kind == "phase" and amp.kind == "amplitude"
    np.testing.assert_array_equal(phase.ranking, amp.ranking)
    # the largest phase distance (π/2 from everyone) is depth 0
    far = np.full((3, 3), np.pi / 2) - np.diag([np.pi / 2] * 3)
    np.testing.assert_allclose(depth_from_distances(far, kind="phase").depth, 0.0, atol=1e-15)


def test_phase_depth_of_curves(make_curve):
    t = np.linspace(0, 1, 60)
    base = np.c_[t, np.sin(2 * np.pi * t)]
    # the same shape at four timings, one of them far off
    items = [np.c_[np.interp(t ** p, t, base[:, 0]), np.interp(t ** p, t, base[:, 1])]
             for p in (1.0, 1.1, 0.9, 1.05, 3.0)]
    res = elastic_depth(items, kind="phase", n_samples=40, jobs=1)
    assert res.ranking[0] == 4
    D = distance_matrix(items, kind="phase", n_samples=40, jobs=1)
    np.testing.assert_array_equal(res.distances, D)
