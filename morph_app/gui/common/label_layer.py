"""Every landmark label of a plot in one graphics item.

A thousand pairs make two thousand labels. As one ``pg.TextItem`` each, an edit moved,
measured and transformed two thousand scene items (about 40 % of an edit's time on the UI
thread). Here the texts are drawn by one ``paint`` at pixel corners chosen by
:func:`morph_app.model.labels.place_labels` (updated, not redone, after an edit), each
text laid out once (``QStaticText``) and only the labels inside the view box painted. A
label that crowding pushed away from its marker gets a thin leader line back to it, so
every text can still be read as its marker's.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF
from PySide6.QtGui import QColor, QFontMetricsF, QPainter, QPainterPath, QPen, QStaticText
from PySide6.QtWidgets import QGraphicsObject

from ...model.labels import LabelPlacer

__all__ = ["LabelLayer", "LabelledPlot", "LABEL_MARGIN", "LEADER_FROM", "ViewToScene"]

LABEL_MARGIN = 3.0  # pixels of free space around a text (its box includes it)
#: a label box farther than this (pixels) from its marker's centre gets a leader line
LEADER_FROM = 14.0


class LabelLayer(QGraphicsObject):
    """Labels at scene-pixel corners, clipped to a view box, drawn in one pass.

    Parameters
    ----------
    view_box : pyqtgraph.ViewBox
        The box the labels belong to: the layer sits in its scene and paints inside its
        rectangle only.
    color : tuple of int
        RGB of the text.
    """

    def __init__(self, view_box, color=(20, 20, 20)):
        super().__init__()
        self._view_box = view_box
        self._pen_color = QColor(*color)
        self._texts: list[str] = []
        self._corners = np.zeros((0, 2))
        self._leaders = np.zeros((0, 4))
        self._lines_of = np.zeros((0, 4))  # each label's leader line, NaN where none
        # the leaders cut to the view box, as one path (built at the first paint after a
        # layout, for the view box's rectangle then): see _leader_path_in
        self._leader_path: tuple[tuple[float, float, float, float], QPainterPath] | None = None
        self._sizes_of: tuple[list[str], np.ndarray] = ([], np.zeros((0, 2)))
        self._leader_pen = QPen(QColor(120, 120, 120, 110), 0)  # cosmetic: 1 pixel wide
        self._static: dict[str, QStaticText] = {}
        self._sizes: dict[str, int] = {}  # each text's row of _size_table
        self._size_table = np.zeros((0, 2))  # width and height of each text measured
        self._metrics = QFontMetricsF(self.font())
        # an edit moves a marker or two: the placer updates the last placement (exactly
        # the placement from scratch, at a fraction of the time)
        self._placer = LabelPlacer()
        self.setZValue(1000)  # over the curves and markers
        view_box.scene().addItem(self)
        view_box.sigResized.connect(self._bounds_changed)

    def font(self):
        from PySide6.QtWidgets import QApplication

        return QApplication.font()

    # -- what is shown --------------------------------------------------------------------
    def sizes(self, texts: list[str]) -> np.ndarray:
        """``(m, 2)`` pixel width and height of each text's box (margin included)."""
        if texts == self._sizes_of[0]:  # every edit and repaint asks for the same texts
            return self._sizes_of[1]
        known = self._sizes  # text -> its row of self._size_table
        new = set(texts).difference(known)
        if new:
            rows = [self._size_table]
            for text in sorted(new):
                r = self._metrics.boundingRect(text)
                known[text] = len(known)
                rows.append([[max(self._metrics.horizontalAdvance(text), r.width())
                              + 2 * LABEL_MARGIN, self._metrics.height() + 2 * LABEL_MARGIN]])
            self._size_table = np.vstack(rows)
        out = self._size_table[np.fromiter(map(known.__getitem__, texts), np.intp,
                                           len(texts))]
        out.setflags(write=False)
        self._sizes_of = (list(texts), out)
        return out

    def set_labels(self, texts: list[str], corners: np.ndarray,
                   anchors: np.ndarray | None = None) -> None:
        """Show ``texts`` with their boxes' top-left corners at ``corners`` (m, 2), in
        scene pixels; an empty list hides them all.

        ``anchors`` (m, 2), the scene pixels of the labelled markers, adds a leader line
        from each marker to its label's box where the box lies farther than
        :data:`LEADER_FROM` pixels from it.
        """
        corners = np.asarray(corners, dtype=float).reshape(-1, 2)
        if len(texts) != len(corners):
            raise ValueError(f"{len(texts)} texts for {len(corners)} corners")
        lines = np.full((len(corners), 4), np.nan)  # each label's leader (NaN: none)
        if anchors is not None:
            anchors = np.asarray(anchors, dtype=float).reshape(-1, 2)
            if len(anchors) != len(corners):
                raise ValueError(f"{len(anchors)} anchors for {len(corners)} corners")
            lines = _leader_lines(anchors, corners, self.sizes(texts))
        if (texts == self._texts and np.array_equal(corners, self._corners)
                and np.array_equal(lines, self._lines_of, equal_nan=True)):
            return  # a pan that moved nothing: no repaint
        self._texts = list(texts)
        self._corners = corners.copy()
        if not np.array_equal(lines, self._lines_of, equal_nan=True):
            self._lines_of = lines
            self._leaders = lines[~np.isnan(lines[:, 0])]
            self._leader_path = None
        self.update()

    def _leader_path_in(self, clip: QRectF) -> QPainterPath:
        """The leaders cut to ``clip`` (a pixel beyond it) as one path of line pairs.

        Crowded labels go beyond everything, thousands of pixels away: their leaders are
        long, and the raster engine took twice as long to draw them as to draw the part in
        view. The cut is made once a layout (and view box size), not at every paint.
        """
        key = (clip.left(), clip.top(), clip.right(), clip.bottom())
        if self._leader_path is None or self._leader_path[0] != key:
            x0, y0, x1, y1 = key
            cut = _cut_lines(self._leaders, x0 - 1.0, y0 - 1.0, x1 + 1.0, y1 + 1.0)
            xy = cut.reshape(-1, 2)
            path = (pg.arrayToQPath(xy[:, 0], xy[:, 1], connect="pairs") if len(xy)
                    else QPainterPath())
            self._leader_path = (key, path)
        return self._leader_path[1]

    def place(self, texts: list[str], anchors: np.ndarray, marker_radius: float,
              other_markers: np.ndarray | None = None) -> None:
        """Show ``texts`` beside their markers at scene pixels ``anchors`` (m, 2), where
        they cover no marker (``other_markers`` too) and no other label
        (:func:`morph_app.model.labels.place_labels`, updated from the last placement by
        a :class:`~morph_app.model.labels.LabelPlacer`), with leader lines where crowding
        pushed a label away."""
        corners = self._placer.place(anchors, self.sizes(texts), marker_radius,
                                     other_markers=other_markers)
        self.set_labels(texts, corners, anchors=anchors)

    def leaders(self) -> np.ndarray:
        """``(k, 4)`` leader lines shown, ``x0, y0`` on a marker and ``x1, y1`` on its
        label's box, in scene pixels."""
        return self._leaders.copy()

    def texts(self) -> list[str]:
        """The texts shown, in the order given."""
        return list(self._texts)

    def boxes(self) -> list[tuple[float, float, float, float]]:
        """Scene-pixel boxes ``(x, y, w, h)`` of the labels shown."""
        sizes = self.sizes(self._texts)
        return [(float(x), float(y), float(w), float(h))
                for (x, y), (w, h) in zip(self._corners, sizes, strict=True)]

    # -- QGraphicsItem ----------------------------------------------------------------------
    def _bounds_changed(self, *_args) -> None:
        self.prepareGeometryChange()

    def boundingRect(self) -> QRectF:
        return self._view_box.sceneBoundingRect()

    def paint(self, painter: QPainter, _option, _widget=None) -> None:
        if not self._texts:
            return
        clip = self._view_box.sceneBoundingRect()
        painter.setClipRect(clip)
        if len(self._leaders):  # under the texts
            # one-pixel lines, faint: drawn without antialiasing (a thousand leaders took
            # 5 ms of every repaint antialiased, 3 ms plain, and look the same)
            hints = painter.renderHints()
            painter.setRenderHint(QPainter.RenderHint.Antialiasing, False)
            painter.setPen(self._leader_pen)
            painter.drawPath(self._leader_path_in(clip))
            painter.setRenderHints(hints)
        painter.setPen(self._pen_color)
        painter.setFont(self.font())
        sizes = self.sizes(self._texts)
        x0, y0, x1, y1 = clip.left(), clip.top(), clip.right(), clip.bottom()
        xs, ys = self._corners[:, 0], self._corners[:, 1]
        inside = ((xs + sizes[:, 0] >= x0) & (xs <= x1) & (ys + sizes[:, 1] >= y0)
                  & (ys <= y1))
        for k in np.flatnonzero(inside).tolist():
            text = self._texts[k]
            static = self._static.get(text)
            if static is None:
                static = self._static[text] = QStaticText(text)
                static.prepare(font=self.font())
            painter.drawStaticText(QPointF(xs[k] + LABEL_MARGIN, ys[k] + LABEL_MARGIN),
                                   static)


class LabelledPlot:
    """What a widget with a :class:`LabelLayer` in ``_label_layer`` tells its tests."""

    _label_layer: LabelLayer

    def label_boxes(self) -> list[tuple[float, float, float, float]]:
        """Pixel boxes ``(x, y, w, h)`` of the labels shown (they never overlap)."""
        return self._label_layer.boxes()

    def shown_labels(self) -> list[str]:
        """The label texts shown, in the order of their markers."""
        return self._label_layer.texts()

    def label_leaders(self) -> np.ndarray:
        """``(k, 4)`` leader lines from markers to labels that crowding pushed away."""
        return self._label_layer.leaders()


def _leader_lines(anchors: np.ndarray, corners: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """``(m, 4)`` line from each anchor to the nearest point of its box where the box lies
    farther than :data:`LEADER_FROM` from its anchor; NaN rows for the others."""
    nearest = np.clip(anchors, corners, corners + sizes)
    far = np.hypot(*(nearest - anchors).T) > LEADER_FROM
    out = np.hstack([anchors, nearest])
    out[~far] = np.nan
    return out


def _cut_lines(lines: np.ndarray, x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    """The parts of ``lines`` (k, 4: ``x0, y0, x1, y1``) inside the box ``[x0, x1] ×
    [y0, y1]`` (Liang–Barsky), lines wholly outside it dropped: (j, 4), j <= k."""
    lines = np.asarray(lines, dtype=float).reshape(-1, 4)
    p, d = lines[:, :2], lines[:, 2:] - lines[:, :2]
    t0, t1 = np.zeros(len(lines)), np.ones(len(lines))
    for k, lo, hi in ((0, x0, x1), (1, y0, y1)):
        pk, dk = p[:, k], d[:, k]
        flat = dk == 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            ta, tb = (lo - pk) / dk, (hi - pk) / dk
        inside = (pk >= lo) & (pk <= hi)
        t0 = np.maximum(t0, np.where(flat, np.where(inside, -np.inf, np.inf),
                                     np.minimum(ta, tb)))
        t1 = np.minimum(t1, np.where(flat, np.where(inside, np.inf, -np.inf),
                                     np.maximum(ta, tb)))
    keep = t0 <= t1
    t0, t1, p, d = t0[keep, None], t1[keep, None], p[keep], d[keep]
    return np.hstack([p + t0 * d, p + t1 * d])


class ViewToScene:
    """The view box's data-to-scene map as an affine map of ``(m, 2)`` arrays.

    pyqtgraph's view transform is affine (scale and translation); it is read off three
    mapped points instead of mapping every point through Qt one by one.
    """

    def __init__(self, view_box):
        o, ex, ey = (view_box.mapViewToScene(QPointF(x, y))
                     for x, y in ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0)))
        self.offset = np.array([o.x(), o.y()])
        self.matrix = np.array([[ex.x() - o.x(), ey.x() - o.x()],
                                [ex.y() - o.y(), ey.y() - o.y()]])
        det = float(np.linalg.det(self.matrix)) if np.all(np.isfinite(self.matrix)) else 0.0
        self.invertible = det != 0.0

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """Scene pixels of data points ``(m, 2)``."""
        return np.asarray(points, dtype=float).reshape(-1, 2) @ self.matrix.T + self.offset

    def inverse(self, pixels: np.ndarray) -> np.ndarray:
        """Data points of scene pixels ``(m, 2)``."""
        return np.linalg.solve(self.matrix, (np.asarray(pixels, dtype=float).reshape(-1, 2)
                                             - self.offset).T).T
