"""The collection's 2-D map: each placed shape drawn as a small thumbnail at its MDS point.

Observes a :class:`~morph_app.model.collection.state.CollectionModel` (``map``, ``selection``
and ``groups`` events); a click on a shape toggles it in the model's selection. Once the
model has clusters, every outline is drawn in its cluster's colour (Okabe–Ito, told apart
with colour-blindness); the outliers of the elastic depth get a dashed red ring.

Each thumbnail is the shape's outline as the symbol of its scatter spot, a fixed number of
pixels wide: zooming in spreads a cluster of similar shapes apart instead of enlarging
thumbnails that overlap (as outlines drawn in data coordinates would).
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtGui import QPainterPath

from ...model.collection.map import thumbnail_parts, thumbnail_points
from ...model.collection.state import CollectionModel
from ...model.palette import SOURCE_COLOR, TARGET_COLOR
from ..common.style import make_plot, pen

__all__ = ["CollectionMap", "THUMB_PX", "outline_path", "CLUSTER_COLORS", "OUTLIER_COLOR"]

#: a thumbnail's size on screen (pixels)
THUMB_PX = 46
_IDLE = (0.25, 0.25, 0.25, 1.0)
_PICKED = (SOURCE_COLOR, TARGET_COLOR)  # first pick: the source, second: the target
#: one colour per cluster (Okabe & Ito's qualitative palette, its yellow left out on white)
CLUSTER_COLORS = tuple((r / 255, g / 255, b / 255, 1.0) for r, g, b in (
    (0, 114, 178), (230, 159, 0), (0, 158, 115), (204, 121, 167), (213, 94, 0),
    (86, 180, 233), (120, 94, 60), (0, 0, 0)))
OUTLIER_COLOR = (0.85, 0.0, 0.0, 1.0)


def outline_path(points: np.ndarray, closed: bool) -> QPainterPath:
    """A symbol path of ``(N, 2)`` points in the unit box (y flipped: symbols draw y down)."""
    path = QPainterPath()
    path.moveTo(float(points[0, 0]), float(-points[0, 1]))
    for x, y in points[1:]:
        path.lineTo(float(x), float(-y))
    if closed:
        path.closeSubpath()
    return path


class CollectionMap:
    """The map widget and its items (``widget`` is the PlotWidget to put in a layout).

    Parameters
    ----------
    model : CollectionModel
    """

    def __init__(self, model: CollectionModel):
        self.model = model
        self.widget = make_plot(aspect=True)
        self.plot = self.widget.getPlotItem()
        self.plot.hideAxis("left")
        self.plot.hideAxis("bottom")
        self.plot.showGrid(x=False, y=False)
        self.symbols: dict[int, QPainterPath] = {}
        self.names: dict[int, pg.TextItem] = {}
        self.spots = pg.ScatterPlotItem(pxMode=True, hoverable=True,
                                        hoverPen=pen((0.0, 0.0, 0.0, 1.0), 2.5),
                                        hoverBrush=pg.mkBrush(0, 0, 0, 0), tip=None)
        self.spots.sigClicked.connect(self._on_clicked)
        self.plot.addItem(self.spots)
        # rings around the outliers of the elastic depth (under the thumbnails, not clickable)
        self.rings = pg.ScatterPlotItem(pxMode=True, symbol="o", size=THUMB_PX + 12,
                                        pen=pen(OUTLIER_COLOR, 2.0, dash=True),
                                        brush=pg.mkBrush(0, 0, 0, 0))
        self.rings.setZValue(-1)
        self.plot.addItem(self.rings)
        self.placed: list[int] = []
        model.events.loaded.connect(self._on_loaded)
        model.events.map.connect(self._on_map)
        model.events.selection.connect(self._on_selection)
        model.events.groups.connect(self._on_selection)

    def _on_loaded(self, _folder) -> None:
        # the view follows the growing map until the user zooms (the "A" button resumes)
        self.plot.getViewBox().enableAutoRange()
        self.symbols = {}
        for i, shape in enumerate(self.model.shapes):
            if shape.several:  # every part in one symbol (holes drawn as their outlines)
                path = QPainterPath()
                for part, pts in zip(shape.parts, thumbnail_parts(shape.parts, (0.0, 0.0),
                                                                  1.0), strict=True):
                    path.addPath(outline_path(pts, part.closed))
                self.symbols[i] = path
                continue
            pts = thumbnail_points(shape.curve, (0.0, 0.0), 1.0)
            self.symbols[i] = outline_path(pts, shape.curve.closed)

    def _on_clicked(self, _item, points, _ev=None) -> None:
        if len(points):
            self.model.toggle(int(points[0].data()))

    def _on_map(self, coords: np.ndarray) -> None:
        self.placed = [i for i in range(len(coords)) if np.all(np.isfinite(coords[i]))]
        self._redraw()

    def _on_selection(self, _selection) -> None:
        self._redraw()

    def _redraw(self) -> None:
        sel = self.model.selection
        placed = [i for i in self.placed if i in self.symbols]
        pens = [pen(_PICKED[sel.index(i)], 3.0) if i in sel else pen(self.color(i), 1.5)
                for i in placed]
        pos = self.model.coords[placed] if placed else np.zeros((0, 2))
        self.spots.setData(pos=pos, symbol=[self.symbols[i] for i in placed],
                           size=THUMB_PX, pen=pens, brush=pg.mkBrush(0, 0, 0, 0),
                           data=placed)
        rings = [i for i in self.model.outliers() if i in placed]
        self.rings.setData(pos=self.model.coords[rings] if rings else np.zeros((0, 2)),
                           data=rings)
        for item in self.names.values():
            self.plot.removeItem(item)
        self.names.clear()
        for rank, i in enumerate(sel):
            if i not in placed:
                continue
            color = pg.mkColor(*(int(255 * c) for c in _PICKED[rank][:3]))
            # below the thumbnail: anchored at its top centre, offset in pixels by the view
            label = pg.TextItem(self.model.shapes[i].name, color=color, anchor=(0.5, -1.2))
            x, y = self.model.coords[i]
            label.setPos(float(x), float(y))
            self.plot.addItem(label)
            self.names[i] = label

    def color(self, i: int) -> tuple:
        """The RGBA outline colour of shape ``i`` when not picked: its cluster's, or grey."""
        clusters = self.model.clusters
        if clusters is None:
            return _IDLE
        return CLUSTER_COLORS[int(clusters.labels[i]) % len(CLUSTER_COLORS)]

    def ringed(self) -> list[int]:
        """Shapes drawn with an outlier ring (tests)."""
        return [int(p.data()) for p in self.rings.points()]

    def pen_colors(self) -> dict[int, tuple]:
        """Each drawn thumbnail's outline colour as ``(r, g, b)`` in 0…255 (tests)."""
        return {int(p.data()): p.pen().color().getRgb()[:3] for p in self.spots.points()}

    def positions(self) -> dict[int, np.ndarray]:
        """Where each drawn thumbnail sits (tests): shape index → ``(2,)`` point."""
        return {int(p.data()): np.array([p.pos().x(), p.pos().y()])
                for p in self.spots.points()}

    def thumbnail(self, i: int) -> np.ndarray:
        """The outline drawn for shape ``i`` in the unit box, y up (tests), ``(N, 2)``."""
        path = self.symbols[i]
        pts = np.array([[path.elementAt(k).x, -path.elementAt(k).y]
                        for k in range(path.elementCount())])
        return pts
