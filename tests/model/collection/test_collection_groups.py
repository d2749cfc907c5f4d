"""Collection mode's depth and clusters (Qt-free): computed once the matrix is complete,
equal to the library's on the same matrix, cleared by a new folder."""

import numpy as np
import pytest

import morph_app as ma
from morph_app import InputError
from morph_app.collections import cluster, depth_from_distances
from morph_app.core.synthetic import random_smooth_curve
from morph_app.model.collection.jobs import PairDistance, row_pairs
from morph_app.model.collection.shapes import Shape
from morph_app.model.collection.state import MAX_CLUSTERS, CollectionModel


def _model(n):
    rng = np.random.default_rng(2)
    curves = [ma.Curve(random_smooth_curve(rng, n=40, modes=3, closed=True), closed=True)
              for _ in range(n)]
    model = CollectionModel()
    model.set_shapes([Shape(f"s{i}.json", None, c) for i, c in enumerate(curves)])
    return model


def _planted_matrix():
    # two tight groups of four and one point far from both
    rng = np.random.default_rng(4)
    xy = np.concatenate([rng.normal(size=(4, 2)) * 0.2, 5 + rng.normal(size=(4, 2)) * 0.2,
                         [[2.5, 30.0]]])
    return np.linalg.norm(xy[:, None] - xy[None], axis=-1)


def _fill(model, D, upto=None):
    pairs = [p for row in row_pairs(len(model)) for p in row][:upto]
    model.add_distances([PairDistance(i, j, D[i, j]) for i, j in pairs])


def test_depth_and_clusters_wait_for_the_complete_matrix():
    D = _planted_matrix()
    model = _model(len(D))
    seen = []
    model.events.groups.connect(seen.append)
    model.set_clusters(2)
    assert model.clusters is None and model.depth is None
    _fill(model, D, upto=model.n_pairs - 1)
    assert model.depth is None and model.outliers() == []
    _fill(model, D)
    assert model.complete and seen[-1] is model
    want = depth_from_distances(D)
    np.testing.assert_allclose(model.depth.depth, want.depth)
    assert model.outliers() == [8] == want.outliers.tolist()
    assert model.depth.names[8] == "s8.json"
    np.testing.assert_array_equal(model.clusters.labels, cluster(D, 2).labels)
    assert model.clusters.labels[:4].tolist() == [0] * 4


def test_set_clusters_recomputes_and_clears():
    D = _planted_matrix()
    model = _model(len(D))
    _fill(model, D)
    assert model.clusters is None  # not asked for
    model.set_clusters(3, "average")
    np.testing.assert_array_equal(model.clusters.labels, cluster(D, 3, "average").labels)
    assert model.clusters.method == "average"
    model.set_clusters(0)
    assert model.clusters is None
    with pytest.raises(InputError, match="unknown clustering method"):
        model.set_clusters(2, "ward")
    with pytest.raises(InputError, match="whole number in 0"):
        model.set_clusters(MAX_CLUSTERS + 1)
    # a new collection forgets both
    model.set_clusters(2)
    model.set_shapes(model.shapes)
    assert model.clusters is None and model.depth is None and model.n_clusters == 2


def test_labelled_distances_need_the_complete_matrix():
    D = _planted_matrix()
    model = _model(len(D))
    with pytest.raises(InputError, match="not all known"):
        model.labelled_distances()
    _fill(model, D)
    L = model.labelled_distances()
    assert L.names == tuple(model.names)
    np.testing.assert_array_equal(L, D)


def test_identical_shapes_are_named():
    model = _model(4)
    shapes = list(model.shapes)
    shapes.append(Shape("copy.json", None, shapes[1].curve))
    model.set_shapes(shapes)
    assert model.duplicates() == [("s1.json", "copy.json")]
    assert _model(3).duplicates() == []
