"""The ordered pairs of one collection job, generated lazily, and their distances.

A distance matrix of 10 000 shapes has 50 million pairs: a Python list of them costs about
9 GB, a dict of their distances more. So no job lists its pairs. A *pair table* holds the
distances of the job's ordered pairs ``(source, target)`` in one float array, NaN until
known, and walks its pairs (:meth:`PairTable.missing`: the ones still to solve) row by
row as the workers take them. Its memory is the array the result needs anyway — an
``(n, n)`` matrix for :class:`MatrixPairs`, an ``(m,)`` row for :class:`RowPairs`
(``nearest``) — and ``O(n)`` beside it.

Cached distances reach a table through :func:`take_cached`: the 16-byte keys of a cache
block are looked up in the sorted keys of the collection's items (``np.searchsorted``, so a
block of 65 536 records costs a few milliseconds whatever the cache's size).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

from .cache import key_bytes

__all__ = ["PairTable", "MatrixPairs", "RowPairs", "KeyIndex", "take_cached", "batches"]


class PairTable:
    """The distances of a job's ordered pairs, NaN until known (see the subclasses)."""

    #: how many ordered pairs the job has
    count: int

    def pairs(self) -> Iterator[tuple[int, int]]:
        """Every pair of the job, lazily."""
        raise NotImplementedError

    def missing(self) -> Iterator[tuple[int, int]]:
        """The pairs whose distance is not known yet, lazily, row by row."""
        raise NotImplementedError

    def group_pairs(self, group: Sequence[int]) -> Iterator[tuple[int, int]]:
        """One pair of the job per ordered pair of groups it joins (``group[i]``: the group
        of item ``i``): what a check whose answer depends only on the groups needs to see.
        This default yields every pair."""
        return self.pairs()

    def n_missing(self) -> int:
        """How many pairs :meth:`missing` will yield."""
        raise NotImplementedError

    def set(self, source: int, target: int, distance: float) -> None:
        """Record a solved pair."""
        raise NotImplementedError

    def set_many(self, sources: np.ndarray, targets: np.ndarray,
                 distances: np.ndarray) -> None:
        """Record solved pairs: ``(m,)`` arrays of item indices and distances."""
        for i, j, d in zip(sources.tolist(), targets.tolist(), distances.tolist(),
                           strict=True):
            self.set(i, j, d)

    def take(self, sources: np.ndarray, targets: np.ndarray, distances: np.ndarray) -> None:
        """Record cached pairs (item indices); pairs outside the job are ignored."""
        raise NotImplementedError

    def finish_reading(self) -> None:
        """Called once every cached pair was taken (a table may combine what it read)."""


class MatrixPairs(PairTable):
    """The pairs of a distance matrix: ``i < j`` (``both=False``) or every ``i != j``.

    Parameters
    ----------
    n : int
        Items.
    both : bool
        Both directions of every pair (the rules ``"min"`` and ``"mean"``).

    Attributes
    ----------
    values : (n, n) float array
        ``values[i, j]``: the distance of source ``i`` to target ``j`` (NaN: not known),
        zero diagonal. The job's result is built in this array, in place.
    """

    def __init__(self, n: int, both: bool):
        self.n = int(n)
        self.both = bool(both)
        self.values = np.full((self.n, self.n), np.nan)
        np.fill_diagonal(self.values, 0.0)
        self.count = self.n * (self.n - 1) // (1 if self.both else 2)

    def _row_missing(self, i: int) -> np.ndarray:
        row = self.values[i]
        upper = np.flatnonzero(np.isnan(row[i + 1:])) + i + 1
        if not self.both:
            return upper
        return np.concatenate([np.flatnonzero(np.isnan(row[:i])), upper])

    def pairs(self) -> Iterator[tuple[int, int]]:
        for i in range(self.n):
            for j in range(0 if self.both else i + 1, self.n):
                if j != i:
                    yield i, j

    def missing(self) -> Iterator[tuple[int, int]]:
        for i in range(self.n):
            for j in self._row_missing(i).tolist():
                yield i, j

    def n_missing(self) -> int:
        return int(sum(len(self._row_missing(i)) for i in range(self.n)))

    def group_pairs(self, group: Sequence[int]) -> Iterator[tuple[int, int]]:
        # groups u, v are joined by a pair (i, j), i in u, j in v, i != j (and i < j unless
        # both directions are solved); the first and last members witness it
        members = np.asarray(group, dtype=np.intp)
        labels, first = np.unique(members, return_index=True)
        last = self.n - 1 - np.unique(members[::-1], return_index=True)[1]
        size = np.bincount(np.searchsorted(labels, members), minlength=len(labels))
        for u in range(len(labels)):
            for v in range(len(labels)):
                if u == v:
                    if size[u] > 1:
                        yield int(first[u]), int(last[u])
                elif self.both or first[u] < last[v]:
                    yield int(first[u]), int(last[v])

    def set(self, source: int, target: int, distance: float) -> None:
        self.values[source, target] = distance

    def set_many(self, sources, targets, distances) -> None:
        self.values[sources, targets] = distances

    def take(self, sources, targets, distances) -> None:
        keep = sources != targets
        self.values[sources[keep], targets[keep]] = distances[keep]

    def symmetric(self, rule: str) -> np.ndarray:
        """The finished ``(n, n)`` matrix in place: the upper triangle mirrored
        (``"one-way"``), or both directions combined (``"min"``, ``"mean"``)."""
        V = self.values
        for i in range(self.n - 1):
            up, down = V[i, i + 1:], V[i + 1:, i]
            if rule == "min":
                np.minimum(up, down, out=up)
            elif rule == "mean":
                up += down
                up *= 0.5
            down[:] = up
        return V


class RowPairs(PairTable):
    """The pairs ``(0, j)``, ``j = 1 … m``: item 0 (a query) against ``m`` members.

    ``reverse=True``: a pair missing from the cache in that direction is taken in the
    other, ``(j, 0)``, when the cache has it (``nearest`` after ``distances``).

    Attributes
    ----------
    values : (m,) float array
        ``values[j - 1]``: the distance of pair ``(0, j)`` (NaN: not known).
    """

    def __init__(self, m: int, reverse: bool = False):
        self.m = int(m)
        self.count = self.m
        self.values = np.full(self.m, np.nan)
        self._reverse = np.full(self.m, np.nan) if reverse else None

    def pairs(self) -> Iterator[tuple[int, int]]:
        for j in range(1, self.m + 1):
            yield 0, j

    def missing(self) -> Iterator[tuple[int, int]]:
        for j in (np.flatnonzero(np.isnan(self.values)) + 1).tolist():
            yield 0, j

    def n_missing(self) -> int:
        return int(np.count_nonzero(np.isnan(self.values)))

    def set(self, source: int, target: int, distance: float) -> None:
        self.values[target - 1] = distance

    def set_many(self, sources, targets, distances) -> None:
        self.values[targets - 1] = distances

    def take(self, sources, targets, distances) -> None:
        fwd = (sources == 0) & (targets > 0)
        self.values[targets[fwd] - 1] = distances[fwd]
        if self._reverse is not None:
            back = (targets == 0) & (sources > 0)
            self._reverse[sources[back] - 1] = distances[back]

    def finish_reading(self) -> None:
        if self._reverse is not None:
            gap = np.isnan(self.values)
            self.values[gap] = self._reverse[gap]
            self._reverse = None


class KeyIndex:
    """The items of a collection by their content keys (``inputs.curve_key``), sorted."""

    def __init__(self, keys: Sequence[str]):
        #: the items' keys as 16 bytes, in item order
        self.raw = np.array([key_bytes(k) for k in keys], dtype="S16")
        self.order = np.argsort(self.raw, kind="stable")
        self.sorted = self.raw[self.order]

    def ranges(self, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For each key, the slice ``[lo, hi)`` of ``order`` holding the items with it."""
        return (np.searchsorted(self.sorted, keys, side="left"),
                np.searchsorted(self.sorted, keys, side="right"))


def take_cached(table: PairTable, index: KeyIndex, sources: np.ndarray, targets: np.ndarray,
                distances: np.ndarray) -> None:
    """Give ``table`` the cached pairs whose two keys are items of the collection.

    Items with equal keys (duplicate curves) each receive the pair.
    """
    s_lo, s_hi = index.ranges(sources)
    t_lo, t_hi = index.ranges(targets)
    known = (s_hi > s_lo) & (t_hi > t_lo)
    single = known & (s_hi - s_lo == 1) & (t_hi - t_lo == 1)
    if np.any(single):
        table.take(index.order[s_lo[single]], index.order[t_lo[single]], distances[single])
    for k in np.flatnonzero(known & ~single).tolist():  # duplicates: rare, by hand
        src = index.order[s_lo[k]:s_hi[k]]
        tgt = index.order[t_lo[k]:t_hi[k]]
        s, t = np.meshgrid(src, tgt, indexing="ij")
        table.take(s.ravel(), t.ravel(), np.full(s.size, distances[k]))


def batches(pairs: Iterator[tuple[int, int]], size: int) -> Iterator[list[tuple[int, int]]]:
    """``pairs`` in lists of at most ``size``: what a job holds at once."""
    batch: list[tuple[int, int]] = []
    for pair in pairs:
        batch.append(pair)
        if len(batch) == size:
            yield batch
            batch = []
    if batch:
        yield batch
