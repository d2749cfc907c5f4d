"""Clustering from a distance matrix: PAM against brute force, linkage cuts, silhouettes,
and the MPEG-7 classes recovered from real elastic distances."""

import itertools

import numpy as np
import pytest
from mpeg7_sets import adjusted_rand, five_by_six

from morph_app import InputError
from morph_app.collections import DistanceMatrix, cluster
from morph_app.collections.clustering import pam, silhouette


def _euclidean(points):
    return np.linalg.norm(points[:, None] - points[None], axis=-1)


def _cost(D, medoids):
    return float(D[:, list(medoids)].min(axis=1).sum())


def _blobs(rng, k, per, spread=0.3):
    centres = rng.normal(scale=6.0, size=(k, 2))
    pts = np.concatenate([c + spread * rng.normal(size=(per, 2)) for c in centres])
    return pts, np.repeat(np.arange(k), per)


@pytest.mark.parametrize("seed", range(6))
def test_pam_reaches_the_brute_force_optimum_on_separated_groups(seed):
    rng = np.random.default_rng(seed)
    pts, _ = _blobs(rng, 3, 4)
    D = _euclidean(pts)
    medoids, _ = pam(D, 3)
    best = min(_cost(D, m) for m in itertools.combinations(range(len(D)), 3))
    assert _cost(D, medoids) == pytest.approx(best, rel=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_pam_ends_where_no_single_swap_lowers_the_cost(seed):
    # unstructured points: PAM promises a swap-local optimum, checked by trying every swap
    rng = np.random.default_rng(100 + seed)
    D = _euclidean(rng.normal(size=(14, 3)))
    k = 4
    medoids, _ = pam(D, k)
    assert len(set(medoids.tolist())) == k
    cost = _cost(D, medoids)
    for m in range(k):
        for x in set(range(len(D))) - set(medoids.tolist()):
            trial = medoids.copy()
            trial[m] = x
            assert _cost(D, trial) >= cost - 1e-12


def test_kmedoids_result_is_consistent():
    rng = np.random.default_rng(7)
    pts, truth = _blobs(rng, 4, 6)
    res = cluster(_euclidean(pts), 4)
    assert adjusted_rand(truth, res.labels) == pytest.approx(1.0)
    D = _euclidean(pts)
    # every item sits with its nearest medoid, the medoid is its cluster's medoid
    near = np.argmin(D[:, res.medoids], axis=1)
    np.testing.assert_array_equal(near, res.labels)
    for c in range(res.k):
        members = res.members(c)
        sums = D[np.ix_(members, members)].sum(axis=1)
        assert res.medoids[c] == members[np.argmin(sums)]
    assert res.cost == pytest.approx(_cost(D, res.medoids))
    assert res.sizes.tolist() == [6, 6, 6, 6]
    # canonical numbering: cluster 0 holds item 0, clusters appear in order
    firsts = [int(np.flatnonzero(res.labels == c)[0]) for c in range(res.k)]
    assert firsts == sorted(firsts) and firsts[0] == 0


@pytest.mark.parametrize("method", ["average", "complete", "single", "weighted"])
def test_linkage_methods_cut_the_hierarchy_like_scipy(method):
    from scipy.cluster.hierarchy import fcluster, linkage
    from scipy.spatial.distance import pdist

    rng = np.random.default_rng(3)
    pts, truth = _blobs(rng, 3, 5)
    res = cluster(_euclidean(pts), 3, method=method)
    ref = fcluster(linkage(pdist(pts), method), 3, "maxclust")
    assert adjusted_rand(ref, res.labels) == pytest.approx(1.0)
    assert adjusted_rand(truth, res.labels) == pytest.approx(1.0)
    assert res.linkage.shape == (len(pts) - 1, 4)
    assert res.method == method


def test_silhouette_against_the_definition():
    rng = np.random.default_rng(11)
    D = _euclidean(rng.normal(size=(12, 2)))
    labels = np.array([0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 2])
    labels[5] = 2
    got = silhouette(D, labels)
    for i in range(len(D)):
        own = [j for j in range(len(D)) if labels[j] == labels[i] and j != i]
        a = np.mean(D[i, own])
        b = min(np.mean(D[i, labels == c]) for c in set(labels.tolist()) - {labels[i]})
        assert got[i] == pytest.approx((b - a) / max(a, b))
    single = silhouette(D[:4, :4], np.array([0, 1, 1, 1]))
    assert single[0] == 0.0  # alone in its cluster


def test_names_follow_a_labelled_matrix():
    x = np.array([0.0, 0.2, 4.0, 4.1])
    D = DistanceMatrix(np.abs(x[:, None] - x[None]), names=["a.csv", "b.csv", "c.csv", "d.csv"])
    res = cluster(D, 2)
    assert res.names == D.names
    assert res.member_names(1) == ["c.csv", "d.csv"]
    assert cluster(np.asarray(D), 2).member_names(0) == ["curve 0", "curve 1"]


def test_k_of_one_and_of_n():
    D = _euclidean(np.arange(5.0)[:, None])
    assert cluster(D, 1).labels.tolist() == [0] * 5
    assert cluster(D, 1).medoids.tolist() == [2]
    for method in ("kmedoids", "average"):
        assert cluster(D, 5, method).labels.tolist() == [0, 1, 2, 3, 4]


@pytest.mark.parametrize("bad, k, method, words", [
    (np.zeros((2, 3)), 1, "kmedoids", "square"),
    (np.array([[0, 1], [2, 0.0]]), 1, "kmedoids", "not symmetric"),
    (np.array([[0, np.nan], [np.nan, 0]]), 1, "kmedoids", "NaN"),
    (np.array([[0, -1], [-1, 0.0]]), 1, "kmedoids", "negative"),
    (np.array([[1, 1], [1, 1.0]]), 1, "kmedoids", "diagonal"),
    (np.zeros((3, 3)), 4, "kmedoids", "between 1 and 3"),
    (np.zeros((3, 3)), 0, "kmedoids", "between 1 and 3"),
    (np.zeros((3, 3)), 2.5, "kmedoids", "whole number"),
    (np.zeros((3, 3)), 2, "ward", "unknown clustering method"),
])
def test_mistakes_are_input_errors(bad, k, method, words):
    with pytest.raises(InputError, match=words):
        cluster(bad, k, method=method)


def test_tied_hierarchy_without_a_k_cut_is_said():
    # four equidistant points merge at one height: no cut gives exactly 2 clusters
    D = np.ones((4, 4)) - np.eye(4)
    with pytest.raises(InputError, match="no cut into exactly 2"):
        cluster(D, 2, method="single")
    assert cluster(D, 2).k == 2  # k-medoids still answers


@pytest.mark.slow  # a 30-outline MPEG-7 distance matrix: ~15 s
@pytest.mark.parametrize("method", ["kmedoids", "complete"])
def test_mpeg7_five_classes_are_recovered(method):
    _, truth, D = five_by_six()
    res = cluster(D, 5, method=method)
    assert adjusted_rand(truth, res.labels) >= 0.8
    assert res.mean_silhouette > 0.2
    # each medoid is a real member of the class its cluster mostly holds
    for c in range(5):
        members = res.members(c)
        majority = np.bincount(truth[members]).argmax()
        assert truth[res.medoids[c]] == majority
