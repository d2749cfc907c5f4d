"""Elastic distance matrices of collections of curves or motion clips (issue 18).

Every entry is a ``match`` distance with the collection's settings: for ``i < j`` under the
default rule ``"one-way"``, ``D[i, j] = D[j, i] = match(curves[i], curves[j]).distance``
(the earlier curve is the source). ``match`` is not exactly symmetric on a grid (the DP
warps the target onto the source's grid), so the rules ``"min"`` and ``"mean"`` solve both
directions and combine them. The diagonal is zero.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from ..core.errors import Cancelled, InputError
from ..core.options import SolveOptions, choose
from ..core.phase import DistanceKind
from ..runtime.worker_pool import MAX_CHUNK, WorkerPool, check_jobs
from .cache import PairCache, options_key
from .inputs import (
    Collection,
    PartsItem,
    as_collection,
    check_hard_pairs,
    pair_landmarks,
    solve_options,
    warn_duplicates,
    warn_open_outlines,
)
from .labelled import DistanceMatrix
from .pairs import KeyIndex, MatrixPairs, PairTable, batches, take_cached
from .progress import as_progress
from .progress import check_callbacks as _check_callbacks
from .sampling import Sampling, resample_collection

__all__ = ["PairRule", "distance_matrix", "PairProblem", "solve_pairs", "solve_table",
           "BATCH_PER_WORKER"]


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
    """``match(curves[i], curves[j]).distance`` for each ``(i, j)`` of ``chunk`` (a task);
    for shapes of several parts, ``match_shapes(...).distance``.

    Stops early (returning the distances solved so far) once ``cancel`` is set.
    """
    from ..core.match import match
    from ..core.parts import match_shapes

    out = []
    for i, j in chunk:
        if cancel is not None and cancel.is_set():
            break
        a, b = problem.curves[i], problem.curves[j]
        try:
            if isinstance(a, PartsItem):  # shapes of several parts: paired, then matched
                out.append(match_shapes(a.parts, b.parts, options=problem.options,
                                        cancel=cancel).distance)
                continue
            res = match(a, b, landmarks=pair_landmarks(problem.labels[i], problem.labels[j]),
                        options=problem.options, cancel=cancel)
        except Cancelled:
            break
        except InputError as exc:
            raise InputError(f"{problem.names[i]} and {problem.names[j]}: {exc}") from None
        out.append(problem.kind.of(res))
    return out


#: pairs a job hands the workers at once, per worker (chunks of ``MAX_CHUNK``): what it
#: holds in flight is ``BATCH_PER_WORKER`` pairs a worker, whatever the number of pairs
BATCH_PER_WORKER = 64 * MAX_CHUNK


def solve_table(collection: Collection, options: SolveOptions, table: PairTable, *,
                jobs: int, client=None, cache=None, progress: Callable | None = None,
                cancel=None, kind: DistanceKind = DistanceKind.AMPLITUDE) -> None:
    """Fill ``table`` (the job's ordered pairs of ``collection``) from the cache, then by
    solving the pairs still missing, in batches.

    Memory beside the table: the collection, ``BATCH_PER_WORKER`` pairs per worker in
    flight and the cache's buffer (``cache.FLUSH_RECORDS`` records), whatever the number of
    pairs. Finished pairs reach the cache even when the job is cancelled or fails.
    """
    check_hard_pairs(collection, options, table)
    if collection.parts and kind is not DistanceKind.AMPLITUDE:
        raise InputError(f"{kind.value} distances of shapes of several parts are not "
                         "defined; use kind='amplitude'")
    extra = "" if kind is DistanceKind.AMPLITUDE else kind.value  # older caches stay valid
    store = PairCache(cache, options_key(options, extra)) if cache is not None else None
    keys = collection.keys
    if store is not None:
        index = KeyIndex(keys)
        store.read(lambda s, t, d: take_cached(table, index, s, t, d))
    table.finish_reading()
    total = table.count
    todo = table.n_missing()
    done = [total - todo]
    if progress is not None:
        progress(done[0], total)

    raw = index.raw if store is not None else None

    def on_chunk(chunk, results):
        src, tgt = np.array(chunk, dtype=np.intp).reshape(-1, 2).T
        table.set_many(src, tgt, np.asarray(results, dtype=float))
        if store is not None:
            store.put_many(raw[src], raw[tgt], results)
        done[0] += len(results)
        if store is not None:
            store.maybe_save()
        if progress is not None:
            progress(done[0], total)

    problem = PairProblem(curves=collection.curves, labels=collection.labels,
                          names=collection.names, options=options, kind=kind)
    workers = 1 if todo < 2 and client is None else min(jobs, todo)
    try:
        if todo:
            with WorkerPool(problem, jobs=workers, client=client) as pool:
                size = BATCH_PER_WORKER * pool.workers
                for batch in batches(table.missing(), size):
                    pool.run(solve_pairs, batch, on_chunk=on_chunk, cancel=cancel)
    finally:
        if store is not None:
            store.save()


def distance_matrix(curves, *, landmarks=None, closed: bool | None = None,
                    rule: str | PairRule = "one-way", jobs: int | None = None, client=None,
                    cache=None,
                    progress: Callable | None = None, cancel=None, names=None,
                    kind: str | DistanceKind = "amplitude",
                    sampling: str | Sampling = "as-given",
                    **options) -> DistanceMatrix:
    """The elastic distance matrix of a collection of curves or motion clips.

    Parameters
    ----------
    curves : sequence of Curve, (N, d) array_like, morph_app.motion.Motion or shapes
        At least two; all open or all closed, one dimension (clips: one skeleton, compared
        by their joint-space curves after time alignment, ``collections/motions.py``). An
        item may be a shape of several parts (a list of Curves, or what
        :func:`~morph_app.io.load_shape` gives): then every pair is solved with
        :func:`~morph_app.core.parts.match_shapes` and its entry is
        :attr:`~morph_app.core.parts.ShapeMatch.distance` (single curves count as shapes
        of one part; no landmark labels).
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
    sampling : {"as-given", "arc-length"}
        ``"as-given"``: each curve as given (its reference parameter, docs/design.md §2:
        zero on a moved, turned, scaled and re-seeded copy). ``"arc-length"``: every curve
        first resampled to ``n_samples`` points evenly in arc length, landmark labels moved
        with their points, for collections sampled unevenly (two samplings of one outline
        then read as near, not as a third of the way to another shape); not for clips
        (``collections/sampling.py``).
    **options
        The settings of :func:`morph_app.match` (``n_samples``, ``method``, ``lam``,
        ``landmark_mode``, ``rotation``, …), validated by ``SolveOptions`` before any work.

    Returns
    -------
    DistanceMatrix
        ``(n, n)`` array, symmetric, zero diagonal, with the items' ``names``,
        ``condensed()`` and ``frame()`` (``collections/labelled.py``).

    Notes
    -----
    Memory: the result (``8 n²`` bytes, built in place) and, whatever the number of pairs,
    the collection, ``BATCH_PER_WORKER`` pairs per worker in flight and the cache's buffer
    of ``FLUSH_RECORDS`` pairs (``collections/pairs.py``, ``collections/cache.py``). The
    pairs are never listed: 10 000 shapes (5·10⁷ pairs) cost the 800 MB matrix and a few MB
    beside it.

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
    sampling = choose(Sampling, sampling, "sampling")
    coll = as_collection(curves, landmarks=landmarks, closed=closed, min_size=2, names=names,
                         allow_parts=True)
    warn_duplicates(coll)
    if closed is None:  # closedness not said: outlines taken as open curves are warned of
        warn_open_outlines(coll)  # (as given: resampled, the closing gap is more steps)
    coll = resample_collection(coll, sampling, opts.n_samples)
    table = MatrixPairs(len(coll), both=rule is not PairRule.ONE_WAY)
    solve_table(coll, opts, table, jobs=workers, client=client, cache=cache,
                progress=progress, cancel=cancel, kind=kind)
    return DistanceMatrix.of_symmetric(table.symmetric(rule), coll.names)
