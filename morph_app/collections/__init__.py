"""Many shapes or motions at once: distance matrices, retrieval, means and modes.

``from morph_app.collections import distance_matrix, nearest, elastic_mean, shape_modes``.
Imports ``core`` (and ``motion`` for clips), never Qt. The public names load on first use
(PEP 562), so the CLI's parsers (``collections/command.py``) never import numba or scipy.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "distance_matrix": "distances",
    "PairRule": "distances",
    "nearest": "retrieval",
    "Neighbor": "retrieval",
    "elastic_mean": "mean",
    "ElasticMean": "mean",
    "shape_modes": "modes",
    "ShapeModes": "modes",
    "feature_landmarks": "motions",
    "mean_clip": "motions",
    "MeanClip": "motions",
    "CacheWarning": "cache",
}

__all__ = list(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
