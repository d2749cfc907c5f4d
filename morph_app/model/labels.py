"""Label placement: each marker's label goes where it overlaps no marker and no other label.

Qt-free, in pixel coordinates (x right, y down): the views map their markers to pixels,
ask :func:`place_labels` where the text boxes go, and map back. Greedy in marker order:
every label tries spots around its marker, nearest first (right, then the other sides
and corners, then rings farther out); if all are taken it goes beyond every marker and
label, which is always free, so the result never overlaps.
"""

from __future__ import annotations

import math
import threading

import numpy as np

from ..core.errors import InputError
from ..core.kernel_cache import njit

__all__ = ["place_labels", "boxes_overlap", "LabelPlacer"]

_ANGLES = (0.0, 45.0, -45.0, 180.0, 135.0, -135.0, 90.0, -90.0)
_RINGS = 8


def boxes_overlap(a, b) -> bool:
    """Whether boxes ``(x, y, w, h)`` overlap (touching edges do not)."""
    return a[0] < b[0] + b[2] and b[0] < a[0] + a[2] and a[1] < b[1] + b[3] and \
        b[1] < a[1] + a[3]


def place_labels(points, sizes, marker_radius: float, gap: float = 2.0,
                 other_markers=None) -> np.ndarray:
    """Top-left corners of label boxes that overlap no marker and no other label.

    Parameters
    ----------
    points : (m, 2) array
        Marker centres in pixels.
    sizes : (m, 2) array
        Label widths and heights in pixels (> 0).
    marker_radius : float
        Half the marker size in pixels; a marker is the square of that half-width.
    gap : float
        Pixels between a label and what it must not touch.
    other_markers : (k, 2) array, optional
        Markers without a label of their own that no label may cover either.

    Returns
    -------
    (m, 2) array
        ``(x, y)`` of each label's top-left corner.
    """
    pts, sz, markers, r, gap = _checked(points, sizes, marker_radius, gap, other_markers)
    if len(pts) == 0:
        return np.zeros((0, 2))
    if len(pts) < KERNEL_FROM:
        if len(pts) >= WARM_FROM:
            _warm_kernel_in_background()
        return _place_python(pts, sz, markers, r, gap)
    return _place_kernel(pts, sz, markers, r, gap, _CANDIDATES)


class LabelPlacer:
    """:func:`place_labels` that remembers its last placement and updates it.

    An edit moves one marker or two among a thousand; the greedy rule's result changes
    only near them (and, for labels that found no room, by the edge they go beyond). The
    update re-places just the labels whose result can differ and gives exactly the
    placement from scratch (see :func:`_place_core`); anything else (another number of
    labels, another radius or gap, a first call) is placed from scratch.
    """

    def __init__(self):
        # (r, gap, markers, sizes, corners, choice, witness) of the last call
        self._last = None

    def reset(self) -> None:
        """Forget the last placement (the next one is from scratch)."""
        self._last = None

    def place(self, points, sizes, marker_radius: float, gap: float = 2.0,
              other_markers=None) -> np.ndarray:
        """The corners :func:`place_labels` gives for these arguments (same parameters).

        Returns
        -------
        (m, 2) array
            ``(x, y)`` of each label's top-left corner (a new array each call).
        """
        pts, sz, markers, r, gap = _checked(points, sizes, marker_radius, gap,
                                            other_markers)
        m = len(pts)
        if m < KERNEL_FROM:
            self._last = None
            return place_labels(pts, sz, r, gap=gap, other_markers=markers[m:])
        update = _update_of(self._last, pts, sz, markers, r, gap)
        if update is not None:
            corners, choice, witness = _place_witnessed(pts, sz, markers, r, gap,
                                                        _CANDIDATES, *update)
        else:
            none = np.zeros((0, 2))
            corners, choice, witness = _place_witnessed(pts, sz, markers, r, gap,
                                                        _CANDIDATES, none, none, none,
                                                        np.zeros(0, dtype=np.int64), True)
        self._last = (r, gap, markers, sz.copy(), corners, choice, witness)
        return corners.copy()


def _update_of(last, pts, sz, markers, r, gap):
    """The arguments of :func:`_place_witnessed` after its placement ``last`` (a
    :class:`LabelPlacer`'s; the witnesses of its spots renumbered to the boxes now, see
    :func:`_place_update`), or None where from scratch is better.

    Labels are matched to the last call's in order: by index when there are as many, else
    by their markers' positions (a pair deleted or added keeps the others where they were;
    their texts, named by index, may change). Past :data:`UPDATE_UP_TO` markers moved,
    new or gone, None.
    """
    if last is None or last[0] != r or last[1] != gap:
        return None
    old_markers, old_sz, old_corners, old_choice, old_witness = last[2:]
    m, m_old = len(pts), len(old_sz)
    if len(markers) - m != len(old_markers) - m_old:
        return None  # other markers came or went
    if m == m_old:
        if np.count_nonzero(np.any(old_markers != markers, axis=1)) > UPDATE_UP_TO:
            return None
        return (old_markers, old_sz, old_corners, old_choice, False, None, None, None,
                None, old_witness)
    src = _match_in_order(old_markers[:m_old], pts)
    kept = src >= 0
    gone = np.ones(m_old, dtype=bool)
    gone[src[kept]] = False
    if np.count_nonzero(~kept) + np.count_nonzero(gone) > UPDATE_UP_TO:
        return None
    al_markers = markers.copy()
    al_markers[:m][kept] = old_markers[src[kept]]
    al_markers[m:] = old_markers[m_old:]
    al_sz = sz.copy()
    al_sz[kept] = old_sz[src[kept]]
    al_corners = np.full((m, 2), np.nan)
    al_corners[kept] = old_corners[src[kept]]
    al_choice = np.full(m, -1, dtype=np.int64)
    al_choice[kept] = old_choice[src[kept]]
    gone_boxes = np.ascontiguousarray(np.hstack([old_corners[gone], old_sz[gone]]))
    # the witnesses name boxes (the markers, then the labels) by their index: renumbered,
    # those of markers and labels that went dropped (-1; index -1 is the last entry)
    n_old, now = len(old_markers), np.flatnonzero(kept)
    renumber = np.full(n_old + m_old + 1, -1, dtype=old_witness.dtype)
    renumber[src[kept]] = now
    renumber[m_old:n_old] = np.arange(m, len(markers))
    renumber[n_old + src[kept]] = len(markers) + now
    al_witness = np.full((m, old_witness.shape[1]), -1, dtype=old_witness.dtype)
    al_witness[kept] = renumber[old_witness[src[kept]]]
    return (al_markers, al_sz, al_corners, al_choice, False, ~kept,
            np.ascontiguousarray(old_markers[:m_old][gone]), gone_boxes,
            np.ascontiguousarray(old_choice[gone]), al_witness)


def _match_in_order(old: np.ndarray, new: np.ndarray) -> np.ndarray:
    """For each new point, the index of an old point at exactly the same place (-1:
    none), increasing along the new points (the labels keep their order).

    The common start and end are matched as arrays (a pair deleted or added leaves the
    rest in place); the points between, one by one.
    """
    m, m_old = len(new), len(old)
    k = min(m, m_old)
    same = np.all(old[:k] == new[:k], axis=1)
    a = k if same.all() else int(np.argmin(same))
    same = np.all(old[m_old - k:][::-1] == new[m - k:][::-1], axis=1)[:k - a]
    b = len(same) if same.all() else int(np.argmin(same))  # the common end's length
    src = np.full(m, -1, dtype=np.int64)
    src[:a] = np.arange(a)
    src[m - b:] = np.arange(m_old - b, m_old)
    at: dict[tuple[float, float], list[int]] = {}
    for j, key in enumerate(map(tuple, old[a:m_old - b].tolist()), start=a):
        at.setdefault(key, []).append(j)
    last = a - 1
    for i, key in enumerate(map(tuple, new[a:m - b].tolist()), start=a):
        for j in at.get(key, ()):
            if j > last:
                src[i] = last = j
                break
    return src


def _checked(points, sizes, marker_radius, gap, other_markers):
    """The arguments of :func:`place_labels` as contiguous float arrays, checked:
    ``(points, sizes, markers, r, gap)`` where ``markers`` are the points, then the others."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    sz = np.asarray(sizes, dtype=float).reshape(-1, 2)
    if len(pts) != len(sz):
        raise InputError(f"{len(pts)} markers but {len(sz)} label sizes")
    if not (np.all(np.isfinite(pts)) and np.all(np.isfinite(sz)) and np.all(sz > 0)):
        raise InputError("marker positions must be finite and label sizes positive")
    others = np.zeros((0, 2)) if other_markers is None else \
        np.asarray(other_markers, dtype=float).reshape(-1, 2)
    if not np.all(np.isfinite(others)):
        raise InputError("marker positions must be finite and label sizes positive")
    r, gap = float(marker_radius), float(gap)
    if not (math.isfinite(r) and math.isfinite(gap)):
        raise InputError("the marker radius and the gap must be finite")
    markers = np.ascontiguousarray(np.vstack([pts, others]))
    return np.ascontiguousarray(pts), np.ascontiguousarray(sz), markers, r, gap


#: :class:`LabelPlacer` updates its last placement when at most this many markers moved
#: (an edit moves one or two; a pan or zoom moves them all: then from scratch is quicker)
UPDATE_UP_TO = 32
#: from this many labels the compiled kernel places them (below, plain Python is as quick
#: and spares the UI process numba's start-up, ~1-2 s the first time in a process)
KERNEL_FROM = 64
#: from this many labels the kernel is loaded in a background thread, ready when needed
WARM_FROM = 16
_warm_lock = threading.Lock()
_warm_started = False


def _warm_kernel_in_background() -> None:
    global _warm_started
    with _warm_lock:
        if _warm_started:
            return
        _warm_started = True

    def warm():
        one = np.zeros((1, 2))
        _place_kernel(one, np.ones((1, 2)), one.copy(), 1.0, 1.0, _CANDIDATES)

    threading.Thread(target=warm, daemon=True, name="morph-app-label-kernel").start()


def _candidates(px, py, w, h, r, gap):
    """Top-left corners around the marker at ``(px, py)``, nearest rings first."""
    for ring in range(_RINGS):
        d = r + gap + ring * (h + gap)
        for deg in _ANGLES:
            a = math.radians(deg)
            ux, uy = math.cos(a), -math.sin(a)  # y down: 45° is up and right
            # step d from the marker, then put the box on that side of the point
            sx = 0.0 if abs(ux) < 1e-9 else math.copysign(1.0, ux)
            sy = 0.0 if abs(uy) < 1e-9 else math.copysign(1.0, uy)
            cx = px + ux * d + sx * w / 2
            cy = py + uy * d + sy * h / 2
            yield cx - w / 2, cy - h / 2


class _Grid:
    """Boxes bucketed by square cells, so a query looks only at boxes nearby."""

    def __init__(self, cell: float):
        self.cell = cell
        self.cells: dict[tuple[int, int], list[tuple]] = {}
        self.right = -math.inf

    def _keys(self, box):
        c = self.cell
        for i in range(math.floor(box[0] / c), math.floor((box[0] + box[2]) / c) + 1):
            for j in range(math.floor(box[1] / c), math.floor((box[1] + box[3]) / c) + 1):
                yield i, j

    def add(self, box) -> None:
        for k in self._keys(box):
            self.cells.setdefault(k, []).append(box)
        self.right = max(self.right, box[0] + box[2])

    def hits(self, box) -> bool:
        return any(boxes_overlap(box, o) for k in self._keys(box)
                   for o in self.cells.get(k, ()))


def _place_python(pts, sz, markers, r, gap) -> np.ndarray:
    """The greedy placement in plain Python (a few labels): the kernel's result exactly."""
    grid = _Grid(cell=max(4.0 * r, float(sz.max(initial=1.0)), 8.0))
    # a little margin around every obstacle, so "no overlap" holds after rounding to pixels
    for x, y in markers.tolist():
        grid.add((x - r - gap / 2, y - r - gap / 2, 2 * r + gap, 2 * r + gap))
    out = np.zeros_like(pts)
    for i, ((px, py), (w, h)) in enumerate(zip(pts.tolist(), sz.tolist(), strict=True)):
        spot = None
        for x, y in _candidates(px, py, w, h, r, gap):
            if not grid.hits((x, y, w, h)):
                spot = (x, y, w, h)
                break
        if spot is None:  # everything near is taken: to the right of all of it
            spot = (grid.right + gap, py - h / 2, w, h)
        grid.add((spot[0] - gap / 2, spot[1] - gap / 2, w + gap, h + gap))
        out[i] = spot[:2]
    return out


# unit directions of the candidate spots, in the order they are tried (y down)
_CANDIDATES = np.array([[math.cos(math.radians(d)), -math.sin(math.radians(d))]
                        for d in _ANGLES])
# an update searches again for a label when more than this many boxes that went overlap
# its spots, and for every label once this many boxes near the markers changed (the
# search is then the quicker test; it is always right)
_GONE_UP_TO = 4
_DIRTY_UP_TO = 256
# a grid of at most this many cells a side: far-away markers (a zoomed-in view maps them
# to huge pixel coordinates) make the cells larger, never the grid
_MAX_CELLS = 1024
# the strip right of the grid (see _place_update) has at most about this many cells
_MAX_STRIP_CELLS = 1 << 18


@njit(cache=True, nogil=True)
def _overlap(ax, ay, aw, ah, bx, by, bw, bh) -> bool:
    return ax < bx + bw and bx < ax + aw and ay < by + bh and by < ay + ah


@njit(cache=True, nogil=True)
def _place_kernel(pts, sz, markers, r, gap, dirs):
    """The greedy placement of :func:`place_labels`, with a uniform grid of the boxes.

    The same spots are tried in the same order as the plain description (the grid only
    skips boxes that are far away), so the result is exactly that of the greedy rule;
    ``tests/model/test_labels_kernel.py`` checks it against a naive reference.
    """
    none = np.zeros((0, 2))
    corners, _choice, _witness = _place_update(
        pts, sz, markers, r, gap, dirs, none, none, none, np.zeros(0, dtype=np.int64), True,
        np.zeros(pts.shape[0], dtype=np.bool_), none, np.zeros((0, 4)),
        np.zeros(0, dtype=np.int64), np.zeros((0, _RINGS * dirs.shape[0]), dtype=np.int32))
    return corners


def _place_core(pts, sz, markers, r, gap, dirs, old_markers, old_sz, old_corners,
                old_choice, full, fresh=None, gone_markers=None, gone_boxes=None,
                gone_choice=None):
    """:func:`_place_update`'s corners and spots, with no new and no gone labels unless
    given (and no witnesses)."""
    corners, choice, _witness = _place_witnessed(
        pts, sz, markers, r, gap, dirs, old_markers, old_sz, old_corners, old_choice, full,
        fresh, gone_markers, gone_boxes, gone_choice)
    return corners, choice


def _place_witnessed(pts, sz, markers, r, gap, dirs, old_markers, old_sz, old_corners,
                     old_choice, full, fresh=None, gone_markers=None, gone_boxes=None,
                     gone_choice=None, old_witness=None):
    """:func:`_place_update` with no new and no gone labels, and no witnesses, unless
    given."""
    m = len(pts)
    n_spots = _RINGS * len(dirs)
    if old_witness is None or full:
        old_witness = np.full((0 if full else m, n_spots), -1, dtype=np.int32)
    return _place_update(
        pts, sz, markers, r, gap, dirs, old_markers, old_sz, old_corners, old_choice,
        full, np.zeros(m, dtype=np.bool_) if fresh is None else fresh,
        np.zeros((0, 2)) if gone_markers is None else gone_markers,
        np.zeros((0, 4)) if gone_boxes is None else gone_boxes,
        np.zeros(0, dtype=np.int64) if gone_choice is None else gone_choice,
        np.ascontiguousarray(old_witness, dtype=np.int32))


@njit(cache=True, nogil=True)
def _place_update(pts, sz, markers, r, gap, dirs, old_markers, old_sz, old_corners,
                  old_choice, full, fresh, gone_markers, gone_boxes, gone_choice,
                  old_witness):
    """The greedy placement, from scratch (``full``) or as an update of a previous one.

    Returns the corners ``(m, 2)``, for each label the index of the spot it took
    (``ring * len(dirs) + direction``; -1: beyond everything), and the witnesses
    ``(m, n_spots)``: for each spot a label tried and found taken, a box that overlapped
    it (-1 for the others). An update takes the previous
    placement (``old_*``: the markers, sizes, corners and spots of the same labels) and
    searches again only for a label whose result can differ: its marker or size changed,
    a box that appeared (a marker or an earlier label where it is now) overlaps the spot
    it took, or a box that went (where it was) overlapped a spot it tried before and that
    spot is free now. Otherwise every spot it tried is still blocked and the one it took
    still free, so the greedy rule gives it the same spot again (a label beyond everything
    goes beyond the right edge of what lies before it, as now); an update is therefore
    exactly the placement from scratch.

    A label searched again first asks its last witnesses (``old_witness``, renumbered to
    the boxes now): a witness that is a box before the label and overlaps the spot where
    it is now proves the spot taken without a look at the grid. A crowded view's labels
    try many spots (those that found no room, all of them), and a pair deleted renames
    every later label, so most of them are searched again; the witnesses make that
    search a few comparisons a spot. A witness never decides a spot free: the result is
    the greedy rule's.
    """
    m = pts.shape[0]
    n_dirs = dirs.shape[0]
    n_spots = _RINGS * n_dirs
    n_markers = markers.shape[0]
    n_boxes = n_markers + m
    bx = np.empty(n_boxes)
    by = np.empty(n_boxes)
    bw = np.empty(n_boxes)
    bh = np.empty(n_boxes)
    wmax = 1.0
    hmax = 1.0
    for i in range(m):
        wmax = max(wmax, sz[i, 0])
        hmax = max(hmax, sz[i, 1])
    reach = r + gap + (_RINGS - 1) * (hmax + gap) + 2.0 * (wmax + hmax + gap) + 1.0
    x0 = markers[0, 0]
    x1 = x0
    y0 = markers[0, 1]
    y1 = y0
    for k in range(n_markers):
        x0 = min(x0, markers[k, 0])
        x1 = max(x1, markers[k, 0])
        y0 = min(y0, markers[k, 1])
        y1 = max(y1, markers[k, 1])
    x0 -= reach
    y0 -= reach
    x1 += reach
    y1 += reach
    base = max(4.0 * r, wmax, hmax, 8.0)
    cx = max(base, (x1 - x0) / _MAX_CELLS)
    cy = max(base, (y1 - y0) / _MAX_CELLS)
    nx = int((x1 - x0) / cx) + 1
    ny = int((y1 - y0) / cy) + 1
    # right of the grid, a strip of wider cells for the labels put beyond everything:
    # each goes right of all before it, so together they reach about as far as their
    # widths add up (a crowded view puts most labels there; as boxes outside the grid,
    # checked one by one, every spot near the right edge looked at all of them)
    span = 4.0 * (wmax + gap) + 64.0
    for i in range(m):
        w_i = sz[i, 0]
        if not full and not fresh[i]:
            w_i = max(w_i, old_sz[i, 0])
        span += 1.5 * (w_i + 2.0 * gap)
    cxs = max(base, span / _MAX_CELLS, span * ny / _MAX_STRIP_CELLS)
    nxs = int(span / cxs) + 1
    grid = np.array([x0, y0, cx, cy, x0 + nx * cx, cxs])
    head = np.full((nx + nxs) * ny, -1, dtype=np.int64)
    # each box lies in at most 3 x 3 cells (no box is more than twice a cell wide); an
    # update adds a box again where it moved (the old entries then look at the box where
    # it is now: a wasted test, never a wrong one)
    cap = 9 * (n_boxes + m) + 9
    entry_box = np.empty(cap, dtype=np.int64)
    entry_next = np.empty(cap, dtype=np.int64)
    # boxes outside the grid and its strip are checked one by one
    outside = np.empty(n_boxes + m, dtype=np.int64)
    # entries, boxes outside; the grid's columns (then the strip's too) and rows
    state = np.array([0, 0, nx, ny, nx + nxs], dtype=np.int64)
    bounds = np.array([np.inf])  # left of the boxes outside
    out = np.empty((m, 2))
    choice = np.empty(m, dtype=np.int64)
    witness = np.full((m, n_spots), -1, dtype=np.int32)
    half = gap / 2
    # the markers, with a little margin, as in the plain description
    for k in range(n_markers):
        bx[k] = markers[k, 0] - r - half
        by[k] = markers[k, 1] - r - half
        bw[k] = 2 * r + gap
        bh[k] = 2 * r + gap
        _add_box(k, bx, by, bw, bh, head, entry_box, entry_next, outside, state, bounds,
                 grid)
    # an update: the boxes that changed, in four lists (where they were, near and beyond
    # everything; where they are, near and beyond); the lists beyond are in increasing x
    # (each such label goes right of the one before it), so a label looks at their start
    dirty = np.empty((4, 2 * n_boxes + gone_markers.shape[0] + gone_boxes.shape[0] + 2, 4))
    n_dirty = np.zeros(4, dtype=np.int64)
    moved = np.zeros(m, dtype=np.bool_)
    grown = np.zeros(m, dtype=np.bool_)  # wider, its spots containing the old ones
    if not full:
        for k in range(n_markers):
            if k < m and fresh[k]:  # a new label's marker: it appeared
                moved[k] = True
                _add_dirty(dirty, n_dirty, 2, bx[k], by[k], bw[k], bh[k])
            elif old_markers[k, 0] != markers[k, 0] or old_markers[k, 1] != markers[k, 1]:
                if k < m:
                    moved[k] = True
                _add_dirty(dirty, n_dirty, 0, old_markers[k, 0] - r - half,
                           old_markers[k, 1] - r - half, 2 * r + gap, 2 * r + gap)
                _add_dirty(dirty, n_dirty, 2, bx[k], by[k], bw[k], bh[k])
        for g in range(gone_markers.shape[0]):  # the markers of labels that went
            _add_dirty(dirty, n_dirty, 0, gone_markers[g, 0] - r - half,
                       gone_markers[g, 1] - r - half, 2 * r + gap, 2 * r + gap)
        for g in range(gone_boxes.shape[0]):  # and their labels
            _add_dirty(dirty, n_dirty, 1 if gone_choice[g] < 0 else 0,
                       gone_boxes[g, 0] - half, gone_boxes[g, 1] - half,
                       gone_boxes[g, 2] + gap, gone_boxes[g, 3] + gap)
        for i in range(m):
            n = n_markers + i
            if fresh[i]:  # nothing of it to keep: no box until it is placed
                bx[n] = np.nan
                by[n] = np.nan
                bw[n] = np.nan
                bh[n] = np.nan
                continue
            if old_sz[i, 0] != sz[i, 0] or old_sz[i, 1] != sz[i, 1]:
                # a text renamed wider (a pair deleted before it): its spots contain the
                # old ones, so the old blockers still block them (see _grown_may_differ)
                if moved[i] or not _contains_spots(pts[i, 0], pts[i, 1], old_sz[i, 0],
                                                   old_sz[i, 1], sz[i, 0], sz[i, 1], r,
                                                   gap, dirs, old_choice[i]):
                    moved[i] = True
                else:
                    grown[i] = True
            # the previous labels, where they were: a label looks only at those before it
            bx[n] = old_corners[i, 0] - half
            by[n] = old_corners[i, 1] - half
            bw[n] = old_sz[i, 0] + gap
            bh[n] = old_sz[i, 1] + gap
            _add_box(n, bx, by, bw, bh, head, entry_box, entry_next, outside, state,
                     bounds, grid)
    right = -np.inf
    for k in range(n_markers):
        right = max(right, bx[k] + bw[k])
    for i in range(m):
        n = n_markers + i
        px = pts[i, 0]
        py = pts[i, 1]
        w = sz[i, 0]
        h = sz[i, 1]
        search = full or moved[i] or n_dirty[0] + n_dirty[2] > _DIRTY_UP_TO
        if not search:
            search = _may_differ(px, py, w, h, r, gap, dirs, old_choice[i], dirty,
                                 n_dirty, bx, by, bw, bh, head, entry_box, entry_next,
                                 outside, state, bounds, grid, n, old_witness[i])
        if not search and grown[i] and old_choice[i] >= 0:
            # the spot it took is larger now: is it still free of everything?
            qx, qy = _spot(px, py, w, h, r, gap, dirs, old_choice[i])
            search = _hits(qx, qy, w, h, bx, by, bw, bh, head, entry_box, entry_next,
                           outside, state, bounds, grid, n)
        if search:
            c = -1
            for j in range(n_spots):
                qx, qy = _spot(px, py, w, h, r, gap, dirs, j)
                if not full:
                    b = old_witness[i, j]
                    if 0 <= b < n and _overlap(qx, qy, w, h, bx[b], by[b], bw[b], bh[b]):
                        witness[i, j] = b
                        continue
                b = _hit_box(qx, qy, w, h, bx, by, bw, bh, head, entry_box, entry_next,
                             outside, state, bounds, grid, n)
                if b < 0:
                    c = j
                    break
                witness[i, j] = b
        else:
            c = old_choice[i]
            witness[i, :] = old_witness[i, :]
        if c < 0:  # everything near is taken: to the right of all of it
            qx = right + gap
            qy = py - h / 2
        elif search or grown[i]:
            qx, qy = _spot(px, py, w, h, r, gap, dirs, c)
        else:
            qx = old_corners[i, 0]
            qy = old_corners[i, 1]
        out[i, 0] = qx
        out[i, 1] = qy
        choice[i] = c
        if full or moved[i] or grown[i] or qx != old_corners[i, 0] or \
                qy != old_corners[i, 1]:
            if not full:  # where it was (box n, added above) and where it is now
                if not fresh[i]:
                    _add_dirty(dirty, n_dirty, 1 if old_choice[i] < 0 else 0, bx[n], by[n],
                               bw[n], bh[n])
                _add_dirty(dirty, n_dirty, 3 if c < 0 else 2, qx - half, qy - half,
                           w + gap, h + gap)
            bx[n] = qx - half
            by[n] = qy - half
            bw[n] = w + gap
            bh[n] = h + gap
            _add_box(n, bx, by, bw, bh, head, entry_box, entry_next, outside, state,
                     bounds, grid)
        right = max(right, bx[n] + bw[n])
    return out, choice, witness


@njit(cache=True, nogil=True)
def _spot(px, py, w, h, r, gap, dirs, j):
    """The top-left corner of spot ``j`` (ring ``j // len(dirs)``) of a label."""
    ring = j // dirs.shape[0]
    ux = dirs[j % dirs.shape[0], 0]
    uy = dirs[j % dirs.shape[0], 1]
    d = r + gap + ring * (h + gap)
    # step d from the marker, then put the box on that side of the point
    sx = 0.0 if abs(ux) < 1e-9 else math.copysign(1.0, ux)
    sy = 0.0 if abs(uy) < 1e-9 else math.copysign(1.0, uy)
    return px + ux * d + sx * w / 2 - w / 2, py + uy * d + sy * h / 2 - h / 2


@njit(cache=True, nogil=True)
def _contains_spots(px, py, w0, h0, w1, h1, r, gap, dirs, c) -> bool:
    """Whether each spot a label of size ``(w1, h1)`` tries up to spot ``c`` (-1: all of
    them) contains the same spot of size ``(w0, h0)``, as computed (to the last bit)."""
    last = _RINGS * dirs.shape[0] - 1 if c < 0 else c
    for j in range(last + 1):
        ax, ay = _spot(px, py, w0, h0, r, gap, dirs, j)
        bx, by = _spot(px, py, w1, h1, r, gap, dirs, j)
        if not (bx <= ax and ax + w0 <= bx + w1 and by <= ay and ay + h0 <= by + h1):
            return False
    return True


@njit(cache=True, nogil=True)
def _add_dirty(dirty, n_dirty, kind, x, y, w, h):
    """Note a changed box in list ``kind`` (1 and 3, beyond everything, stay in increasing
    x: a box that would break that goes to the near list, 0 or 2, instead)."""
    if kind % 2 == 1 and n_dirty[kind] > 0 and x < dirty[kind, n_dirty[kind] - 1, 0]:
        kind -= 1
    e = n_dirty[kind]
    dirty[kind, e, 0] = x
    dirty[kind, e, 1] = y
    dirty[kind, e, 2] = w
    dirty[kind, e, 3] = h
    n_dirty[kind] = e + 1


@njit(cache=True, nogil=True)
def _may_differ(px, py, w, h, r, gap, dirs, c, dirty, n_dirty, bx, by, bw, bh, head,
                entry_box, entry_next, outside, state, bounds, grid, limit,
                witness) -> bool:
    """Whether the greedy rule may put a label elsewhere than spot ``c`` (-1: beyond
    everything) now that the boxes in ``dirty`` changed (see :func:`_place_core`);
    ``witness``: the label's witnesses (see :func:`_place_update`)."""
    n_spots = _RINGS * dirs.shape[0]
    last = n_spots - 1 if c < 0 else c
    ring = last // dirs.shape[0]
    d = r + gap + ring * (h + gap)
    # every spot tried lies in this box
    rx = px - d - w
    ry = py - d - h
    rw = 2.0 * (d + w)
    rh = 2.0 * (d + h)
    n_gone = 0
    for kind in range(4):
        gone = kind < 2
        for e in range(n_dirty[kind]):
            ex = dirty[kind, e, 0]
            if kind % 2 == 1 and ex >= rx + rw:
                break  # the rest lie farther right still
            ey = dirty[kind, e, 1]
            ew = dirty[kind, e, 2]
            eh = dirty[kind, e, 3]
            if not _overlap(rx, ry, rw, rh, ex, ey, ew, eh):
                continue
            if not gone:  # a box that appeared: it matters on the spot taken only
                if c >= 0:
                    qx, qy = _spot(px, py, w, h, r, gap, dirs, c)
                    if _overlap(qx, qy, w, h, ex, ey, ew, eh):
                        return True
                continue
            # a box that went: a spot tried before may be free now (past a few such boxes
            # the search itself is the quicker way to know)
            n_gone += 1
            if n_gone > _GONE_UP_TO:
                return True
            for j in range(last + 1 if c < 0 else c):
                qx, qy = _spot(px, py, w, h, r, gap, dirs, j)
                if not _overlap(qx, qy, w, h, ex, ey, ew, eh):
                    continue
                b = witness[j]  # a box that still takes the spot: it stays taken
                if 0 <= b < limit and _overlap(qx, qy, w, h, bx[b], by[b], bw[b], bh[b]):
                    continue
                if not _hits(qx, qy, w, h, bx, by, bw, bh, head, entry_box, entry_next,
                             outside, state, bounds, grid, limit):
                    return True
    return False


@njit(cache=True, nogil=True)
def _column(x, grid, nx) -> int:
    """The grid column of ``x`` (``nx`` columns of ``grid[2]``, then the strip's of
    ``grid[5]`` from ``grid[4]`` on): increasing with ``x``."""
    if x < grid[4]:
        return min(int(math.floor((x - grid[0]) / grid[2])), nx - 1)
    return nx + int(math.floor((x - grid[4]) / grid[5]))


@njit(cache=True, nogil=True)
def _add_box(n, bx, by, bw, bh, head, entry_box, entry_next, outside, state, bounds, grid):
    """Put box ``n`` in the grid cells it covers, or in the list of boxes outside it."""
    y0, cy = grid[1], grid[3]
    nx, ny, ncols = state[2], state[3], state[4]
    i0 = _column(bx[n], grid, nx)
    i1 = _column(bx[n] + bw[n], grid, nx)
    j0 = int(math.floor((by[n] - y0) / cy))
    j1 = int(math.floor((by[n] + bh[n] - y0) / cy))
    if i0 < 0 or j0 < 0 or i1 >= ncols or j1 >= ny or (i1 - i0 + 1) * (j1 - j0 + 1) > 9:
        outside[state[1]] = n
        state[1] += 1
        bounds[0] = min(bounds[0], bx[n])
    else:
        for ii in range(i0, i1 + 1):
            for jj in range(j0, j1 + 1):
                cell = ii * ny + jj
                entry_box[state[0]] = n
                entry_next[state[0]] = head[cell]
                head[cell] = state[0]
                state[0] += 1


@njit(cache=True, nogil=True)
def _hit_box(qx, qy, w, h, bx, by, bw, bh, head, entry_box, entry_next, outside, state,
             bounds, grid, limit) -> int:
    """A box before ``limit`` that the box ``(qx, qy, w, h)`` overlaps, -1 if none."""
    if qx + w > bounds[0]:  # the boxes outside the grid lie right of bounds[0]
        for k in range(state[1]):
            b = outside[k]
            if b < limit and _overlap(qx, qy, w, h, bx[b], by[b], bw[b], bh[b]):
                return b
    y0, cy = grid[1], grid[3]
    nx, ny, ncols = state[2], state[3], state[4]
    i0 = max(_column(qx, grid, nx), 0)
    i1 = min(_column(qx + w, grid, nx), ncols - 1)
    j0 = max(int(math.floor((qy - y0) / cy)), 0)
    j1 = min(int(math.floor((qy + h - y0) / cy)), ny - 1)
    for ii in range(i0, i1 + 1):
        for jj in range(j0, j1 + 1):
            e = head[ii * ny + jj]
            while e >= 0:
                b = entry_box[e]
                if b < limit and _overlap(qx, qy, w, h, bx[b], by[b], bw[b], bh[b]):
                    return b
                e = entry_next[e]
    return -1


@njit(cache=True, nogil=True)
def _hits(qx, qy, w, h, bx, by, bw, bh, head, entry_box, entry_next, outside, state,
          bounds, grid, limit) -> bool:
    """Whether the box ``(qx, qy, w, h)`` overlaps one of the boxes before ``limit``."""
    return _hit_box(qx, qy, w, h, bx, by, bw, bh, head, entry_box, entry_next, outside,
                    state, bounds, grid, limit) >= 0
