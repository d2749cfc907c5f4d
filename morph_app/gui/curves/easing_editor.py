"""The Timing panel: the morph's easing (a small editable plot) and held frames.

The choice is the document's :class:`~morph_app.animation.timing.Timing`, changed by undoable
:func:`~morph_app.model.curves.edits.set_timing` edits, saved in the project, and used by playback
(:class:`~morph_app.model.curves.timing_state.PlaybackClock`) and by every export. The plot shows
``t = e(u)``: clock time across, geodesic time up. A custom curve's inner control points
are dragged with the mouse (x stays between the neighbours, y never falls below the point
before nor rises above the point after, so the curve stays monotone); the curve between
them is the core's monotone cubic.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pyqtgraph as pg
from PySide6.QtWidgets import (
    QComboBox,
    QFormLayout,
    QHBoxLayout,
    QPushButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from ...animation.timing import MIN_SPACING, Easing, EasingCurve, Timing
from ...core.errors import InputError
from ...model.curves import edits
from ...model.curves.document import Document
from ..common.style import make_plot, pen

__all__ = ["TimingPanel", "EASING_WORDS", "MAX_HOLD_SPIN"]

EASING_WORDS = {Easing.LINEAR: "Linear", Easing.EASE_IN: "Ease in",
                Easing.EASE_OUT: "Ease out", Easing.EASE_IN_OUT: "Ease in-out",
                Easing.CUSTOM: "Custom curve"}
MAX_HOLD_SPIN = 1000  # the spin box's bound; the core allows more from files
_CURVE_SAMPLES = 101
_GAP = 1e-3  # dragged points keep this far from their neighbours in x (≫ MIN_SPACING)


class _Handles(pg.ScatterPlotItem):
    """Control points that report drags: ``on_drag(index, x, y, phase)``."""

    def __init__(self, on_drag, **kw):
        super().__init__(**kw)
        self.on_drag = on_drag
        self._index: int | None = None

    def mouseDragEvent(self, ev):  # pyqtgraph's name
        if ev.isStart():
            hit = self.pointsAt(ev.buttonDownPos())
            if len(hit) == 0:
                ev.ignore()
                return
            self._index = int(hit[0].index())
        if self._index is None:
            ev.ignore()
            return
        ev.accept()
        p = ev.pos()
        phase = "start" if ev.isStart() else "finish" if ev.isFinish() else "move"
        self.on_drag(self._index, float(p.x()), float(p.y()), phase)
        if ev.isFinish():
            self._index = None


class TimingPanel(QWidget):
    """Easing and holds of the document's morph.

    Parameters
    ----------
    doc : Document
    push : callable
        Pushes an Edit (the window's ``push``).
    """

    def __init__(self, doc: Document, push: Callable[[edits.Edit], None], parent=None):
        super().__init__(parent)
        self.doc = doc
        self._push = push
        self._updating = False
        self._drag_key: int | None = None
        self.kind = QComboBox()
        for e, words in EASING_WORDS.items():
            self.kind.addItem(words, e.value)
        self.kind.setToolTip("How the morph's time runs: evenly, starting slowly, ending "
                             "slowly, both, or a curve you shape in the plot")
        self.hold_start = QSpinBox()
        self.hold_end = QSpinBox()
        for box, words in ((self.hold_start, "source"), (self.hold_end, "target")):
            box.setRange(0, MAX_HOLD_SPIN)
            box.setSuffix(" frames")
            box.setToolTip(f"Frames of the {words} held before/after the morph (playback "
                           "counts 25 per second; exports add them as frames)")
        self.add_btn = QPushButton("Add point")
        self.add_btn.setToolTip("Add a control point to the custom curve where it has the "
                                "widest gap")
        self.remove_btn = QPushButton("Remove point")
        self.plot = make_plot()
        self.plot.setMinimumHeight(120)
        item = self.plot.getPlotItem()
        item.setLabel("bottom", "clock u")
        item.setLabel("left", "morph t")
        item.getViewBox().setRange(xRange=(0, 1), yRange=(0, 1), padding=0.05)
        item.getViewBox().setMouseEnabled(False, False)
        item.getViewBox().disableAutoRange()  # the unit square, whatever the curve
        item.addItem(pg.PlotCurveItem([0, 1], [0, 1], pen=pen((0.6, 0.6, 0.6, 1.0), 1.0,
                                                              dash=True)))
        self.curve = pg.PlotCurveItem(pen=pen((0.16, 0.44, 0.80, 1.0), 2.0))
        self.handles = _Handles(self._on_drag, size=11, pxMode=True,
                                pen=pg.mkPen("k", width=1.2), brush=pg.mkBrush(255, 200, 60))
        item.addItem(self.curve)
        item.addItem(self.handles)
        form = QFormLayout()
        form.addRow("Easing", self.kind)
        form.addRow("Hold source", self.hold_start)
        form.addRow("Hold target", self.hold_end)
        buttons = QHBoxLayout()
        buttons.addWidget(self.add_btn)
        buttons.addWidget(self.remove_btn)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addLayout(form)
        lay.addWidget(self.plot, 1)
        lay.addLayout(buttons)
        self.kind.currentIndexChanged.connect(self._on_kind)
        self.hold_start.valueChanged.connect(lambda _v: self._on_holds())
        self.hold_end.valueChanged.connect(lambda _v: self._on_holds())
        self.add_btn.clicked.connect(self.add_point)
        self.remove_btn.clicked.connect(self.remove_point)
        doc.events.timing.connect(self._show)
        self._show(doc.timing)

    # -- edits --------------------------------------------------------------------------
    def set_timing(self, timing: Timing, merge_key=None) -> None:
        self._push(edits.set_timing(self.doc, timing, merge_key))

    def set_kind(self, kind: str) -> None:
        self.kind.setCurrentIndex(self.kind.findData(Easing(kind).value))

    def _on_kind(self, _index: int) -> None:
        if self._updating:
            return
        kind = Easing(self.kind.currentData())
        old = self.doc.timing
        if kind is Easing.CUSTOM and old.easing.kind is not Easing.CUSTOM:
            # start from the curve chosen before, so the switch changes nothing yet
            xs = np.array([0.25, 0.5, 0.75])
            easing = EasingCurve(kind, tuple(zip(xs, old.easing(xs), strict=True)))
        else:
            easing = old.easing if kind is old.easing.kind else EasingCurve(kind)
        self.set_timing(Timing(easing, old.hold_start, old.hold_end))

    def _on_holds(self) -> None:
        if self._updating:
            return
        old = self.doc.timing
        self.set_timing(Timing(old.easing, self.hold_start.value(), self.hold_end.value()))

    def inner_points(self) -> list[tuple[float, float]]:
        """The custom curve's movable control points (the ends (0, 0), (1, 1) are fixed)."""
        return [p for p in self.doc.timing.easing.points if 0.0 < p[0] < 1.0]

    def move_point(self, i: int, x: float, y: float, merge_key=None) -> None:
        """Move inner point ``i`` to ``(x, y)``, clamped so the curve stays monotone."""
        pts = self.doc.timing.easing.points
        k = i + 1  # index among all points (0 is the fixed start)
        if not 1 <= k < len(pts) - 1:
            raise InputError(f"there is no movable control point {i}")
        x = min(max(x, pts[k - 1][0] + _GAP), pts[k + 1][0] - _GAP)
        y = min(max(y, pts[k - 1][1]), pts[k + 1][1])
        new = list(pts)
        new[k] = (x, y)
        old = self.doc.timing
        self.set_timing(Timing(EasingCurve(Easing.CUSTOM, tuple(new)), old.hold_start,
                               old.hold_end),
                        merge_key)

    def add_point(self) -> None:
        """Add a point on the curve in the middle of the widest gap (custom curves)."""
        old = self.doc.timing
        if old.easing.kind is not Easing.CUSTOM:
            self.set_kind(Easing.CUSTOM.value)
            return
        pts = list(old.easing.points)
        xs = np.array([p[0] for p in pts])
        j = int(np.argmax(np.diff(xs)))
        if xs[j + 1] - xs[j] < 4 * max(_GAP, MIN_SPACING):
            return
        x = 0.5 * (xs[j] + xs[j + 1])
        pts.insert(j + 1, (float(x), float(old.easing(x))))
        self.set_timing(Timing(EasingCurve(Easing.CUSTOM, tuple(pts)), old.hold_start,
                               old.hold_end))

    def remove_point(self) -> None:
        """Remove the last inner point of a custom curve."""
        old = self.doc.timing
        inner = self.inner_points()
        if old.easing.kind is not Easing.CUSTOM or not inner:
            return
        pts = [p for p in old.easing.points if p != inner[-1]]
        self.set_timing(Timing(EasingCurve(Easing.CUSTOM, tuple(pts)), old.hold_start,
                               old.hold_end))

    def _on_drag(self, index: int, x: float, y: float, phase: str) -> None:
        if phase == "start":
            self._drag_key = edits.new_merge_key()
        inner = self.inner_points()
        if 0 <= index - 1 < len(inner):  # handle 0 is the fixed start point
            self.move_point(index - 1, x, y, self._drag_key)

    # -- view ---------------------------------------------------------------------------
    def _show(self, timing: Timing) -> None:
        self._updating = True
        try:
            self.kind.setCurrentIndex(self.kind.findData(timing.easing.kind.value))
            self.hold_start.setValue(min(timing.hold_start, MAX_HOLD_SPIN))
            self.hold_end.setValue(min(timing.hold_end, MAX_HOLD_SPIN))
        finally:
            self._updating = False
        u = np.linspace(0.0, 1.0, _CURVE_SAMPLES)
        self.curve.setData(u, timing.easing(u))
        custom = timing.easing.kind is Easing.CUSTOM
        if custom:
            pts = np.array(timing.easing.points)
            self.handles.setData(pos=pts)
        else:
            self.handles.setData([])
        self.remove_btn.setEnabled(custom and bool(self.inner_points()))
