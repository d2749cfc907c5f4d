"""Many shapes or motions at once: distance matrices, retrieval, means and modes.

``from morph_app.collections import distance_matrix, nearest, elastic_mean, shape_modes``.
Imports ``core`` (and ``motion`` for clips), never Qt. The public names load on first use
(PEP 562), so the CLI's parsers (``cli/collections.py``) never import numba or scipy.
"""

from __future__ import annotations

from .._lazy import LazyExports

_EXPORTS = {
    "distance_matrix": ".distances",
    "PairRule": ".distances",
    "nearest": ".retrieval",
    "Neighbor": ".retrieval",
    "nearest_in_matrix": ".retrieval",
    "read_distance_matrix": ".labelled",
    "elastic_mean": ".mean",
    "ElasticMean": ".mean",
    "shape_modes": ".modes",
    "ShapeModes": ".modes",
    "feature_landmarks": ".motions",
    "mean_clip": ".clip_mean",
    "MeanClip": ".clip_mean",
    "CacheWarning": ".cache",
    "DistanceMatrix": ".labelled",
    "cluster": ".clustering",
    "Clustering": ".clustering",
    "elastic_depth": ".depth",
    "depth_from_distances": ".depth",
    "ElasticDepth": ".depth",
}

__all__ = list(_EXPORTS)


_LAZY = LazyExports(__name__, globals(), _EXPORTS)
__getattr__ = _LAZY.getattr
__dir__ = _LAZY.dir
