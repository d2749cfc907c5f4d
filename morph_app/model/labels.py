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
from numba import njit

from ..core.errors import InputError

__all__ = ["place_labels", "boxes_overlap"]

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
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    sz = np.asarray(sizes, dtype=float).reshape(-1, 2)
    if len(pts) != len(sz):
        raise InputError(f"{len(pts)} markers but {len(sz)} label sizes")
    if not (np.all(np.isfinite(pts)) and np.all(np.isfinite(sz)) and np.all(sz > 0)):
        raise InputError("marker positions must be finite and label sizes positive")
    r = float(marker_radius)
    others = np.zeros((0, 2)) if other_markers is None else \
        np.asarray(other_markers, dtype=float).reshape(-1, 2)
    if len(pts) == 0:
        return np.zeros((0, 2))
    markers = np.ascontiguousarray(np.vstack([pts, others]))
    if len(pts) < KERNEL_FROM:
        if len(pts) >= WARM_FROM:
            _warm_kernel_in_background()
        return _place_python(pts, sz, markers, r, float(gap))
    return _place_kernel(np.ascontiguousarray(pts), np.ascontiguousarray(sz), markers, r,
                         float(gap), _CANDIDATES)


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
# a grid of at most this many cells a side: far-away markers (a zoomed-in view maps them
# to huge pixel coordinates) make the cells larger, never the grid
_MAX_CELLS = 1024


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
    m = pts.shape[0]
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
    head = np.full(nx * ny, -1, dtype=np.int64)
    # each box lies in at most 3 x 3 cells (no box is more than twice a cell wide)
    entry_box = np.empty(9 * n_boxes + 9, dtype=np.int64)
    entry_next = np.empty(9 * n_boxes + 9, dtype=np.int64)
    n_entries = 0
    # boxes outside the grid (labels put beyond everything) are checked one by one
    outside = np.empty(n_boxes, dtype=np.int64)
    n_outside = 0
    outside_left = np.inf
    right = -np.inf
    out = np.empty((m, 2))
    n = 0
    # the markers, with a little margin, as in the plain description
    for k in range(n_markers + m):
        if k < n_markers:
            bx[n] = markers[k, 0] - r - gap / 2
            by[n] = markers[k, 1] - r - gap / 2
            bw[n] = 2 * r + gap
            bh[n] = 2 * r + gap
        else:
            i = k - n_markers
            px = pts[i, 0]
            py = pts[i, 1]
            w = sz[i, 0]
            h = sz[i, 1]
            found = False
            sx_best = 0.0
            sy_best = 0.0
            for ring in range(_RINGS):
                d = r + gap + ring * (h + gap)
                for a in range(dirs.shape[0]):
                    ux = dirs[a, 0]
                    uy = dirs[a, 1]
                    sx = 0.0 if abs(ux) < 1e-9 else math.copysign(1.0, ux)
                    sy = 0.0 if abs(uy) < 1e-9 else math.copysign(1.0, uy)
                    qx = px + ux * d + sx * w / 2 - w / 2
                    qy = py + uy * d + sy * h / 2 - h / 2
                    if not _hits(qx, qy, w, h, bx, by, bw, bh, head, entry_box,
                                 entry_next, outside, n_outside, outside_left, x0, y0, cx, cy,
                                 nx, ny):
                        sx_best = qx
                        sy_best = qy
                        found = True
                        break
                if found:
                    break
            if not found:  # everything near is taken: to the right of all of it
                sx_best = right + gap
                sy_best = py - h / 2
            out_x = sx_best
            out_y = sy_best
            out[i, 0] = out_x
            out[i, 1] = out_y
            bx[n] = out_x - gap / 2
            by[n] = out_y - gap / 2
            bw[n] = w + gap
            bh[n] = h + gap
        # add box n to the grid
        right = max(right, bx[n] + bw[n])
        i0 = int(math.floor((bx[n] - x0) / cx))
        i1 = int(math.floor((bx[n] + bw[n] - x0) / cx))
        j0 = int(math.floor((by[n] - y0) / cy))
        j1 = int(math.floor((by[n] + bh[n] - y0) / cy))
        if i0 < 0 or j0 < 0 or i1 >= nx or j1 >= ny or (i1 - i0 + 1) * (j1 - j0 + 1) > 9:
            outside[n_outside] = n
            n_outside += 1
            outside_left = min(outside_left, bx[n])
        else:
            for ii in range(i0, i1 + 1):
                for jj in range(j0, j1 + 1):
                    cell = ii * ny + jj
                    entry_box[n_entries] = n
                    entry_next[n_entries] = head[cell]
                    head[cell] = n_entries
                    n_entries += 1
        n += 1
    return out


@njit(cache=True, nogil=True)
def _hits(qx, qy, w, h, bx, by, bw, bh, head, entry_box, entry_next, outside, n_outside,
          outside_left, x0, y0, cx, cy, nx, ny) -> bool:
    if qx + w > outside_left:  # the boxes outside the grid lie right of outside_left
        for k in range(n_outside):
            b = outside[k]
            if _overlap(qx, qy, w, h, bx[b], by[b], bw[b], bh[b]):
                return True
    i0 = max(int(math.floor((qx - x0) / cx)), 0)
    i1 = min(int(math.floor((qx + w - x0) / cx)), nx - 1)
    j0 = max(int(math.floor((qy - y0) / cy)), 0)
    j1 = min(int(math.floor((qy + h - y0) / cy)), ny - 1)
    for ii in range(i0, i1 + 1):
        for jj in range(j0, j1 + 1):
            e = head[ii * ny + jj]
            while e >= 0:
                b = entry_box[e]
                if _overlap(qx, qy, w, h, bx[b], by[b], bw[b], bh[b]):
                    return True
                e = entry_next[e]
    return False
