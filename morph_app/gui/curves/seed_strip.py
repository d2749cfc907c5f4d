"""The start-point strip under the morph: why a closed match starts where it does.

Every other tool makes an animator pick a closed shape's first vertex by hand. Here the
seed search's own screen (:class:`morph_app.core.problem.SeedCosts`) is drawn as a strip:
the cost of the best match from each start point on the target, the seeds the search
refined, and the one it chose. A click asks for another start: a landmark pair from the
source's start to that point (a new pair, or the one already at the source's start).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import QVBoxLayout, QWidget

from ...model import palette
from ...model.curves import edits
from ...model.curves.document import Document
from ..common.style import make_plot, pen, qcolor

__all__ = ["SeedStrip", "STRIP_HEIGHT"]

STRIP_HEIGHT = 112  # pixels: a strip (title, costs, axis), not a second plot
_CHOSEN_COLOR = (200, 30, 30)
_REFINED_COLOR = (30, 90, 200)
_STALE_ALPHA = 0.35
_LATER_MS = 30  # a drag's previews: at most one redraw per this many ms
_AFTER_MS = 8  # a full result: after the morph view's own paint pass


class SeedStrip(QWidget):
    """Cost per start point of the last closed match; a click forces a start.

    Parameters
    ----------
    doc : Document
        Observed: each solve output redraws the strip; open curves hide it.
    push : callable
        ``push(edit)``, the window's way of applying an edit (undoable).

    Signals
    -------
    sigMessage(str) : a status line for the window.
    """

    sigMessage = Signal(str)

    def __init__(self, doc: Document, push: Callable, parent=None):
        super().__init__(parent)
        self.doc = doc
        self._push = push
        self.seed_costs = None  # the SeedCosts drawn
        self.caption = ""  # what the strip's title says
        self.stale = False  # drawn from an earlier solve (the start is fixed now)
        self.plot = make_plot(aspect=False)
        item = self.plot.getPlotItem()
        item.setTitle(None)
        item.setLabel("bottom", "start point on the target φ(0)")
        item.setLabel("left", "cost")
        item.getViewBox().setMouseEnabled(x=False, y=False)
        item.hideButtons()  # no auto-range "A": the strip always shows the whole ring
        item.setXRange(0.0, 1.0, padding=0.01)
        self.plot.setFixedHeight(STRIP_HEIGHT)
        self.plot.setToolTip(
            "Cost of the best match from each start point on the target (the seed "
            "search's screen); blue: start points it refined, red: the one it chose. "
            "Click to make the morph start elsewhere (adds a landmark pair at the "
            "source's start)")
        self._costs = pg.PlotCurveItem(pen=pen(palette.TARGET_COLOR, 1.5))
        self._dots = pg.ScatterPlotItem(size=5, pen=None,
                                        brush=pg.mkBrush(qcolor(palette.TARGET_COLOR)))
        self._refined = pg.ScatterPlotItem(size=9, symbol="t1", pen=pg.mkPen("k", width=0.8),
                                           brush=pg.mkBrush(*_REFINED_COLOR))
        self._chosen = pg.InfiniteLine(angle=90, movable=False,
                                       pen=pg.mkPen(_CHOSEN_COLOR, width=2))
        for it in (self._costs, self._dots, self._refined, self._chosen):
            item.addItem(it)
        # the caption is the plot's title: a QLabel's new text each result re-laid out the
        # whole morph view (a 40-50 ms block of the UI thread per closed result)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(0)
        lay.addWidget(self.plot)
        self.plot.scene().sigMouseClicked.connect(self._on_click)
        # a result is drawn here a few ms after the morph view has painted it, and a drag's
        # previews at most every _LATER_MS: a separate paint pass, not added to the morph's
        self._pending = None
        self._later = QTimer(self)
        self._later.setSingleShot(True)
        self._later.timeout.connect(self.flush)
        doc.events.output.connect(self._on_output_later)
        doc.events.source.connect(lambda _v: self._on_curves())
        self.setVisible(False)

    # -- what is shown ----------------------------------------------------------------------
    def _on_curves(self) -> None:
        if self.doc.source is None or not self.doc.source.closed:
            self._show(None)

    def _on_output_later(self, output) -> None:
        if output is None:
            return
        self._pending = output
        preview = output is not None and output.request.preview
        if preview and self._later.isActive():
            return
        self._later.start(_LATER_MS if preview else _AFTER_MS)

    def flush(self) -> None:
        """Draw the last solve output now (otherwise a few ms after it arrived)."""
        self._later.stop()
        output, self._pending = self._pending, None
        self._on_output(output)

    def _on_output(self, output) -> None:
        result = getattr(output, "result", None)
        if result is None:
            return  # no result yet (a solve started): the last screen stays till the next
        if not getattr(result, "closed", False):
            self._show(None)
            return
        costs = getattr(result, "seed_costs", None)
        if costs is None and self.seed_costs is not None:
            # a pair at the source's start fixed the seed: no search ran; the last screen
            # stays, faded, with the start the pair fixed
            self._show(self.seed_costs, stale=True,
                       chosen=float(np.mod(result.warp.values[0], 1.0)))
            return
        self._show(costs)

    def _show(self, costs, stale: bool = False, chosen: float | None = None) -> None:
        self.seed_costs, self.stale = costs, stale
        if costs is None:
            if self.isVisible():
                self.setVisible(False)
            return
        ok = np.isfinite(costs.costs)
        x, y = costs.seeds[ok], costs.costs[ok]
        alpha = _STALE_ALPHA if stale else 1.0
        self._costs.setPen(pen(palette.TARGET_COLOR, 1.5, alpha=alpha))
        # the screen is a ring: close it over the seam so the last seed joins the first
        self._costs.setData(np.append(x, x[0] + 1.0) if len(x) else x,
                            np.append(y, y[0]) if len(y) else y)
        self._dots.setData(x, y)
        self._dots.setOpacity(alpha)
        on_ring = np.interp(costs.refined, np.append(x, x[0] + 1.0),
                            np.append(y, y[0])) if len(x) else costs.refined
        self._refined.setData(costs.refined, on_ring)
        self._refined.setOpacity(alpha)
        self._chosen.setValue(costs.chosen if chosen is None else chosen)
        where = "reversed target" if costs.reversed else "target"
        if stale:
            caption = (f"start fixed at {self._chosen.value():.3f} by the pair at the "
                       "source's start (the search's last screen, faded)")
        else:
            caption = (f"start {costs.chosen:.3f} on the {where}: best of {len(x)} start "
                       f"points screened on {costs.samples} samples, "
                       f"{len(costs.refined)} refined")
        if caption != self.caption:
            self.caption = caption
            self.plot.getPlotItem().setTitle(caption, size="8pt", color="#555")
        if not self.isVisible():
            self.setVisible(True)

    # -- a click forces a start ----------------------------------------------------------
    def _on_click(self, ev) -> None:
        if self.seed_costs is None or ev.button() != Qt.MouseButton.LeftButton:
            return
        vb = self.plot.getPlotItem().getViewBox()
        if not vb.sceneBoundingRect().contains(ev.scenePos()):
            return
        self.force_start(vb.mapSceneToView(ev.scenePos()).x())

    def force_start(self, seed: float) -> None:
        """Ask the match to start at ``seed`` on the target (in the strip's parameters):
        the pair at the source's start moves there, or a new one is added
        (:func:`morph_app.model.curves.edits.force_start`)."""
        if self.seed_costs is None:
            return
        _s0, s1 = self.seed_costs.forced_pair(seed)
        hard_before = self.doc.settings.landmark_mode.value == "hard"
        self._push(edits.force_start(self.doc, s1))
        how = ("a hard landmark pair" if self.doc.settings.landmark_mode.value == "hard"
               else f"a soft landmark pair (λ = {self.doc.settings.lam:g})")
        extra = "" if hard_before or how.startswith("a soft") else \
            "; landmarks are hard now (λ was 0), undo takes it back"
        self.sigMessage.emit(f"start asked at {s1:.3f} on the target: {how} at the "
                             f"source's start{extra}")
