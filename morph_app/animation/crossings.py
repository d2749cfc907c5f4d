"""Self-crossings of a plane polyline, found with a uniform grid (issue 21).

Every segment is entered in the grid cells its bounding box covers; only segments sharing a
cell are tested, and a pair is tested in one cell only — the cell holding the lower-left
corner of the overlap of the two boxes — so no pair is reported twice. The cell size is the
mean segment length, enlarged so that there are at most ``4 N`` cells: for curves whose
segments are of similar length the work is near ``O(N + K)`` for ``K`` crossings, against
the ``N² / 2`` tests of all pairs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError
from ..core.kernel_cache import njit

__all__ = ["Crossing", "self_crossings", "in_between_crossings", "MAX_POINTS"]

# More points than this are refused (a frame of an export has a few thousand).
MAX_POINTS = 5_000_000
_CELLS_PER_SEGMENT = 4


@dataclass(frozen=True)
class Crossing:
    """Two segments of a polyline that meet (other than at a shared end).

    Attributes
    ----------
    i, j : int
        Segment indices, ``i < j``; segment ``k`` runs from point ``k`` to point ``k + 1``
        (for a closed curve, segment ``N − 1`` from the last point back to the first).
    point : (2,) array
        Where they meet (the middle of the overlap when they run along each other).
    """

    i: int
    j: int
    point: np.ndarray


# -- kernels -----------------------------------------------------------------------------
@njit(cache=True, nogil=True)
def _orient(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@njit(cache=True, nogil=True)
def _meet(p, q, r, s, out):
    """Whether segments pq and rs meet; writes the meeting point into ``out`` (2,)."""
    o1 = _orient(p[0], p[1], q[0], q[1], r[0], r[1])
    o2 = _orient(p[0], p[1], q[0], q[1], s[0], s[1])
    o3 = _orient(r[0], r[1], s[0], s[1], p[0], p[1])
    o4 = _orient(r[0], r[1], s[0], s[1], q[0], q[1])
    if (o1 > 0 and o2 > 0) or (o1 < 0 and o2 < 0) or (o3 > 0 and o4 > 0) or (o3 < 0 and o4 < 0):
        return False
    if o1 == 0 and o2 == 0:
        # collinear: overlap of the projections on the longer axis
        ax = 0 if abs(q[0] - p[0]) + abs(s[0] - r[0]) >= abs(q[1] - p[1]) + abs(s[1] - r[1]) \
            else 1
        lo1, hi1 = min(p[ax], q[ax]), max(p[ax], q[ax])
        lo2, hi2 = min(r[ax], s[ax]), max(r[ax], s[ax])
        lo, hi = max(lo1, lo2), min(hi1, hi2)
        if lo > hi:
            return False
        mid = 0.5 * (lo + hi)
        # the point of pq at coordinate ``mid`` along the axis
        den = q[ax] - p[ax]
        u = 0.0 if den == 0 else (mid - p[ax]) / den
        out[0] = p[0] + u * (q[0] - p[0])
        out[1] = p[1] + u * (q[1] - p[1])
        return True
    den = o3 - o4
    u = 0.0 if den == 0 else o3 / den
    out[0] = p[0] + u * (q[0] - p[0])
    out[1] = p[1] + u * (q[1] - p[1])
    return True


@njit(cache=True, nogil=True)
def _adjacent_overlap(p, q, s):
    """Adjacent segments pq, qs fold back onto each other (more than the shared point q)."""
    if _orient(p[0], p[1], q[0], q[1], s[0], s[1]) != 0:
        return False
    return (p[0] - q[0]) * (s[0] - q[0]) + (p[1] - q[1]) * (s[1] - q[1]) > 0


@njit(cache=True, nogil=True)
def _crossing_kernel(a, b, closed, x0, y0, cell, nx, ny, out_ij, out_pt):
    """Fill ``out_ij`` (K, 2) and ``out_pt`` (K, 2) with crossings; return their count.

    With ``len(out_ij) == 0`` only counts. ``a``, ``b``: (M, 2) segment starts and ends.
    """
    m = a.shape[0]
    cx0 = np.empty(m, np.int64)
    cx1 = np.empty(m, np.int64)
    cy0 = np.empty(m, np.int64)
    cy1 = np.empty(m, np.int64)
    count = np.zeros(nx * ny + 1, np.int64)
    for k in range(m):
        cx0[k] = min(int((min(a[k, 0], b[k, 0]) - x0) / cell), nx - 1)
        cx1[k] = min(int((max(a[k, 0], b[k, 0]) - x0) / cell), nx - 1)
        cy0[k] = min(int((min(a[k, 1], b[k, 1]) - y0) / cell), ny - 1)
        cy1[k] = min(int((max(a[k, 1], b[k, 1]) - y0) / cell), ny - 1)
        for gx in range(cx0[k], cx1[k] + 1):
            for gy in range(cy0[k], cy1[k] + 1):
                count[gx * ny + gy + 1] += 1
    for c in range(nx * ny):
        count[c + 1] += count[c]
    fill = count[:-1].copy()
    members = np.empty(count[-1], np.int64)
    for k in range(m):
        for gx in range(cx0[k], cx1[k] + 1):
            for gy in range(cy0[k], cy1[k] + 1):
                c = gx * ny + gy
                members[fill[c]] = k
                fill[c] += 1
    pt = np.empty(2)
    found = 0
    cap = out_ij.shape[0]
    for c in range(nx * ny):
        gx, gy = c // ny, c % ny
        for u in range(count[c], count[c + 1]):
            i = members[u]
            for v in range(u + 1, count[c + 1]):
                j = members[v]
                lo, hi = min(i, j), max(i, j)
                # the pair is tested in the cell of its boxes' overlap's lower-left corner
                if max(cx0[i], cx0[j]) != gx or max(cy0[i], cy0[j]) != gy:
                    continue
                if max(cx0[i], cx0[j]) > min(cx1[i], cx1[j]):
                    continue
                if max(cy0[i], cy0[j]) > min(cy1[i], cy1[j]):
                    continue
                adjacent = hi == lo + 1 or (closed and lo == 0 and hi == m - 1)
                if adjacent:
                    if hi == lo + 1:
                        hit = _adjacent_overlap(a[lo], b[lo], b[hi])
                        shared = b[lo]
                    else:
                        hit = _adjacent_overlap(a[hi], b[hi], b[lo])
                        shared = b[hi]
                    if hit:
                        pt[0], pt[1] = shared[0], shared[1]
                else:
                    hit = _meet(a[lo], b[lo], a[hi], b[hi], pt)
                if not hit:
                    continue
                if found < cap:
                    out_ij[found, 0], out_ij[found, 1] = lo, hi
                    out_pt[found, 0], out_pt[found, 1] = pt[0], pt[1]
                found += 1
    return found


# -- wrapper -----------------------------------------------------------------------------
def _as_points(points) -> np.ndarray:
    try:
        pts = np.array(points, dtype=float)
    except (TypeError, ValueError):
        raise InputError("points must be an (N, 2) array of numbers") from None
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError(f"self-crossings are found for plane curves: points must be (N, 2), "
                         f"got shape {pts.shape}")
    if len(pts) > MAX_POINTS:
        raise InputError(f"at most {MAX_POINTS} points, got {len(pts)}")
    if not np.all(np.isfinite(pts)):
        raise InputError("points must be finite (no NaN or infinity)")
    return pts


@dataclass(frozen=True)
class _Segments:
    """The polyline's segments of nonzero length and where each sits in the input.

    ``start``, ``end``: (M, 2) arrays; ``original``: (M,) index of each segment among the
    input's segments (repeated points make zero-length segments, which are skipped).
    """

    start: np.ndarray
    end: np.ndarray
    original: np.ndarray


def _segments(pts: np.ndarray, closed: bool) -> _Segments:
    n = len(pts)
    keep = np.ones(n, dtype=bool)
    keep[1:] = np.any(pts[1:] != pts[:-1], axis=1)
    idx = np.flatnonzero(keep)
    stop = n  # one past the last input point that belongs to the last kept point's run
    if closed:
        while len(idx) > 1 and np.array_equal(pts[idx[-1]], pts[0]):
            stop = idx[-1]
            idx = idx[:-1]  # a closing run that repeats the first point
    q = pts[idx]
    # segment t leaves the last copy of point t: input segment (next run's start) − 1
    run_end = np.append(idx[1:], stop) - 1
    if closed and len(q) > 2:
        return _Segments(np.ascontiguousarray(q), np.ascontiguousarray(np.roll(q, -1, axis=0)),
                         run_end)
    return _Segments(np.ascontiguousarray(q[:-1]), np.ascontiguousarray(q[1:]), run_end[:-1])


def _grid(a: np.ndarray, b: np.ndarray):
    lo = np.minimum(a.min(axis=0), b.min(axis=0))
    hi = np.maximum(a.max(axis=0), b.max(axis=0))
    extent = np.maximum(hi - lo, 1e-300)
    m = len(a)
    mean_len = float(np.mean(np.linalg.norm(b - a, axis=1)))
    # at most _CELLS_PER_SEGMENT · m cells, and a cell no smaller than a mean segment
    cell = max(mean_len, float(np.sqrt(extent[0] * extent[1] / (_CELLS_PER_SEGMENT * m))),
               float(extent.max()) / (_CELLS_PER_SEGMENT * m), 1e-300)
    nx = int(min(np.floor(extent[0] / cell) + 1, _CELLS_PER_SEGMENT * m))
    ny = int(min(np.floor(extent[1] / cell) + 1, _CELLS_PER_SEGMENT * m))
    return float(lo[0]), float(lo[1]), cell, max(nx, 1), max(ny, 1)


def self_crossings(points, closed: bool = False) -> list[Crossing]:
    """Pairs of segments of a plane polyline that cross or touch.

    Segments that share an end point (neighbours, and the closing segment with the first
    for a closed curve) meet there by construction and are reported only when they fold
    back onto each other (a cusp retracing itself). Any other two segments that have a
    point in common are a crossing. Repeated consecutive points are one point (their
    zero-length segments are never reported).

    Parameters
    ----------
    points : (N, 2) array_like
        The polyline (a frame of a morph, for instance).
    closed : bool
        Whether the last point joins the first.

    Returns
    -------
    list of Crossing
        Sorted by ``(i, j)``; empty when the polyline is simple.

    Examples
    --------
    >>> eight = [[0, 0], [1, 1], [1, 0], [0, 1]]
    >>> [(c.i, c.j) for c in self_crossings(eight, closed=True)]
    [(0, 2)]
    >>> self_crossings([[0, 0], [1, 0], [1, 1], [0, 1]], closed=True)
    []
    """
    pts = _as_points(points)
    if not isinstance(closed, bool | np.bool_):
        raise InputError(f"closed must be True or False, got {closed!r}")
    if len(pts) < 3:
        return []
    seg = _segments(pts, bool(closed))
    a, b = seg.start, seg.end
    if len(a) < 2:
        return []
    closed_loop = bool(closed) and len(a) > 2
    x0, y0, cell, nx, ny = _grid(a, b)
    n = _crossing_kernel(a, b, closed_loop, x0, y0, cell, nx, ny, np.zeros((0, 2), np.int64),
                         np.zeros((0, 2)))
    ij = np.zeros((n, 2), np.int64)
    at = np.zeros((n, 2))
    if n:
        _crossing_kernel(a, b, closed_loop, x0, y0, cell, nx, ny, ij, at)
    ij = seg.original[ij]
    order = np.lexsort((ij[:, 1], ij[:, 0]))
    return [Crossing(i=int(ij[k, 0]), j=int(ij[k, 1]), point=at[k].copy()) for k in order]


def in_between_crossings(frames, closed: bool = False) -> dict[int, list[Crossing]]:
    """The in-between frames of a morph that cross themselves while neither key does.

    Parameters
    ----------
    frames : (F, N, 2) array_like
        A path (``MatchResult.path``): frame 0 the source, the last the target.
    closed : bool

    Returns
    -------
    dict
        Frame index → its crossings, for the frames ``1 … F − 2`` that cross; empty when
        none does or when a key frame crosses itself already (then the crossing is the
        user's drawing, not the morph's doing).
    """
    arr = np.asarray(frames, dtype=float)
    if arr.ndim != 3 or arr.shape[2] != 2:
        raise InputError(f"frames must be an (F, N, 2) array, got shape {arr.shape}")
    if len(arr) < 3 or self_crossings(arr[0], closed) or self_crossings(arr[-1], closed):
        return {}
    out = {}
    for f in range(1, len(arr) - 1):
        found = self_crossings(arr[f], closed)
        if found:
            out[f] = found
    return out
