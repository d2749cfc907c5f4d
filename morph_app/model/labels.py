"""Label placement: each marker's label goes where it overlaps no marker and no other label.

Qt-free, in pixel coordinates (x right, y down): the views map their markers to pixels,
ask :func:`place_labels` where the text boxes go, and map back. Greedy in marker order:
every label tries spots around its marker, nearest first (right, then the other sides
and corners, then rings farther out); if all are taken it goes beyond every marker and
label, which is always free, so the result never overlaps.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.errors import InputError

__all__ = ["place_labels", "boxes_overlap"]

_ANGLES = (0.0, 45.0, -45.0, 180.0, 135.0, -135.0, 90.0, -90.0)
_RINGS = 8


def boxes_overlap(a, b) -> bool:
    """Whether boxes ``(x, y, w, h)`` overlap (touching edges do not)."""
    return a[0] < b[0] + b[2] and b[0] < a[0] + a[2] and a[1] < b[1] + b[3] and \
        b[1] < a[1] + a[3]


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
    grid = _Grid(cell=max(4.0 * r, float(sz.max(initial=1.0)), 8.0))
    # a little margin around every obstacle, so "no overlap" holds after rounding to pixels
    for x, y in np.vstack([pts, others]).tolist():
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
