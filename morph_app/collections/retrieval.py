"""Retrieval: the ``k`` members of a collection nearest to a query (issue 18).

The search is exhaustive: the query is matched against every member (query as the source,
``match(query, collection[j]).distance``), in parallel like a distance matrix, so the
answer *is* brute force. No pruning bound is used: a cheap bound would have to be proven
never to exceed the DP's elastic distance, and the obvious ones (norms of unit-length SRVs,
unwarped distances) bound it from the wrong side or not at all.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

from ..core.options import check_int
from .distances import solve_ordered_pairs
from .inputs import as_collection, solve_options
from .progress import as_progress
from .progress import check_callbacks as _check_callbacks
from .workers import check_jobs

__all__ = ["Neighbor", "nearest", "MAX_K"]

#: most neighbours one call returns (a bound checked before any work)
MAX_K = 10_000_000


class Neighbor(NamedTuple):
    """One hit: the member's index in the collection and its distance to the query."""

    index: int
    distance: float


def nearest(query, collection, k: int = 5, *, landmarks=None, query_landmarks=None,
            closed: bool | None = None, jobs: int | None = None, client=None, cache=None,
            progress: Callable | None = None, cancel=None, **options) -> list[Neighbor]:
    """The ``k`` members nearest to ``query`` in elastic distance, nearest first.

    Parameters
    ----------
    query : Curve, (N, d) array_like or Motion
        Of the collection's kind (open or closed, dimension, skeleton).
    collection : sequence of Curve, (N, d) array_like or Motion
    k : int
        How many (at least 1); a collection smaller than ``k`` returns all its members.
    landmarks : sequence of mapping, optional
        Per member ``{label: parameter}``; ``query_landmarks`` is the query's mapping. A
        pair uses the labels both carry.
    closed, jobs, client, cache, progress, cancel, **options
        As for :func:`~morph_app.collections.distance_matrix`.

    Returns
    -------
    list of Neighbor
        ``(index, distance)`` named tuples, by distance (ties: lower index first).
    """
    opts = solve_options(options)
    workers = check_jobs(jobs, client)
    progress = as_progress(progress, "nearest")  # True / in a notebook: a tqdm bar
    _check_callbacks(progress, cancel)
    members = as_collection(collection, landmarks=landmarks, closed=closed, min_size=1)
    k = check_int("k", k, 1, MAX_K)
    member_labels = list(landmarks) if landmarks is not None else [None] * len(members)
    items = [query] + list(collection)
    names = ("query",) + members.names
    coll = as_collection(items, landmarks=[query_landmarks] + member_labels, closed=closed,
                         names=names, min_size=2)
    pairs = [(0, j) for j in range(1, len(coll))]
    found = solve_ordered_pairs(coll, opts, pairs, jobs=workers, client=client, cache=cache,
                                progress=progress, cancel=cancel)
    ranked = sorted((found[(0, j)], j - 1) for j in range(1, len(coll)))
    return [Neighbor(index=i, distance=d) for d, i in ranked[:k]]
