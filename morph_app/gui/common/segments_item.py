"""One pyqtgraph item that draws line segments in several colours.

The morph view colours a curve by parameter (or stretch) in two dozen bins. One
``PlotCurveItem`` per bin made every result pay two dozen data updates, bounding boxes,
scene-index updates and paint calls; this item holds all bins, so a result is one update,
one bounding box and one paint that sets each bin's pen and draws its path.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QRectF
from PySide6.QtGui import QPainter, QPainterPath, QPen

__all__ = ["ColourSegments"]


class ColourSegments(pg.GraphicsObject):
    """Groups of line segments, each group in its own pen.

    A group's segments are given as endpoint pairs, interleaved like pyqtgraph's
    ``connect="pairs"``: rows ``2i`` and ``2i + 1`` of a (2m, 2) array are segment ``i``.
    """

    def __init__(self, parent=None):
        super().__init__(parent)
        self._pens: list[QPen] = []
        self._data: list[np.ndarray] = []
        self._paths: list[QPainterPath | None] = []
        self._lo = self._hi = None  # data bounds of every group: (2,) arrays
        self._rect: QRectF | None = None  # bounding rect, pen padding included

    # -- data -------------------------------------------------------------------------
    def set_groups(self, groups, pens) -> None:
        """Show ``groups`` (a list of (2m, 2) arrays, m may be 0) in ``pens`` (one each).

        A pen equal to the group's current one is kept (a new pen object alone does not
        change the picture)."""
        groups = [np.asarray(g, dtype=float).reshape(-1, 2) for g in groups]
        pens = list(pens)
        if len(pens) != len(groups):
            raise ValueError(f"{len(groups)} groups but {len(pens)} pens")
        kept = self._pens
        self._pens = [kept[k] if k < len(kept) and kept[k] == p else QPen(p)
                      for k, p in enumerate(pens)]
        self._data = groups
        self._paths = [None] * len(groups)  # built at the first paint
        filled = [g for g in groups if len(g)]
        if filled:
            stacked = np.vstack(filled)
            finite = stacked[np.all(np.isfinite(stacked), axis=1)]
        else:
            finite = np.zeros((0, 2))
        self.prepareGeometryChange()
        if len(finite):
            self._lo, self._hi = finite.min(axis=0), finite.max(axis=0)
        else:
            self._lo = self._hi = None
        self._rect = None
        self.informViewBoundsChanged()  # a view box that auto-ranges follows the data
        self.update()

    def clear(self) -> None:
        """No segments (an empty item is left as it is: no repaint)."""
        if self._data:
            self.set_groups([], [])

    @property
    def n_groups(self) -> int:
        return len(self._data)

    def group_data(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """``(x, y)`` of group ``k``'s interleaved endpoints: two (2m,) arrays."""
        d = self._data[k]
        return d[:, 0], d[:, 1]

    def group_pen(self, k: int) -> QPen:
        return self._pens[k]

    # -- pyqtgraph / QGraphicsItem -----------------------------------------------------
    def dataBounds(self, ax, frac=1.0, orthoRange=None):  # pyqtgraph's name
        """The data's extent along axis ``ax`` (for the view box's auto-range)."""
        if self._lo is None:
            return (None, None)
        return (float(self._lo[ax]), float(self._hi[ax]))

    def pixelPadding(self) -> float:  # pyqtgraph's name
        return max((p.widthF() for p in self._pens), default=0.0) / 2 + 1.0

    def viewTransformChanged(self) -> None:  # pyqtgraph's name
        # the pen padding is in pixels: its size in data units follows the zoom
        super().viewTransformChanged()
        self.prepareGeometryChange()
        self._rect = None

    def boundingRect(self) -> QRectF:
        if self._rect is None:
            if self._lo is None:
                self._rect = QRectF()
            else:
                px, py = self.pixelVectors()
                pad = self.pixelPadding()
                dx = pad * (0.0 if px is None else px.length())
                dy = pad * (0.0 if py is None else py.length())
                (x0, y0), (x1, y1) = self._lo, self._hi
                self._rect = QRectF(x0 - dx, y0 - dy, (x1 - x0) + 2 * dx, (y1 - y0) + 2 * dy)
        return QRectF(self._rect)

    def paint(self, painter: QPainter, *_args) -> None:
        painter.setRenderHint(QPainter.RenderHint.Antialiasing,
                              bool(pg.getConfigOption("antialias")))
        for k, d in enumerate(self._data):
            if not len(d):
                continue
            path = self._paths[k]
            if path is None:
                path = self._paths[k] = pg.arrayToQPath(d[:, 0], d[:, 1], connect="pairs")
            painter.setPen(self._pens[k])
            painter.drawPath(path)
