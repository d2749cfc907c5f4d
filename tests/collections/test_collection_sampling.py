"""``sampling="arc-length"``: distances on curves resampled evenly in arc length (issue 34).

On real MPEG-7 outlines sampled twice (the same polyline with a point inserted on every
edge, halfway on one copy and anywhere between 15 and 85 % of the edge on the other), the
distance as given reads the two samplings as different shapes; resampled in arc length
they read as near.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

from morph_app import Curve, InputError
from morph_app.collections import distance_matrix, elastic_depth, nearest
from morph_app.collections.inputs import OpenOutlinesWarning, PartsItem, as_collection
from morph_app.collections.sampling import Sampling, resample_collection
from morph_app.core.match import match
from morph_app.motion import generate_walk

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))

from closed_families import mpeg7_outlines, with_a_point_on_each_edge  # noqa: E402


@pytest.fixture(scope="module")
def two_samplings():
    rng = np.random.default_rng(34)
    shapes = mpeg7_outlines()
    out = []
    for c in (0, 4, 9):
        points = shapes[c, 0]
        even = with_a_point_on_each_edge(points, np.full(len(points), 0.5))
        uneven = with_a_point_on_each_edge(points, rng.uniform(0.15, 0.85, len(points)))
        # an odd roll: the copy starts at an inserted point, not at a vertex
        out.append((Curve(even, closed=True),
                    Curve(np.roll(uneven, -(2 * int(rng.integers(50)) + 1), axis=0),
                          closed=True),
                    Curve(shapes[c, 3], closed=True)))
    return out


def test_two_samplings_of_one_outline_read_near(two_samplings):
    for even, uneven, other in two_samplings:
        given = distance_matrix([even, uneven, other], n_samples=200, jobs=1)
        arc = distance_matrix([even, uneven, other], n_samples=200, jobs=1,
                              sampling="arc-length")
        # each entry is the match of the resampled curves (an independent evaluation)
        assert arc[0, 1] == match(even.resampled(200), uneven.resampled(200),
                                  n_samples=200).distance
        assert arc[0, 1] < 0.75 * given[0, 1]
        # and the two samplings are nearer to each other than to another of the class
        assert arc[0, 1] < 0.5 * arc[0, 2]


def arc_fraction(curve: Curve, s: float) -> float:
    """Normalized arc length from the start to the point at parameter ``s`` (a plain
    walk along the polyline's edges)."""
    points = np.vstack([curve.points, curve.points[:1]]) if curve.closed else curve.points
    params = np.append(curve.params, 1.0) if curve.closed else curve.params
    edges = np.linalg.norm(np.diff(points, axis=0), axis=1)
    k = min(int(np.searchsorted(params, s, side="right")) - 1, len(edges) - 1)
    part = (s - params[k]) / (params[k + 1] - params[k])
    return (edges[:k].sum() + part * edges[k]) / edges.sum()


def test_labels_stay_on_their_points():
    rng = np.random.default_rng(3)
    points = mpeg7_outlines()[2, 1]
    uneven = with_a_point_on_each_edge(points, rng.uniform(0.1, 0.9, len(points)))
    for closed in (True, False):
        curve = Curve(uneven, closed=closed)
        labels = {"a": 0.0, "b": 0.137, "c": 0.5, "d": 0.9}
        if not closed:
            labels["end"] = 1.0
        coll = as_collection([curve, curve], landmarks=[labels, None])
        got = resample_collection(coll, Sampling.ARC_LENGTH, 400)
        moved = got.curves[0]
        assert len(moved.points) == 400
        spacing = np.sum(np.linalg.norm(np.diff(uneven, axis=0), axis=1)) / 400
        for label, s in labels.items():
            assert got.labels[0][label] == pytest.approx(arc_fraction(curve, s), abs=1e-12)
            # the resampled polyline cuts the outline's corners, by less than half a sample
            gap = np.linalg.norm(moved.sample(np.array([got.labels[0][label]]))
                                 - curve.sample(np.array([s])))
            assert gap < 0.5 * spacing
        assert got.labels[1] == {}
        # new keys: a cache keeps the two samplings apart
        assert set(got.keys).isdisjoint(coll.keys)
    assert resample_collection(coll, Sampling.AS_GIVEN, 400) is coll


def test_labels_on_explicit_parameters():
    # a curve whose reference parameter is not even in its points: a label is a parameter
    # of the user's, moved to the arc fraction of its material point
    points = mpeg7_outlines()[5, 2][:60]
    params = np.sort(np.random.default_rng(8).uniform(0.0, 1.0, 58))
    curve = Curve(points, params=np.r_[0.0, params, 1.0])
    labels = {"a": 0.05, "b": 0.41, "c": 0.77}
    got = resample_collection(as_collection([curve, curve], landmarks=[labels, labels]),
                              Sampling.ARC_LENGTH, 300)
    for label, s in labels.items():
        assert got.labels[0][label] == pytest.approx(arc_fraction(curve, s), abs=1e-12)
        assert got.labels[1][label] == got.labels[0][label]


def test_shapes_of_several_parts_resample_each_part():
    shapes = mpeg7_outlines()
    outline = Curve(shapes[1, 0], closed=True)
    stroke = Curve(shapes[7, 2][:40])  # an open part
    coll = as_collection([[outline, stroke], [outline, stroke]], allow_parts=True)
    got = resample_collection(coll, Sampling.ARC_LENGTH, 80)
    item = got.curves[0]
    assert isinstance(item, PartsItem)
    assert [(len(c.points), c.closed) for c in item.parts] == [(80, True), (80, False)]
    # each part resampled as a curve of its own
    assert np.allclose(item.parts[1].points, stroke.resampled(80).points)
    assert set(got.keys).isdisjoint(coll.keys)


def test_open_outline_warning_reads_the_curves_as_given():
    # 40-point ellipses left open, their closing gap one step: resampled to 200 points the
    # gap would be five steps, and the warning must not depend on the resampling
    t = np.arange(40) / 40 * 2 * np.pi
    ellipses = [np.c_[(2 + k) * np.cos(t), np.sin(t)] for k in range(3)]
    with pytest.warns(OpenOutlinesWarning):
        distance_matrix(ellipses, n_samples=200, jobs=1, sampling="arc-length")


def test_elastic_depth_passes_the_sampling_on(two_samplings):
    even, uneven, other = two_samplings[1]
    curves = [even, uneven, other, two_samplings[2][2]]
    arc = elastic_depth(curves, n_samples=100, jobs=1, sampling="arc-length")
    np.testing.assert_array_equal(
        arc.distances, distance_matrix(curves, n_samples=100, jobs=1, sampling="arc-length"))
    given = elastic_depth(curves, n_samples=100, jobs=1)
    assert not np.allclose(arc.depth, given.depth)


def test_a_cache_keeps_the_samplings_apart(two_samplings, tmp_path):
    # at 100 samples of a 200-point outline the even copy's grid is its vertices: a copy
    # rolled by an even count is the same 100 points, so as given the pair is at 0
    even = two_samplings[0][0]
    rolled = Curve(np.roll(even.points, -6, axis=0), closed=True)
    cache = tmp_path / "pairs.sqlite"
    given = distance_matrix([even, rolled], n_samples=100, jobs=1, cache=cache)
    arc = distance_matrix([even, rolled], n_samples=100, jobs=1, cache=cache,
                          sampling="arc-length")
    assert given[0, 1] < 1e-6
    # resampled, the rolled copy's points lie elsewhere on the outline: not a cache hit
    assert arc[0, 1] > 1e-3
    assert arc[0, 1] == match(even.resampled(100), rolled.resampled(100),
                              n_samples=100).distance
    hits = nearest(even, [rolled], k=1, n_samples=100, jobs=1, sampling="arc-length")
    assert hits[0].distance == arc[0, 1]


def test_bad_sampling_and_clips_are_input_errors(two_samplings):
    even, uneven, _ = two_samplings[0]
    with pytest.raises(InputError, match="unknown sampling 'arc'"):
        distance_matrix([even, uneven], jobs=1, sampling="arc")
    walks = [generate_walk(n_steps=2, seed=k).motion for k in range(2)]
    with pytest.raises(InputError, match="arc-length sampling is for curves"):
        distance_matrix(walks, n_samples=20, jobs=1, sampling="arc-length")
    D = distance_matrix([even, uneven], n_samples=40, jobs=1)
    with pytest.raises(InputError, match="sampling"):
        nearest(0, distances=D, sampling="arc-length")
