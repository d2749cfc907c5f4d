"""Longest strictly increasing runs, for the landmark pairs to move (numba kernels).

:func:`morph_app.core.landmarks.pairs_to_move` validates and shapes; these kernels work on
plain float arrays: ``lis_lengths`` is the textbook patience-sorting recurrence, and
``to_move_linear`` / ``to_move_cyclic`` mark the elements that some longest run leaves
out.
"""

from __future__ import annotations

import numpy as np

from .kernel_cache import njit

__all__ = ["lis_lengths", "to_move_linear", "to_move_cyclic"]


@njit(cache=True, nogil=True)
def lis_lengths(x, valid):
    """``f[i]``: the length of the longest strictly increasing run of ``x`` ending at ``i``
    (0 where not ``valid``; invalid elements take part in no run)."""
    n = len(x)
    tails = np.empty(n)
    f = np.zeros(n, dtype=np.int64)
    length = 0
    for i in range(n):
        if not valid[i]:
            continue
        lo, hi = 0, length
        while lo < hi:  # the first tail >= x[i]
            mid = (lo + hi) // 2
            if tails[mid] < x[i]:
                lo = mid + 1
            else:
                hi = mid
        tails[lo] = x[i]
        f[i] = lo + 1
        if lo == length:
            length += 1
    return f


@njit(cache=True, nogil=True)
def _left_out(x, valid, out):
    """Mark in ``out`` the valid elements that some longest run of ``x`` leaves out (the
    invalid ones too); return the longest run's length."""
    n = len(x)
    f = lis_lengths(x, valid)
    # runs starting at i; a reversed view is 'A' layout: copied, so that lis_lengths
    # compiles once
    g = lis_lengths(-x[::-1], valid[::-1].copy())[::-1]
    best = 0
    for i in range(n):
        best = max(best, f[i])
    # on some longest run: f + g - 1 == best; on every one: the only such element at its f
    count = np.zeros(best + 2, dtype=np.int64)
    for i in range(n):
        if valid[i] and f[i] + g[i] - 1 == best:
            count[f[i]] += 1
    for i in range(n):
        on_every = valid[i] and f[i] + g[i] - 1 == best and count[f[i]] == 1
        if not on_every:
            out[i] = True
    return best


@njit(cache=True, nogil=True)
def to_move_linear(x):
    """``(n,)`` bool: the elements of ``x`` left out by some longest increasing run."""
    out = np.zeros(len(x), dtype=np.bool_)
    _left_out(x, np.ones(len(x), dtype=np.bool_), out)
    return out


@njit(cache=True, nogil=True)
def to_move_cyclic(x, group):
    """``(n,)`` bool: the elements of ``x`` (values on the circle of circumference 1, in
    the cyclic order of their positions) left out by some longest run that increases
    cyclically: over every cut ``k`` whose run is longest, the elements not on every
    longest run starting at ``k``.

    ``group`` (n,) int: elements with one group id share a source point (they are
    consecutive), so at most one of them lies on a run: in each cut they are taken in
    falling order of their values, and those of the cut's own group are left out.
    """
    n = len(x)
    lengths = np.zeros(n, dtype=np.int64)
    marks = np.zeros((n, n), dtype=np.bool_)
    rel = np.empty(n)
    valid = np.empty(n, dtype=np.bool_)
    idx = np.empty(n, dtype=np.int64)
    for k in range(n):
        for p in range(n):  # position p of the cut at k holds element (k + p) % n
            e = (k + p) % n
            idx[p] = e
            d = x[e] - x[k]
            rel[p] = d - np.floor(d)
        p = 1
        while p < n:  # each group after the cut's: values falling (insertion sort)
            q = p
            while q + 1 < n and group[idx[q + 1]] == group[idx[p]]:
                q += 1
            for a in range(p + 1, q + 1):
                r, e = rel[a], idx[a]
                b = a - 1
                while b >= p and rel[b] < r:
                    rel[b + 1], idx[b + 1] = rel[b], idx[b]
                    b -= 1
                rel[b + 1], idx[b + 1] = r, e
            p = q + 1
        for p in range(n):  # the cut's target and source points are its own
            valid[p] = p == 0 or (rel[p] > 0.0 and group[idx[p]] != group[k])
        row = np.zeros(n, dtype=np.bool_)
        lengths[k] = _left_out(rel, valid, row)
        for p in range(n):
            marks[k, idx[p]] = row[p]
    best = 0
    for k in range(n):
        best = max(best, lengths[k])
    out = np.zeros(n, dtype=np.bool_)
    for k in range(n):
        if lengths[k] == best:
            for i in range(n):
                out[i] |= marks[k, i]
    return out
