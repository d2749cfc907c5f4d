"""Elastic distance matrices of collections of curves or motion clips (issue 18).

Every entry is a ``match`` distance with the collection's settings: for ``i < j`` under the
default rule ``"one-way"``, ``D[i, j] = D[j, i] = match(curves[i], curves[j]).distance``
(the earlier curve is the source). ``match`` is not exactly symmetric on a grid (the DP
warps the target onto the source's grid), so the rules ``"min"`` and ``"mean"`` solve both
directions and combine them. The diagonal is zero.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from ..core.errors import Cancelled, InputError
from ..core.options import SolveOptions, choose
from ..core.phase import DistanceKind
from .cache import PairCache, options_key
from .inputs import (
    Collection,
    as_collection,
    check_hard_pairs,
    pair_landmarks,
    solve_options,
    warn_duplicates,
    warn_open_outlines,
)
from .labelled import DistanceMatrix
from .progress import as_progress
from .progress import check_callbacks as _check_callbacks
from .workers import WorkerPool, check_jobs

__all__ = ["PairRule", "distance_matrix", "PairProblem", "solve_pairs", "solve_ordered_pairs"]


class PairRule(StrEnum):
    """How the entry of an unordered pair is obtained from ``match``."""

    ONE_WAY = "one-way"   # match(curves[i], curves[j]) for i < j, once per pair
    MIN = "min"           # both directions, the smaller distance
    MEAN = "mean"         # both directions, their mean


@dataclass(frozen=True, eq=False)
class PairProblem:
    """What every worker holds once: the curves, their labels and the settings."""

    curves: tuple
    labels: tuple
    names: tuple
    options: SolveOptions
    kind: DistanceKind = DistanceKind.AMPLITUDE  # the part of each match kept


def solve_pairs(problem: PairProblem, chunk: list[tuple[int, int]], cancel) -> list[float]:
    """``match(curves[i], curves[j]).distance`` for each ``(i, j)`` of ``chunk`` (a task).

    Stops early (returning the distances solved so far) once ``cancel`` is set.
    """
    from ..core.match import match

    out = []
    for i, j in chunk:
        if cancel is not None and cancel.is_set():
            break
        try:
            res = match(problem.curves[i], problem.curves[j],
                        landmarks=pair_landmarks(problem.labels[i], problem.labels[j]),
                        options=problem.options, cancel=cancel)
        except Cancelled:
            break
        except InputError as exc:
            raise InputError(f"{problem.names[i]} and {problem.names[j]}: {exc}") from None
        out.append(problem.kind.of(res))
    return out


def solve_ordered_pairs(collection: Collection, options: SolveOptions,
                        pairs: Iterable[tuple[int, int]], *, jobs: int, client=None,
                        cache=None, progress: Callable | None = None,
                        cancel=None, kind: DistanceKind = DistanceKind.AMPLITUDE
                        ) -> dict[tuple[int, int], float]:
    """Distances of ordered pairs ``(source, target)`` of ``collection``, using the cache.

    Finished pairs reach the cache even when the job is cancelled or fails.
    """
    pairs = list(dict.fromkeys(pairs))
    check_hard_pairs(collection, options, pairs)
    extra = "" if kind is DistanceKind.AMPLITUDE else kind.value  # older caches stay valid
    store = PairCache(cache, options_key(options, extra)) if cache is not None else None
    found: dict[tuple[int, int], float] = {}
    todo = []
    keys = collection.keys
    for i, j in pairs:
        hit = store.get(keys[i], keys[j]) if store is not None else None
        if hit is None:
            todo.append((i, j))
        else:
            found[(i, j)] = hit
    total = len(pairs)
    if progress is not None:
        progress(len(found), total)

    def on_chunk(chunk, results):
        for (i, j), dist in zip(chunk, results, strict=True):
            found[(i, j)] = dist
            if store is not None:
                store.put(keys[i], keys[j], dist)
        if store is not None:
            store.maybe_save()
        if progress is not None:
            progress(len(found), total)

    problem = PairProblem(curves=collection.curves, labels=collection.labels,
                          names=collection.names, options=options, kind=kind)
    workers = 1 if len(todo) < 2 and client is None else min(jobs, len(todo))
    try:
        if todo:
            with WorkerPool(problem, jobs=workers, client=client) as pool:
                pool.run(solve_pairs, todo, on_chunk=on_chunk, cancel=cancel)
    finally:
        if store is not None:
            store.save()
    return found


def distance_matrix(curves, *, landmarks=None, closed: bool | None = None,
                    rule: str = "one-way", jobs: int | None = None, client=None, cache=None,
                    progress: Callable | None = None, cancel=None, names=None,
                    kind: str = "amplitude", **options) -> DistanceMatrix:
    """The elastic distance matrix of a collection of curves or motion clips.

    Parameters
    ----------
    curves : sequence of Curve, (N, d) array_like or morph_app.motion.Motion
        At least two; all open or all closed, one dimension (clips: one skeleton, compared
        by their joint-space curves after time alignment, ``collections/motions.py``).
    landmarks : sequence of mapping, optional
        Per curve ``{label: reference parameter}`` (or None); a pair uses the labels both
        curves carry (clips: time parameters, e.g. from
        :func:`~morph_app.collections.motions.feature_landmarks`).
    closed : bool, optional
        Closedness of array items (Curves and clips carry their own).
    rule : {"one-way", "min", "mean"}
        ``"one-way"``: each unordered pair solved once, ``curves[i]`` (i < j) the source;
        ``"min"`` / ``"mean"``: both directions solved and combined.
    jobs : int, optional
        Local worker processes (default: all cores; 1: serial in this process).
    client : dask.distributed.Client, optional
        Run the same chunks on a Dask cluster instead (not together with ``jobs``).
    cache : str or Path, optional
        Resumable store of solved pairs (``collections/cache.py``).
    progress : callable or bool, optional
        ``progress(done, total)`` in the calling thread as pairs finish (total = solves);
        True: a tqdm bar (default in a notebook, ``collections/progress.py``).
    cancel : object with ``is_set()``, optional
        Once set, all workers stop within a second; raises :class:`~morph_app.Cancelled`
        (solved pairs stay in the cache).
    names : sequence of str, optional
        One name per item (file names), kept by the result (default ``"curve i"``).
    kind : {"amplitude", "phase"}
        ``MatchResult.distance`` (the shape), or ``phase_distance`` (the warp's
        Fisher–Rao distance from the identity, ``core/phase.py``).
    **options
        The settings of :func:`morph_app.match` (``n_samples``, ``method``, ``lam``,
        ``landmark_mode``, ``rotation``, …), validated by ``SolveOptions`` before any work.

    Returns
    -------
    DistanceMatrix
        ``(n, n)`` array, symmetric, zero diagonal, with the items' ``names``,
        ``condensed()`` and ``frame()`` (``collections/labelled.py``).

    Examples
    --------
    >>> import numpy as np, morph_app as ma
    >>> from morph_app.collections import distance_matrix
    >>> t = np.linspace(0, 1, 60)
    >>> curves = [np.c_[t, np.sin(2 * np.pi * t * w)] for w in (1.0, 1.1, 2.0)]
    >>> D = distance_matrix(curves, n_samples=60, jobs=1)
    >>> D.shape, bool(D[0, 1] < D[0, 2])
    ((3, 3), True)
    """
    opts = solve_options(options)
    rule = choose(PairRule, rule, "pair rule")
    kind = choose(DistanceKind, kind, "distance kind")
    workers = check_jobs(jobs, client)
    progress = as_progress(progress, "distances")  # True / in a notebook: a tqdm bar
    _check_callbacks(progress, cancel)
    coll = as_collection(curves, landmarks=landmarks, closed=closed, min_size=2, names=names)
    warn_duplicates(coll)
    if closed is None:  # closedness not said: outlines taken as open curves are warned of
        warn_open_outlines(coll)
    n = len(coll)
    upper = [(i, j) for i in range(n) for j in range(i + 1, n)]
    pairs = upper if rule is PairRule.ONE_WAY else upper + [(j, i) for i, j in upper]
    found = solve_ordered_pairs(coll, opts, pairs, jobs=workers, client=client, cache=cache,
                                progress=progress, cancel=cancel, kind=kind)
    D = np.zeros((n, n))
    for i, j in upper:
        if rule is PairRule.ONE_WAY:
            value = found[(i, j)]
        elif rule is PairRule.MIN:
            value = min(found[(i, j)], found[(j, i)])
        else:
            value = 0.5 * (found[(i, j)] + found[(j, i)])
        D[i, j] = D[j, i] = value
    return DistanceMatrix(D, coll.names)
