"""Correspondence lines and self-crossing markers over the morph view (issue 21, 1–2).

:class:`MorphOverlays` adds its options to the morph view's option bar and redraws with
the view (``MorphView.sigRedrawn``):

- **Lines** joins every k-th material point across frames: in the strobe view point ``k``
  of each shown shape to point ``k`` of the next; in the single view point ``k`` of the
  source to point ``k`` of the shown frame and on to point ``k`` of the target (the frames
  share their sampling, so point ``k`` of every frame is the same material point).
- **Crossings** marks where a shown in-between crosses itself while neither key does
  (:func:`~morph_app.model.curves.frame_overlays.crossing_report` over the solve's frames), and
  says so once per result through ``sigMessage`` (the status bar).
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QObject, Signal
from PySide6.QtWidgets import QCheckBox, QSpinBox

from ...model.curves.frame_overlays import (
    CrossingReport,
    correspondence_segments,
    crossing_report,
    shape_crossings,
)
from ..common.style import pen
from .morph_view import MorphView

__all__ = ["MorphOverlays", "DEFAULT_STEP", "LINE_COLOR", "MARKER_COLOR"]

DEFAULT_STEP = 8
MAX_STEP = 100
LINE_COLOR = (0.35, 0.35, 0.35, 1.0)
MARKER_COLOR = (0.85, 0.05, 0.05, 1.0)


class MorphOverlays(QObject):
    """Correspondence lines and crossing markers for one :class:`MorphView`.

    Signals
    -------
    sigMessage(str) : a result's in-betweens cross themselves (the note for the status bar).
    """

    sigMessage = Signal(str)

    def __init__(self, view: MorphView, parent=None):
        super().__init__(parent or view)
        self.view = view
        self.report = CrossingReport()
        self.lines = QCheckBox("Lines")
        self.lines.setToolTip("Correspondence lines: join the same material points across "
                              "the frames (every k-th point); also used by File ▸ Export")
        self.step = QSpinBox()
        self.step.setRange(1, MAX_STEP)
        self.step.setValue(DEFAULT_STEP)
        self.step.setPrefix("every ")
        self.step.setToolTip("k: draw a correspondence line at every k-th point")
        self.crossings = QCheckBox("Crossings")
        self.crossings.setChecked(True)
        self.crossings.setToolTip("Mark where an in-between crosses itself while neither key "
                                  "does")
        for w in (self.lines, self.step, self.crossings):
            view.options_bar.add_widget(w)
        plot = view.plot.getPlotItem()
        self.line_item = pg.PlotCurveItem(pen=pen(LINE_COLOR, 1.0, alpha=0.45),
                                          connect="pairs")
        self.line_item.setZValue(-5)  # under the curves
        self.marker_item = pg.ScatterPlotItem(size=13, symbol="x", pxMode=True,
                                              pen=pg.mkPen(color=(217, 13, 13), width=2.5),
                                              brush=pg.mkBrush(217, 13, 13))
        self.marker_item.setZValue(20)
        plot.addItem(self.line_item)
        plot.addItem(self.marker_item)
        self.lines.toggled.connect(lambda _on: self.redraw())
        self.step.valueChanged.connect(lambda _k: self.redraw())
        self.crossings.toggled.connect(lambda _on: self.redraw())
        view.doc.events.output.connect(self._on_output)
        view.sigRedrawn.connect(self.redraw)
        self._on_output(view.doc.output)

    @property
    def correspondence_step(self) -> int:
        """k when lines are on, 0 when off (what an export takes)."""
        return self.step.value() if self.lines.isChecked() else 0

    @property
    def marks_crossings(self) -> bool:
        """Whether crossings are marked (what an export takes)."""
        return self.crossings.isChecked()

    def _on_output(self, output) -> None:
        if output is None:
            self.report = CrossingReport()
        else:
            self.report = output.crossings  # found in the worker
            if self.report is None:
                self.report = crossing_report(output.frames, output.request.source.closed)
            if self.report:
                self.sigMessage.emit(self.report.message())
        self.redraw()

    def line_segments(self) -> np.ndarray:
        """The correspondence segments drawn now, interleaved (2m, 2); empty when off."""
        v = self.view
        if not self.lines.isChecked() or v.output is None or v.frames is None:
            return np.zeros((0, 2))
        shown = [s[:, :2] for s in v.current_shapes()]
        if len(shown) == 1:  # source → the shown frame → target
            shown = [v.frames[0, :, :2], shown[0], v.frames[-1, :, :2]]
        return correspondence_segments(np.stack(shown), self.step.value())

    def marker_points(self) -> np.ndarray:
        """Crossing points of the shown in-betweens (m, 2); empty when none or off."""
        v = self.view
        out = v.output
        if not self.crossings.isChecked() or out is None or self.report.keys_cross:
            return np.zeros((0, 2))
        if not self.report:
            return np.zeros((0, 2))  # no stored frame crosses: no marker flickers in
        closed = out.request.source.closed
        times = v.shown_times()
        pts = [shape_crossings(s, closed) for t, s in zip(times, v.current_shapes(),
                                                          strict=True)
               if 0.0 < t < 1.0]
        return np.vstack(pts) if pts else np.zeros((0, 2))

    def redraw(self) -> None:
        seg = self.line_segments()
        if len(seg):
            self.line_item.setData(seg[:, 0], seg[:, 1], connect="pairs")
        else:
            self.line_item.setData([], [])
        pts = self.marker_points()
        if len(pts):
            self.marker_item.setData(pos=pts)
        else:
            self.marker_item.setData([])
