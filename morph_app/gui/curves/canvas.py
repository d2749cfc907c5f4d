"""The editing canvas: draw curves, move/rotate/scale them, place and drag landmarks.

The view observes the :class:`~morph_app.model.curves.document.Document` and owns no state of its
own beyond the current tool. Mouse events of its ``ViewBox`` become
:class:`~morph_app.model.curves.mouse.MouseEvent` values in data coordinates and go through a
:class:`~morph_app.model.curves.mouse.MouseDispatcher`; the edits the interactions make are pushed
on the undo stack.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtGui import QAction, QActionGroup, QKeySequence
from PySide6.QtWidgets import (
    QButtonGroup,
    QCheckBox,
    QDoubleSpinBox,
    QRadioButton,
    QSpinBox,
    QToolBar,
    QVBoxLayout,
    QWidget,
)

from ...model import palette
from ...model.curves import edits
from ...model.curves.document import Document
from ...model.curves.mouse import MouseDispatcher, MouseEvent
from ..common.label_layer import LabelLayer, LabelledPlot, ViewToScene
from ..common.option_bar import OptionBar
from ..common.scatter_points import set_points
from ..common.style import make_plot, pen, qcolor

__all__ = ["CanvasWidget", "EditViewBox", "EMPTY_BOX"]

# what an empty canvas shows: room for a curve of unit size, like the bundled examples
EMPTY_BOX = ((-0.25, 1.25), (-0.75, 0.75))
MARKER_SIZE = 13  # landmark markers, pixels
_FRAME_MS = 16  # a display frame at 60 Hz

_TOOL_INFO = [
    # tool, text, shortcut, tooltip
    ("edit", "Edit", "E", "Drag landmarks along their curves; drag empty space to pan"),
    ("draw", "Draw", "D", "Drag to draw the selected curve freehand"),
    ("polyline", "Click-draw", "P",
     "Click points one by one; double-click, Enter or a click on the first point ends"),
    ("landmark", "Landmark", "L",
     "Click on the source to add a landmark pair (its partner appears where the match "
     "puts it), then on the target to place the partner of the newest or selected pair"),
    ("move", "Move", "M", "Drag a curve to move it"),
    ("rotate", "Rotate", "R", "Drag around a curve's centre to rotate it"),
    ("scale", "Scale", "S", "Drag away from / towards a curve's centre to scale it"),
    ("start", "Set start", "T", "Click on a closed curve to make that point its start"),
]


class EditViewBox(pg.ViewBox):
    """A ViewBox that offers left-button presses to the canvas before panning."""

    def __init__(self, canvas: CanvasWidget):
        super().__init__()
        self._canvas = canvas
        self._ours = False

    def _pos(self, p) -> tuple[float, float]:
        q = self.mapToView(p)
        return float(q.x()), float(q.y())

    def mouseDragEvent(self, ev, axis=None):  # pyqtgraph's name
        if ev.button() != Qt.MouseButton.LeftButton:
            return super().mouseDragEvent(ev, axis)
        disp = self._canvas.dispatcher
        if ev.isStart():
            self._ours = disp.press(MouseEvent("press", self._pos(ev.buttonDownPos())))
            if self._ours:
                disp.move(MouseEvent("move", self._pos(ev.pos())))
        if not self._ours:
            return super().mouseDragEvent(ev, axis)
        ev.accept()
        if ev.isFinish():
            disp.release(MouseEvent("release", self._pos(ev.pos())))
            self._ours = False
        elif not ev.isStart():
            disp.move(MouseEvent("move", self._pos(ev.pos())))

    def mouseClickEvent(self, ev):
        if ev.button() != Qt.MouseButton.LeftButton:
            return super().mouseClickEvent(ev)
        pos = self._pos(ev.pos())
        disp = self._canvas.dispatcher
        if disp.press(MouseEvent("press", pos, double=ev.double())):
            disp.release(MouseEvent("release", pos))
            ev.accept()
        else:
            super().mouseClickEvent(ev)


class CanvasWidget(LabelledPlot, QWidget):
    """The editing view with its tool bar.

    Parameters
    ----------
    doc : Document
    push : callable
        ``push(edit)`` puts an :class:`~morph_app.model.curves.edits.Edit` on the undo stack.

    Signals
    -------
    sigMessage(str) : something to tell the user in the status bar.
    """

    sigMessage = Signal(str)

    def __init__(self, doc: Document, push: Callable[[edits.Edit], None], parent=None):
        super().__init__(parent)
        self.doc = doc
        self._push = push
        self.tool = "edit"
        self.role = "source"
        self.dispatcher = MouseDispatcher(self)
        self.show_lines = True

        self.view_box = EditViewBox(self)
        self.plot = make_plot(self.view_box)
        self.plot.setToolTip("Editing canvas: pick a tool above; wheel zooms, drag pans")
        item = self.plot.getPlotItem()
        item.setTitle("Curves and landmarks")
        self._legend = item.addLegend(offset=(8, 8))
        self._src_item = pg.PlotCurveItem(pen=pen(palette.SOURCE_COLOR, 2.5), name="source")
        self._tgt_item = pg.PlotCurveItem(pen=pen(palette.TARGET_COLOR, 2.5), name="target")
        self._preview = pg.PlotCurveItem(pen=pen((0.3, 0.3, 0.3, 1.0), 1.5, dash=True))
        self._starts = pg.ScatterPlotItem(size=9, pxMode=True)
        self._lines = pg.PlotCurveItem(pen=pen((0.35, 0.35, 0.35, 1.0), 1.0, alpha=0.6,
                                               dash=True), connect="pairs")
        for it in (self._src_item, self._tgt_item, self._lines, self._preview, self._starts):
            item.addItem(it)
        # the markers, one scatter item per look (side, matched, crossed): each item has
        # one symbol, pen and brush, pyqtgraph's fast path (no per-point styles to sort)
        self._marker_items: dict[tuple[int, bool, bool], pg.ScatterPlotItem] = {}
        # the indices (into the markers) and points each item shows
        self._marker_drawn: dict[tuple[int, bool, bool], tuple[np.ndarray, np.ndarray]] = {}
        self._label_layer = LabelLayer(self.view_box)  # every marker's label, one item
        self._label_at = np.zeros((0, 2))  # data point of each marker, pair by pair
        self._label_texts: list[str] = []  # the text of each marker's label
        self._marker_ids = np.zeros((0, 2), dtype=int)  # (pair, side) of each marker
        self._names: list[str] = []  # palette.label_for(i), kept for the pairs so far
        self._marker_styles: dict[tuple, object] = {}  # pens and brushes, see _marker_style
        for look in ((0, True, False), (0, True, True), (1, True, False), (1, True, True),
                     (1, False, False), (1, False, True)):
            self._marker_item(look)  # in this order, under what is added to the plot later
        self.selected_landmark: int | None = None  # the pair selected in the side list

        self.toolbar = self._make_toolbar()
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.toolbar)
        lay.addWidget(self._make_options())
        lay.addWidget(self.plot, 1)

        for ev in (doc.events.source, doc.events.target):
            ev.connect(self._on_doc)
        # markers only: a landmark drag must not redraw the curves
        doc.events.landmarks.connect(self._on_landmarks)
        # while dragging, at most one marker redraw per display frame (moves come faster)
        self._marker_timer = QTimer(self)
        self._marker_timer.setSingleShot(True)
        self._marker_timer.setInterval(_FRAME_MS)
        self._marker_timer.timeout.connect(self._draw_landmarks)
        doc.events.output.connect(self._on_output)
        doc.events.source.connect(self._on_curve_changed)
        doc.events.target.connect(self._on_curve_changed)
        self._had_curves: set[str] = set()
        # the view changes only when the user asks (Fit, wheel, pan): pyqtgraph's auto-range
        # would re-zoom to a half-drawn stroke and distort the rest of it
        self.view_box.disableAutoRange()
        # pyqtgraph's "A" button would switch auto-range back on; Fit (F) is the way back
        self.plot.getPlotItem().hideButtons()
        self.view_box.sigTransformChanged.connect(self._layout_labels)
        self.view_box.sigResized.connect(self._layout_labels)
        self.fit_view()
        self._on_doc(None)

    # -- CanvasContext (see mouse.py) -----------------------------------------------------
    @property
    def closed(self) -> bool:
        return self.closed_box.isChecked()

    @property
    def n_points(self) -> int:
        return self.points_spin.value()

    @property
    def smoothing(self) -> float:
        return self.smooth_spin.value() / 100.0

    @property
    def pick_radius(self) -> float:
        px = self.view_box.viewPixelSize()
        return 9.0 * max(float(px[0]), float(px[1]), 1e-9)

    def push(self, edit: edits.Edit) -> None:
        self._push(edit)

    def preview(self, points) -> None:
        if points is None or len(points) == 0:
            self._preview.setData([], [])
            return
        p = np.asarray(points, dtype=float)
        self._preview.setData(p[:, 0], p[:, 1])

    def report(self, message: str) -> None:
        self.sigMessage.emit(message)

    def marker_positions(self) -> list[tuple[int, int, np.ndarray]]:
        """``(pair, side, point)`` of every marker drawn (pair by pair, source first)."""
        pts = self._marker_points(self._pair_params()[0])
        return [(i, side, pts[side][i]) for i in range(len(self.doc.landmarks))
                for side in (0, 1) if side in pts]

    def _pair_params(self) -> tuple[np.ndarray, np.ndarray]:
        """``(L, 2)`` parameters ``(s0, s1)`` of every pair (the predicted partner of an
        unmatched one, as :meth:`Document.pair_params`) and ``(L,)`` whether it is
        matched."""
        return self.doc.pair_param_array()

    def _marker_points(self, params: np.ndarray) -> dict[int, np.ndarray]:
        """Marker points by side (0 source, 1 target, where that curve exists): ``(L, d)``
        arrays, one curve sampling per side."""
        doc = self.doc
        return {side: c.sample(params[:, side])
                for side, c in enumerate((doc.source, doc.target)) if c is not None}

    def hit_marker(self, pos) -> tuple[int, int] | None:
        markers = self.marker_positions()
        if not markers:
            return None
        pts = np.array([p for _i, _side, p in markers])
        d = np.linalg.norm(pts - np.asarray(pos, dtype=float), axis=1)
        # the last of the nearest markers within reach, as the former loop chose
        k = len(d) - 1 - int(np.argmin(d[::-1]))
        if d[k] > self.pick_radius:
            return None
        return markers[k][0], markers[k][1]

    # -- widgets --------------------------------------------------------------------------
    def _make_toolbar(self) -> QToolBar:
        tb = QToolBar("Tools", self)
        group = QActionGroup(self)
        group.setExclusive(True)
        self.tool_actions: dict[str, QAction] = {}
        for tool, text, key, tip in _TOOL_INFO:
            act = QAction(text, self)
            act.setCheckable(True)
            act.setShortcut(QKeySequence(key))
            act.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
            act.setToolTip(f"{tip} ({key})")
            act.triggered.connect(lambda _=False, t=tool: self.set_tool(t))
            group.addAction(act)
            tb.addAction(act)
            self.tool_actions[tool] = act
        self.tool_actions["edit"].setChecked(True)
        tb.addSeparator()
        self.reverse_action = tb.addAction("Reverse", lambda: self.curve_edit("reverse"))
        self.reverse_action.setToolTip("Traverse the selected curve the other way round")
        self.fit_action = tb.addAction("Fit", self.fit_view)
        self.fit_action.setToolTip("Zoom to show both curves")
        return tb

    def _make_options(self) -> QWidget:
        # on a narrow screen what does not fit folds into a "»" menu instead of forcing
        # the window wider than the screen
        w = OptionBar("Curve options", self)
        self.options_bar = w
        self.role_group = QButtonGroup(self)
        self.src_radio = QRadioButton("Source")
        self.tgt_radio = QRadioButton("Target")
        self.src_radio.setChecked(True)
        self.src_radio.setToolTip("Draw and edit the source curve (blue)")
        self.tgt_radio.setToolTip("Draw and edit the target curve (orange)")
        for k, rb in enumerate((self.src_radio, self.tgt_radio)):
            self.role_group.addButton(rb, k)
            w.add_widget(rb, "Curve:" if k == 0 else None)
        self.role_group.idToggled.connect(self._on_role)
        self.closed_box = QCheckBox("Closed")
        self.closed_box.setToolTip("Draw closed curves; toggling it opens/closes the selected "
                                   "curve")
        self.closed_box.clicked.connect(self._on_closed_clicked)
        w.add_widget(self.closed_box)
        self.points_spin = QSpinBox()
        self.points_spin.setRange(8, 2000)
        self.points_spin.setValue(200)
        self.points_spin.setToolTip("Drawn curves are resampled evenly in arc length to this "
                                    "many points")
        w.add_widget(self.points_spin, "Points:")
        self.resample_btn = pg.QtWidgets.QPushButton("Resample")
        self.resample_btn.setToolTip("Resample the selected curve evenly to that many points")
        self.resample_btn.clicked.connect(lambda: self.curve_edit("resample"))
        w.add_widget(self.resample_btn)
        self.smooth_spin = QDoubleSpinBox()
        self.smooth_spin.setRange(0.0, 10.0)
        self.smooth_spin.setSingleStep(0.5)
        self.smooth_spin.setValue(1.0)
        self.smooth_spin.setToolTip("Gaussian smoothing of freehand strokes, in % of the "
                                    "stroke length")
        w.add_widget(self.smooth_spin, "Smoothing %:")
        self.lines_box = QCheckBox("Lines")
        self.lines_box.setChecked(True)
        self.lines_box.setToolTip("Show lines between landmark partners")
        self.lines_box.toggled.connect(self._on_lines)
        w.add_widget(self.lines_box)
        return w

    # -- actions --------------------------------------------------------------------------
    @property
    def plot_item(self):
        """The drawing plot's ``pg.PlotItem`` (for overlays such as suggested pairs)."""
        return self.plot.getPlotItem()

    def interacting(self) -> bool:
        """True while a drag (drawing, placing or moving a landmark) is under way."""
        return self.dispatcher.busy

    def cancel_stroke(self) -> None:
        """Drop a click-drawn polyline in progress (Esc)."""
        self.dispatcher.polyline.cancel()

    def on_interaction_finished(self, callback) -> None:
        """Call ``callback()`` (no arguments) each time a drag ends."""
        self.dispatcher.on_finish.append(callback)

    def set_tool(self, tool: str) -> None:
        self.dispatcher.polyline.cancel()
        self.tool = tool
        if tool in self.tool_actions:
            self.tool_actions[tool].setChecked(True)
        tips = {t: tip for t, _, _, tip in _TOOL_INFO}
        self.report(tips.get(tool, ""))

    def set_role(self, role: str) -> None:
        (self.src_radio if role == "source" else self.tgt_radio).setChecked(True)

    def _on_role(self, button_id: int, checked: bool) -> None:
        if checked:
            self.role = "source" if button_id == 0 else "target"
            c = self.doc.curve(self.role)
            if c is not None:
                self.closed_box.setChecked(c.closed)

    def _on_closed_clicked(self, checked: bool) -> None:
        c = self.doc.curve(self.role)
        if c is not None and c.closed != checked:
            self.curve_edit("closed")

    def _on_lines(self, on: bool) -> None:
        self.show_lines = on
        self._draw_landmarks()

    def curve_edit(self, what: str) -> None:
        c = self.doc.curve(self.role)
        if c is None:
            self.report(f"there is no {self.role} curve yet: draw or load one")
            return
        from ...core.errors import InputError

        try:
            if what == "reverse":
                ed = edits.reverse_curve(self.doc, self.role)
            elif what == "closed":
                ed = edits.set_closed(self.doc, self.role, self.closed_box.isChecked())
            else:
                ed = edits.set_curve(self.doc, self.role, c.resampled(self.n_points),
                                     f"Resample {self.role}")
        except InputError as exc:
            self.report(str(exc))
            return
        self.push(ed)

    def keyPressEvent(self, ev):
        if self.tool == "polyline" and ev.key() in (Qt.Key.Key_Return, Qt.Key.Key_Enter):
            self.dispatcher.polyline.finish()
        elif ev.key() == Qt.Key.Key_Escape:
            self.dispatcher.polyline.cancel()
        else:
            super().keyPressEvent(ev)

    def fit_view(self) -> None:
        """Zoom to both curves; on an empty canvas, the default box (:data:`EMPTY_BOX`)."""
        pts = [c.points for c in (self.doc.source, self.doc.target) if c is not None]
        if not pts:
            (x0, x1), (y0, y1) = EMPTY_BOX
            self.view_box.setRange(xRange=(x0, x1), yRange=(y0, y1), padding=0)
            return
        allp = np.vstack(pts)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        pad = 0.08 * max(float(np.max(hi - lo)), 1e-6)
        self.view_box.setRange(xRange=(lo[0] - pad, hi[0] + pad),
                               yRange=(lo[1] - pad, hi[1] + pad), padding=0)

    # -- drawing --------------------------------------------------------------------------
    def _on_curve_changed(self, _value) -> None:
        c = self.doc.curve(self.role)
        if c is not None:
            self.closed_box.setChecked(c.closed)
        elif self.doc.source is None and self.doc.target is None:
            # File ▸ New after a closed example: the next strokes are open, as at first
            self.closed_box.setChecked(False)
        shown = {r for r in ("source", "target") if self.doc.curve(r) is not None}
        # a curve that appears outside the view (an edit from the list, a script) is
        # brought into view; a drawn one is inside it already, and the view stays put, so
        # the next stroke is drawn at the scale the user sees
        if shown - self._had_curves and not self._all_in_view():
            self.fit_view()
        self._had_curves = shown

    def _all_in_view(self) -> bool:
        (x0, x1), (y0, y1) = self.view_box.viewRange()
        for c in (self.doc.source, self.doc.target):
            if c is None:
                continue
            lo, hi = c.points.min(axis=0), c.points.max(axis=0)
            if lo[0] < x0 or hi[0] > x1 or lo[1] < y0 or hi[1] > y1:
                return False
        return True

    def _on_landmarks(self, _value) -> None:
        if self.dispatcher.busy:
            if not self._marker_timer.isActive():
                self._marker_timer.start()
            return
        self._marker_timer.stop()
        self._draw_landmarks()

    def _on_output(self, _value) -> None:
        if any(not p.matched for p in self.doc.landmarks):  # predicted partners move
            self._draw_landmarks()

    def _on_doc(self, _value) -> None:
        starts, brushes = [], []
        for item, c, col in ((self._src_item, self.doc.source, palette.SOURCE_COLOR),
                             (self._tgt_item, self.doc.target, palette.TARGET_COLOR)):
            if c is None:
                item.setData([], [])
                continue
            pts, _ = c.nodes()
            item.setData(pts[:, 0], pts[:, 1])
            starts.append(c.points[0])
            brushes.append(pg.mkBrush(qcolor(col)))
        if starts:
            sp = np.asarray(starts)
            self._starts.setData(pos=sp, brush=brushes, symbol="s",
                                 pen=pg.mkPen("k", width=1))
        else:
            self._starts.setData([])
        self._draw_landmarks()

    def _layout_labels(self, *_args) -> None:
        """Put every label where it overlaps no marker and no other label (in pixels).

        Runs after every zoom and pan too: the free spots depend on the scale.
        """
        pts = self._label_at
        if not len(pts):
            self._label_layer.set_labels([], np.zeros((0, 2)))
            return
        to_scene = ViewToScene(self.view_box)
        px = to_scene(pts)
        if not (np.all(np.isfinite(px))) or not to_scene.invertible:
            return  # the view has no size yet
        # the curves' start squares are markers too
        starts = [c.points[0][:2] for c in (self.doc.source, self.doc.target)
                  if c is not None]
        others = to_scene(np.array(starts).reshape(-1, 2))
        texts = self._label_texts
        self._label_layer.place(texts, px, MARKER_SIZE / 2, other_markers=others)


    def marker_pixels(self) -> np.ndarray:
        """Marker centres in scene pixels: (m, 2) array."""
        if not len(self._label_at):
            return np.zeros((0, 2))
        return ViewToScene(self.view_box)(self._label_at)

    def drawn_markers(self) -> list[tuple[int, int, tuple[float, float], str, object]]:
        """``(pair, side, (x, y), symbol, pen)`` of every marker the scatter items show,
        pair by pair, source first (what is on screen, for the tests)."""
        out = []
        for key, item in self._marker_items.items():
            for spot in item.points():
                k = int(spot.data())
                out.append((k, key, (spot.pos().x(), spot.pos().y()), spot.symbol(),
                            spot.pen()))
        out.sort(key=lambda row: row[0])
        ids = self._marker_ids
        return [(int(ids[k, 0]), int(ids[k, 1]), xy, symbol, marker_pen)
                for k, _key, xy, symbol, marker_pen in out]

    def _draw_landmarks(self) -> None:
        """Markers, labels and partner lines of every pair.

        Array work throughout: one curve sampling per side, one scatter item per look
        (:meth:`_marker_item`, updated only where its markers changed), the label texts
        from kept names, and every label drawn by one item
        (:class:`~morph_app.gui.common.label_layer.LabelLayer`, which updates its placement).
        """
        doc = self.doc
        n = len(doc.landmarks)
        params, matched = self._pair_params()
        crossed = np.zeros(n, dtype=bool)
        crossed[list(doc.crossings().indices)] = True
        pts = self._marker_points(params)
        sides = [side for side in (0, 1) if side in pts]
        ns = len(sides)
        at = np.empty((n * ns, 2))
        for j, side in enumerate(sides):
            at[j::ns] = pts[side][:, :2]
        pair = np.repeat(np.arange(n), ns)
        side_of = np.tile(np.array(sides, dtype=int), n)
        m_matched = matched[pair] | (side_of == 0)  # a source marker is always placed
        m_crossed = crossed[pair]
        names = self._pair_names(n)
        texts = [names[i] for i in pair.tolist()]
        for k in np.flatnonzero(~m_matched | m_crossed).tolist():
            texts[k] = (names[pair[k]] + ("" if m_matched[k] else "?")
                        + ("!" if m_crossed[k] else ""))
        self._label_texts = texts
        self._label_at = at
        self._marker_ids = np.c_[pair, side_of]
        looks = side_of * 4 + m_matched * 2 + m_crossed
        for code in set(np.unique(looks).tolist()) | {
                side * 4 + mt * 2 + cr for side, mt, cr in self._marker_items}:
            key = (code // 4, bool(code & 2), bool(code & 1))
            idx = np.flatnonzero(looks == code)
            drawn = self._marker_drawn.get(key)
            if drawn is not None and np.array_equal(drawn[0], idx) and \
                    np.array_equal(drawn[1], at[idx]):
                continue  # this look's markers did not change (the other side moved)
            # only the points of a new look are looked up again (a pair added, deleted
            # or moved keeps the others' atlas entries)
            set_points(self._marker_item(key), at[idx], data=idx)
            self._marker_drawn[key] = (idx, at[idx])
        self._layout_labels()
        if self.show_lines and 0 in pts and 1 in pts and n:
            pp = np.empty((2 * n, 2))
            pp[0::2], pp[1::2] = pts[0][:, :2], pts[1][:, :2]
            self._lines.setData(pp[:, 0], pp[:, 1], connect="pairs")
        else:
            self._lines.setData([], [])

    def _pair_names(self, n: int) -> list[str]:
        """``palette.label_for(i)`` of the first ``n`` pairs (kept between draws)."""
        names = self._names
        if len(names) < n:
            names.extend(palette.label_for(i) for i in range(len(names), n))
        return names

    def _marker_item(self, key: tuple[int, bool, bool]) -> pg.ScatterPlotItem:
        """The scatter item of the markers of one look ``(side, matched, crossed)``."""
        item = self._marker_items.get(key)
        if item is None:
            side, matched, crossed = key
            marker_pen, brush = self._marker_style(side, matched, crossed)
            symbol = "o" if side == 0 else ("t" if matched else "t1")
            item = pg.ScatterPlotItem(size=MARKER_SIZE, pxMode=True, symbol=symbol,
                                      pen=marker_pen, brush=brush)
            self.plot_item.addItem(item)
            self._marker_items[key] = item
        return item

    def _marker_style(self, side: int, matched: bool, crossed: bool):
        """The (pen, brush) of a marker: one object per look, kept (the pen depends on
        ``matched, crossed`` only, the brush on ``side, matched``)."""
        pen_key, brush_key = ("pen", matched, crossed), ("brush", side, matched)
        if pen_key not in self._marker_styles:
            edge = (0.85, 0.05, 0.05, 1.0) if crossed else palette.LANDMARK_EDGE
            self._marker_styles[pen_key] = pen(edge, 2.5 if crossed else 1.5,
                                               dash=not matched)
        if brush_key not in self._marker_styles:
            self._marker_styles[brush_key] = (
                pg.mkBrush(qcolor(palette.SOURCE_COLOR if side == 0
                                  else palette.TARGET_COLOR)) if matched
                else pg.mkBrush(255, 255, 255, 200))
        return self._marker_styles[pen_key], self._marker_styles[brush_key]
