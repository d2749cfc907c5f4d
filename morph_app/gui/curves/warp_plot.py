"""The warp plot: φ against t, the identity, and the landmark targets as crosses."""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer
from PySide6.QtWidgets import QLabel, QVBoxLayout, QWidget

from ...core.warp import Warp
from ...model import palette
from ...model.curves.document import Document
from ..common.scatter_points import set_points
from ..common.style import make_plot, pen

__all__ = ["WarpPlot", "unwrapped_targets", "LEGEND_HTML"]

_LATER_MS = 30
_AFTER_MS = 8  # a full result's redraw: after the morph view has painted its own

LEGEND_HTML = ("<b>Warp φ</b>&nbsp; <span style='color:#296fcc'>━&nbsp;φ</span> "
               "<span style='color:#808080'>┅&nbsp;identity</span> "
               "<span style='color:#8c26a6'>━&nbsp;λ&nbsp;=&nbsp;0</span> "
               "<span style='color:#ff0000'>✖&nbsp;landmarks</span> "
               "<span style='color:#787878'>○&nbsp;predicted</span>")


def unwrapped_targets(warp, pairs, closed: bool) -> np.ndarray:
    """Landmark ``(s0, s1)`` as points of the plot: ``s1`` moved by whole turns next to
    φ(s0) on a circle map (stored unwrapped, docs/design.md "Conventions"). (L, 2) array."""
    pts = np.asarray(pairs, dtype=float).reshape(-1, 2).copy()
    if closed and len(pts) and warp is not None:
        phi = np.asarray(warp(pts[:, 0]), dtype=float)
        pts[:, 1] += np.round(phi - pts[:, 1])
    return pts


class WarpPlot(QWidget):
    """φ of the last result (and of the λ = 0 comparison, faint) with landmark targets."""

    def __init__(self, doc: Document, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.plot = make_plot(aspect=False)
        item = self.plot.getPlotItem()
        # a legend would sit on the data somewhere, and a plot title is cut at the dock's
        # width: a wrapping label above the plot says what is what, always in full
        self.legend = QLabel(LEGEND_HTML)
        self.legend.setWordWrap(True)
        self.legend.setTextFormat(Qt.TextFormat.RichText)
        self.legend.setAlignment(Qt.AlignmentFlag.AlignCenter)
        item.setLabel("bottom", "source parameter t")
        item.setLabel("left", "target parameter φ(t)")
        self.identity = item.plot([0, 1], [0, 1], pen=pen((0.5, 0.5, 0.5, 1), 1, dash=True),
                                  name="identity")
        self.baseline = item.plot([], [], pen=pen((0.55, 0.15, 0.65, 1), 1.2, alpha=0.5),
                                  name="λ = 0")
        self.curve = item.plot([], [], pen=pen(palette.SOURCE_COLOR, 2.2), name="φ")
        self.targets = pg.ScatterPlotItem(symbol="x", size=13, pen=pg.mkPen("r", width=2),
                                          brush=pg.mkBrush("r"), name="landmarks")
        self.predicted = pg.ScatterPlotItem(symbol="o", size=9, pen=pg.mkPen((120, 120, 120)),
                                            brush=None)
        item.addItem(self.targets)
        item.addItem(self.predicted)
        self.plot.setToolTip("φ maps source parameters to target parameters; crosses are the "
                             "landmark targets (s0, s1)")
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(0)
        lay.addWidget(self.legend)
        lay.addWidget(self.plot, 1)
        doc.events.output.connect(self._on_output)
        # a landmark drag moves the crosses at mouse rate: redraw at most every _LATER_MS
        self._later = QTimer(self)
        self._later.setSingleShot(True)
        self._later.setInterval(_LATER_MS)
        self._later.timeout.connect(self._refresh)
        doc.events.landmarks.connect(lambda _v: self._later.isActive() or self._later.start())
        self._refresh()

    def _on_output(self, out) -> None:
        # a drag's previews: at most every 30 ms; a full result: a few ms later, after the
        # morph view's repaint (a zero delay runs in the same pass: one UI block for both)
        if out is not None and out.request.preview:
            if not self._later.isActive():
                self._later.start()
            return
        self._later.start(_AFTER_MS)

    def _refresh(self, _value=None) -> None:
        self._later.stop()
        self._later.setInterval(_LATER_MS)
        out = self.doc.output
        closed = bool(self.doc.source is not None and self.doc.source.closed)
        warp = None
        if out is None:
            self.curve.setData([], [])
            self.baseline.setData([], [])
            self.identity.setData([0, 1], [0, 1])
        else:
            warp = out.result.warp
            if closed and warp.values[0] > 0.5:
                # a seed just below the seam (φ(0) = 0.99…) is drawn one turn down, near
                # the identity, instead of as a line from 1 to 2
                warp = Warp(warp.t, warp.values - 1.0, closed=True)
            self.curve.setData(np.asarray(warp.t), np.asarray(warp.values))
            v0 = float(warp.values[0]) if closed else 0.0
            self.identity.setData([0, 1], [v0, v0 + 1])
            if out.baseline_result is not None:
                b = out.baseline_result.warp
                vals = np.asarray(b.values)
                if closed:  # show it on the same turn as φ
                    vals = vals + np.round(v0 - vals[0])
                self.baseline.setData(np.asarray(b.t), vals)
            else:
                self.baseline.setData([], [])
        # the document's arrays (shared with the canvas and the list), and the points
        # updated in place: a thousand crosses are not rebuilt on every edit
        params, matched = self.doc.pair_param_array()
        set_points(self.targets, unwrapped_targets(warp, params[matched], closed))
        set_points(self.predicted, unwrapped_targets(warp, params[~matched], closed))
