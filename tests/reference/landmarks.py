"""The landmark checks by plain loops: the references of :mod:`morph_app.core.landmarks`
(crossing pairs by the double loop it replaced; the pairs to move by trying every subset)."""

from __future__ import annotations

import itertools

import numpy as np

from morph_app.core.landmarks import crossing_pairs

__all__ = ["naive_crossing_pairs", "pairs_to_move_brute_force"]


def naive_crossing_pairs(pairs, closed=False):
    """The former pure-Python implementation, kept verbatim as the reference."""
    pairs = np.asarray(pairs, dtype=float).reshape(-1, 2)
    out = []
    n = len(pairs)
    if not closed:
        for i in range(n):
            for j in range(i + 1, n):
                d0 = pairs[j, 0] - pairs[i, 0]
                d1 = pairs[j, 1] - pairs[i, 1]
                if d0 * d1 < 0 or (d0 == 0) != (d1 == 0):
                    out.append((i, j))
        return out
    for i in range(n):
        for j in range(i + 1, n):
            if (pairs[i, 0] == pairs[j, 0]) != (pairs[i, 1] == pairs[j, 1]):
                out.append((i, j))
    if n < 3:
        return out
    order = np.argsort(pairs[:, 0], kind="stable")
    s1 = pairs[order, 1]
    rel = np.mod(s1 - s1[0], 1.0)
    for a in range(1, n):
        for b in range(a + 1, n):
            pair = tuple(sorted((int(order[a]), int(order[b]))))
            if rel[b] <= rel[a] and pair not in out and rel[a] > 0 and rel[b] > 0:
                out.append(pair)
    return out


def pairs_to_move_brute_force(pairs, closed):
    """Union of the complements of every largest subset that crossing_pairs accepts
    (equal pairs counted once: they are one pair)."""
    uniq, inverse = np.unique(pairs, axis=0, return_inverse=True)
    n = len(uniq)
    for size in range(n, 0, -1):
        best = [set(c) for c in itertools.combinations(range(n), size)
                if not crossing_pairs(uniq[list(c)], closed=closed)]
        if best:
            out = set(range(n)) - set.intersection(*best)
            break
    return {i for i, u in enumerate(inverse.reshape(-1).tolist()) if u in out}
