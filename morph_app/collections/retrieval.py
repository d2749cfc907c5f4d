"""Retrieval: the ``k`` members of a collection nearest to a query (issue 18).

The search is exhaustive: the query is matched against every member (query as the source,
``match(query, collection[j]).distance``), in parallel like a distance matrix, so the
answer *is* brute force. No pruning bound is used: a cheap bound would have to be proven
never to exceed the DP's elastic distance, and the obvious ones (norms of unit-length SRVs,
unwarped distances) bound it from the wrong side or not at all.

What was solved before is not solved again (issue 35): with ``cache=`` a pair is read in
either direction (``distances`` stores each pair once, the earlier item as the source), so
after ``distance_matrix(..., cache=c)`` on a collection that holds the query, ``nearest``
with the same cache and settings solves nothing and returns the matrix's distances; with
``distances=`` (a :class:`~morph_app.collections.labelled.DistanceMatrix`, or the CSV that
``morph-app distances`` writes) the query is an item of the matrix and nothing is solved.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..core.errors import InputError
from ..core.options import check_int, choose
from ..runtime.worker_pool import check_jobs
from .distances import solve_table
from .inputs import as_collection, solve_options, warn_duplicates, warn_open_outlines
from .labelled import DistanceMatrix, read_distance_matrix
from .pairs import RowPairs
from .progress import as_progress
from .progress import check_callbacks as _check_callbacks
from .sampling import Sampling, resample_collection

__all__ = ["Neighbor", "nearest", "nearest_in_matrix", "MAX_K"]

#: most neighbours one call returns (a bound checked before any work)
MAX_K = 10_000_000


class Neighbor(NamedTuple):
    """One hit: the member's index in the collection and its distance to the query."""

    index: int  # type: ignore[assignment]  # a field named like tuple.index (public name)
    distance: float


def _ranked(distances: np.ndarray, k: int) -> list[Neighbor]:
    order = np.lexsort((np.arange(len(distances)), distances))[:k]
    return [Neighbor(index=int(i), distance=float(distances[i])) for i in order]


def nearest(query, collection=None, k: int = 5, *, landmarks=None, query_landmarks=None,
            closed: bool | None = None, jobs: int | None = None, client=None, cache=None,
            distances=None, progress: Callable | None = None, cancel=None,
            sampling: str | Sampling = "as-given", **options) -> list[Neighbor]:
    """The ``k`` members nearest to ``query`` in elastic distance, nearest first.

    Parameters
    ----------
    query : Curve, (N, d) array_like, Motion or a shape; with ``distances``: str or int
        Of the collection's kind (open or closed, dimension, skeleton). With ``distances``,
        the query's name (or row) in that matrix. A shape of several parts (a list of
        Curves, or what :func:`~morph_app.io.load_shape` gives), as query or member, makes
        every distance :attr:`~morph_app.core.parts.ShapeMatch.distance`.
    collection : sequence of Curve, (N, d) array_like or Motion; with ``distances``: names
        The members. With ``distances``, names (or rows) of the matrix to search among;
        None: every other item of the matrix.
    k : int
        How many (at least 1); a collection smaller than ``k`` returns all its members.
    landmarks : sequence of mapping, optional
        Per member ``{label: parameter}``; ``query_landmarks`` is the query's mapping. A
        pair uses the labels both carry.
    distances : DistanceMatrix, str or Path, optional
        Answer from this matrix (or the labelled CSV of ``morph-app distances``) without
        solving anything: see :func:`nearest_in_matrix`.
    cache : str or Path, optional
        As for :func:`~morph_app.collections.distance_matrix`; a pair stored in either
        direction is read, not solved.
    closed, jobs, client, progress, cancel, sampling, **options
        As for :func:`~morph_app.collections.distance_matrix` (``sampling="arc-length"``
        resamples the query and the members alike).

    Returns
    -------
    list of Neighbor
        ``(index, distance)`` named tuples, by distance (ties: lower index first); the index
        is the member's position in ``collection`` (with ``distances`` and no
        ``collection``: its row in the matrix).
    """
    if distances is not None:
        given = [name for name, value in (("landmarks", landmarks), ("cache", cache),
                                          ("client", client), ("query_landmarks",
                                                               query_landmarks),
                                          ("sampling", None if sampling == "as-given"
                                           else sampling))
                 if value is not None] + sorted(options)
        if given:
            raise InputError(f"nearest(distances=...) answers from the matrix; "
                             f"{', '.join(given)} would not be used")
        return nearest_in_matrix(distances, query, collection, k)
    if collection is None:
        raise InputError("nearest needs a collection (or distances=, a saved matrix)")
    opts = solve_options(options)
    sampling = choose(Sampling, sampling, "sampling")
    workers = check_jobs(jobs, client)
    progress = as_progress(progress, "nearest")  # True / in a notebook: a tqdm bar
    _check_callbacks(progress, cancel)
    members = as_collection(collection, landmarks=landmarks, closed=closed, min_size=1,
                            allow_parts=True)
    k = check_int("k", k, 1, MAX_K)
    member_labels = list(landmarks) if landmarks is not None else [None] * len(members)
    items = [query] + list(collection)
    names = ("query",) + members.names
    coll = as_collection(items, landmarks=[query_landmarks] + member_labels, closed=closed,
                         names=names, min_size=2, allow_parts=True)
    warn_duplicates(members)
    if closed is None:  # closedness not said: outlines taken as open curves are warned of
        warn_open_outlines(coll)  # (as given: resampled, the closing gap is more steps)
    coll = resample_collection(coll, sampling, opts.n_samples)
    table = RowPairs(len(members), reverse=True)
    solve_table(coll, opts, table, jobs=workers, client=client, cache=cache,
                progress=progress, cancel=cancel)
    return _ranked(table.values, k)


def nearest_in_matrix(distances, query, among: Sequence | None = None,
                      k: int = 5) -> list[Neighbor]:
    """The ``k`` items nearest to ``query`` in a distance matrix already computed.

    Parameters
    ----------
    distances : DistanceMatrix, (n, n) array_like, str or Path
        A matrix, or the labelled CSV ``morph-app distances`` writes (read with
        :func:`~morph_app.collections.labelled.read_distance_matrix`).
    query : str or int
        The query's name (or row).
    among : sequence of str or int, optional
        Names (or rows) to rank; None: every item but the query.
    k : int

    Returns
    -------
    list of Neighbor
        By distance (ties: lower index first); ``index`` is the position in ``among``, or
        the row of the matrix when ``among`` is None.
    """
    if isinstance(distances, str | Path):
        distances = read_distance_matrix(distances)
    elif not isinstance(distances, DistanceMatrix):
        distances = DistanceMatrix(distances)
    k = check_int("k", k, 1, MAX_K)
    row = _row(distances, query, "query")
    values = np.asarray(distances)[row]
    if among is None:
        others = np.array([j for j in range(len(values)) if j != row], dtype=int)
        return [Neighbor(index=int(others[h.index]), distance=h.distance)
                for h in _ranked(values[others], k)]
    if isinstance(among, str) or not isinstance(among, Sequence):
        raise InputError("among must be a list of names or rows of the matrix")
    rows = [_row(distances, item, "member") for item in among]
    if not rows:
        raise InputError("among is empty")
    return _ranked(values[rows], k)


def _row(D: DistanceMatrix, item, what: str) -> int:
    if isinstance(item, str):
        return D.index(item)
    if isinstance(item, int | np.integer) and not isinstance(item, bool):
        if not 0 <= item < D.shape[0]:
            raise InputError(f"{what} row {item} is outside the matrix's {D.shape[0]} rows")
        return int(item)
    raise InputError(f"with a distance matrix the {what} is a name or a row of it, got "
                     f"{type(item).__name__} (to search by a curve, leave distances out)")
