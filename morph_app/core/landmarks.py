"""Landmark (feature point) terms of the functional (paper eq. 21, Remarks 9, 16, 17, §2.4)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .errors import InputError
from .options import LandmarkKind  # defined once, with the other choices

__all__ = ["LandmarkKind", "LandmarkTerm", "as_landmark_array", "circle_residual",
           "crossing_pairs", "landmark_label", "pairs_to_move"]


@dataclass(frozen=True)
class LandmarkTerm:
    """The feature term: pairs, weight and kind.

    Attributes
    ----------
    s0, s1 : (L,) arrays
        Source and target reference parameters of each pair.
    lam : float
        Weight λ ≥ 0 (on unit-length curves, docs/design.md §2).
    kind : LandmarkKind
    symmetric : bool
        Add the mirrored term of §2.4: dist(φ⁻¹(s1), s0)² (or the point version on c0).
    circular : bool
        Parameters live on the circle (closed curves): residuals wrap.
    """

    s0: np.ndarray
    s1: np.ndarray
    lam: float = 0.0
    kind: LandmarkKind = LandmarkKind.PARAMETER
    symmetric: bool = False
    circular: bool = False

    @property
    def count(self) -> int:
        return len(self.s0)

    @property
    def active(self) -> bool:
        return self.count > 0 and self.lam > 0.0


def as_landmark_array(landmarks) -> np.ndarray:
    """Validate landmark pairs and return an ``(L, 2)`` float array."""
    if landmarks is None:
        return np.zeros((0, 2))
    try:
        arr = np.array(landmarks, dtype=float)
    except (TypeError, ValueError):
        raise InputError("landmarks must be a list of (s0, s1) number pairs") from None
    if arr.size == 0:
        return np.zeros((0, 2))
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InputError(f"landmarks must be (s0, s1) pairs; got an array of shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError("landmark parameters must be finite numbers")
    bad = np.argwhere((arr < 0.0) | (arr > 1.0))
    if len(bad):
        i, j = bad[0]
        raise InputError(
            f"landmark {i + 1} has {'s0' if j == 0 else 's1'} = {arr[i, j]:g}, "
            "outside the reference parameter range [0, 1]"
        )
    return arr


def circle_residual(x, y):
    """Signed distance from ``y`` to ``x`` on the circle of circumference 1, in [-0.5, 0.5)."""
    return np.mod(np.asarray(x) - np.asarray(y) + 0.5, 1.0) - 0.5


def crossing_pairs(pairs: np.ndarray, closed: bool = False) -> list[tuple[int, int]]:
    """Index pairs (i, j) of landmark pairs that cross: no increasing φ honours both.

    For open curves, pairs cross when ``s0`` and ``s1`` are ordered differently (or one of
    them ties and the other does not). For closed curves, one source point cannot go to two
    target points nor two to one, and the pairs must appear in the same cyclic order on both
    curves.

    Parameters
    ----------
    pairs : (L, 2) array_like
        ``(s0, s1)`` landmark pairs.
    closed : bool
        Parameters live on the circle.

    Returns
    -------
    list of (int, int)
        ``i < j``. Open curves: in ``(i, j)`` lexicographic order. Closed curves: the tied
        pairs in that order, then the pairs out of cyclic order, in the order of their
        positions ``(a, b)`` along the source (sorted by ``s0``).

    Notes
    -----
    O(L²) time, vectorised in row blocks of about a million pairs, so memory stays bounded
    apart from the answer itself.
    """
    pairs = np.asarray(pairs, dtype=float).reshape(-1, 2)
    n = len(pairs)
    s0, s1 = pairs[:, 0], pairs[:, 1]
    out: list[tuple[int, int]] = []
    if n < 2:
        return out
    order = np.argsort(s0, kind="stable")
    if _in_strict_order(s0[order], s1[order], closed):
        return out  # the usual case, in O(L log L): nothing ties, nothing crosses
    if not closed:
        for rows, i, j in _upper_blocks(n):
            d0 = s0[j] - s0[i]
            d1 = s1[j] - s1[i]
            hit = (d0 * d1 < 0) | ((d0 == 0) != (d1 == 0))
            _append_hits(out, rows, i, j, hit)
        return out
    for rows, i, j in _upper_blocks(n):
        _append_hits(out, rows, i, j, _tied_alone(pairs, i, j))
    if n < 3:
        return out  # two distinct pairs on a circle are always in cyclic order
    # rotate so the first landmark's target is the origin; then s1 must increase
    rel = np.mod(s1[order] - s1[order[0]], 1.0)
    # positions a < b along the source, from 1 (position 0 is the cut)
    for _rows, a, b in _upper_blocks(n - 1):
        a, b = a + 1, b + 1
        oa, ob = order[a], order[b]
        lo, hi = np.minimum(oa, ob), np.maximum(oa, ob)
        hit = ((b > a) & (rel[b] <= rel[a]) & (rel[a] > 0) & (rel[b] > 0)
               & ~_tied_alone(pairs, lo, hi))  # a tied pair is listed once, above
        keep = np.nonzero(hit)
        out.extend(zip(lo[keep].tolist(), hi[keep].tolist(), strict=True))
    return out


def pairs_to_move(pairs, closed: bool = False) -> np.ndarray:
    """Which landmark pairs to move so that none cross: the fewest moves, with no favourite.

    :func:`crossing_pairs` names every crossing pair; one pair dragged past twenty others
    crosses all twenty, and on closed curves the pairs out of cyclic order depend on where
    the circle is cut. A pair is to move here when some largest set of pairs in order
    (cyclic order on closed curves) leaves it out: the dragged pair alone, both of two
    swapped pairs, all three of three pairs in the wrong cyclic order. Pairs that share a
    point on one curve but not on the other conflict like crossing pairs; equal pairs are
    one pair.

    Parameters
    ----------
    pairs : (L, 2) array_like
        ``(s0, s1)`` landmark pairs.
    closed : bool
        Parameters live on the circle.

    Returns
    -------
    (L,) bool array
        True where the pair is to move; all False exactly when :func:`crossing_pairs` is
        empty.

    Notes
    -----
    Longest strictly increasing runs (patience sorting), O(L log L) on open curves and
    O(L² log L) on closed ones (every cut of the circle), in numba kernels
    (``core/order_kernels.py``) that load only when something crosses.

    Examples
    --------
    >>> pairs_to_move([(0.1, 0.5), (0.2, 0.6), (0.3, 0.1), (0.4, 0.7)]).tolist()
    [False, False, True, False]
    """
    pairs = np.asarray(pairs, dtype=float).reshape(-1, 2)
    n = len(pairs)
    out = np.zeros(n, dtype=bool)
    if n < 2:
        return out
    order = np.argsort(pairs[:, 0], kind="stable")
    if _in_strict_order(pairs[order, 0], pairs[order, 1], closed):
        return out
    from .order_kernels import to_move_cyclic, to_move_linear

    # equal pairs are one pair; sorted by s0, then s1 falling, two pairs at one source
    # point never lie on one increasing run
    uniq, inverse = np.unique(pairs, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    by_source = np.lexsort((-uniq[:, 1], uniq[:, 0]))
    s1 = np.ascontiguousarray(uniq[by_source, 1])
    marks = np.empty(len(uniq), dtype=bool)
    if closed:
        s0 = uniq[by_source, 0]
        group = np.cumsum(np.r_[0, np.diff(s0) != 0]).astype(np.int64)
        marks[by_source] = to_move_cyclic(s1, group)
    else:
        marks[by_source] = to_move_linear(s1)
    return marks[inverse]


def _in_strict_order(s0: np.ndarray, s1: np.ndarray, closed: bool) -> bool:
    """Pairs sorted by ``s0``: both parameters strictly increase (cyclically for ``s1`` on
    closed curves, from the first pair's target). Then no two pairs tie or cross."""
    if not np.all(np.diff(s0) > 0):
        return False
    if not closed:
        return bool(np.all(np.diff(s1) > 0))
    rel = np.mod(s1 - s1[0], 1.0)
    return bool(np.all(rel[1:] > 0) and np.all(np.diff(rel[1:]) > 0))


_BLOCK_PAIRS = 1 << 20  # pairs examined at once by crossing_pairs


def _upper_blocks(n: int):
    """Index arrays ``(rows, i, j)`` covering every ``0 <= i < j < n`` in row-major order,
    a block of rows at a time: ``i`` is ``(r, 1)``, ``j`` is ``(1, n)`` (entries with
    ``j <= i`` are to be ignored) and ``rows`` is the block's ``(r,)`` row indices."""
    step = max(1, _BLOCK_PAIRS // max(n, 1))
    j = np.arange(n)[None, :]
    for first in range(0, n - 1, step):
        rows = np.arange(first, min(first + step, n - 1))
        yield rows, rows[:, None], j


def _append_hits(out: list, rows: np.ndarray, i: np.ndarray, j: np.ndarray,
                 hit: np.ndarray) -> None:
    """Append the ``(i, j)``, ``i < j``, where ``hit`` (r, n) is true, row by row."""
    r, c = np.nonzero(hit & (j > i))
    out.extend(zip(rows[r].tolist(), c.tolist(), strict=True))


def _tied_alone(pairs: np.ndarray, i, j) -> np.ndarray:
    """Pairs ``i`` and ``j`` share a source parameter but not the target one, or the
    reverse (broadcast over index arrays)."""
    return (pairs[i, 0] == pairs[j, 0]) != (pairs[i, 1] == pairs[j, 1])


def landmark_label(i: int) -> str:
    """Label of pair ``i``: 0 → 'a', 25 → 'z', 26 → 'aa', 27 → 'ab', … (like spreadsheet
    columns); the app, its exports and the audit's table all name pairs this way."""
    i = int(i)
    if i < 0:
        raise InputError(f"landmark index must be >= 0, got {i}")
    return _label(i)


@lru_cache(maxsize=4096)  # the views ask for a thousand pairs' names at every edit
def _label(i: int) -> str:
    out = ""
    i += 1
    while i:
        i, r = divmod(i - 1, 26)
        out = chr(ord("a") + r) + out
    return out
