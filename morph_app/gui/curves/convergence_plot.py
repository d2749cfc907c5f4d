"""The convergence plot: energy per gradient-descent step, updated live from the worker."""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QVBoxLayout, QWidget

from ...core.options import Method
from ...model import palette
from ...model.words import method_words
from ..common.style import make_plot, pen

__all__ = ["ConvergencePlot"]

_LIVE_MS = 250
_AFTER_MS = 16  # a finished solve's trace: after the morph and warp views painted
TITLE_SIZE = "10pt"  # the method's name fits a narrow dock
TITLE_GAP_PX = 10


class ConvergencePlot(QWidget):
    """Energy against step for the running solve; cleared at every new solve.

    A linear axis: refinements often change E(φ) by well under a decade, where a log axis
    has no labels at all."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.plot = make_plot(aspect=False)
        item = self.plot.getPlotItem()
        item.setTitle("Convergence", size=TITLE_SIZE)
        item.setLabel("bottom", "gradient step")
        item.setLabel("left", "energy E(φ)")
        # a gap between the title and the plot: the top tick's label ("0.290") sits
        # inside the plot, half a line above its tick, which otherwise touches the title
        item.showAxis("top")
        top = item.getAxis("top")
        top.setStyle(showValues=False, tickLength=0)
        top.setPen(pg.mkPen(None))
        top.setHeight(TITLE_GAP_PX)

        self.curve = item.plot([], [], pen=pen(palette.TARGET_COLOR, 2), symbol="o",
                               symbolSize=4)
        self.plot.setToolTip("The functional E(φ) at each gradient-descent step of the "
                             "current solve (DP solves report no steps)")
        self.hint = pg.TextItem("gradient descent reports its steps here\n(a DP solve has none)",
                                color=(110, 110, 110), anchor=(0.5, 0.5))
        item.addItem(self.hint)
        self.steps: list[int] = []
        self.energies: list[float] = []
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.plot)
        self._clear = False  # whether the plot shows its empty frame
        self._labelled = None  # the (method, hard) the title and hint say
        self._live = QTimer(self)
        self._live.setSingleShot(True)
        self._live.setInterval(_LIVE_MS)
        self._live.timeout.connect(self._show)
        self.clear()

    def clear(self, _rid=None) -> None:
        self.steps, self.energies = [], []
        self._pending = None
        self._live.stop()
        if self._clear:
            return  # already empty: resetting the range again would repaint the axes
        self._clear = True
        self.curve.setData([], [])
        # an empty plot keeps a fixed, readable frame (steps 0-10, energies 0-1)
        item = self.plot.getPlotItem()
        item.disableAutoRange()
        item.setRange(xRange=(0, 10), yRange=(0, 1), padding=0)
        self.hint.setPos(5, 0.5)
        self.hint.setVisible(True)

    def set_method(self, method: Method, hard: bool = False) -> None:
        """Say which method the solve runs (the status bar names the same one)."""
        method = Method(method)
        if (method, hard) == self._labelled:
            return  # every drag preview starts a solve: an unchanged title repaints nothing
        self._labelled = (method, hard)
        words = method_words(method)
        if method is Method.DP:
            why = "hard landmarks make this a DP solve" if hard else "a DP solve"
            self.hint.setText(f"{why}:\nno gradient steps to show")
        else:
            self.hint.setText("gradient descent reports its steps here")
        self.plot.getPlotItem().setTitle(f"Convergence ({words})", size=TITLE_SIZE)

    def _show(self) -> None:
        self._live.stop()
        if len(self.steps) < 2:
            return
        self._clear = False
        self.hint.setVisible(False)
        self.plot.getPlotItem().enableAutoRange()
        self.curve.setData(np.array(self.steps, dtype=float), np.array(self.energies))

    def add_points(self, _rid: int, batch) -> None:
        """Append ``(step, energy)`` pairs reported by the worker."""
        for step, energy in batch:
            if self.steps and step <= self.steps[-1]:
                continue  # a new descent phase restarts its count: keep one monotone trace
            if not (energy > 0 and np.isfinite(energy)):
                continue
            self.steps.append(int(step))
            self.energies.append(float(energy))
        # one point alone says nothing (and scales the axes oddly); a redraw rescales the
        # axes, so while the solve runs the trace is redrawn at most every _LIVE_MS
        if len(self.steps) > 1 and not self._live.isActive():
            self._live.start()

    def set_history(self, history) -> None:
        """The full trace of a finished solve (``result.history``: energies per step)."""
        e = []
        for h in history or []:
            v = h[-1] if isinstance(h, tuple | list) else h
            try:
                e.append(float(v))
            except (TypeError, ValueError):
                return
        e = [v for v in e if v > 0 and np.isfinite(v)]
        if len(e) > 1:  # a DP solve has a single energy: nothing to plot
            self.steps = list(range(1, len(e) + 1))
            self.energies = e
            self._show()

    def follow(self, controller, solved, doc, method_run) -> None:
        """Trace the solves that ``controller`` runs.

        Cleared and labelled at each start (``method_run()`` is the method the solve runs;
        hard landmarks when the document's mode is hard and a pair is matched), the steps
        as they come, then the whole history when ``solved`` (a ``Signal(SolveOutput)``)
        reports the result.
        """
        self._doc, self._method_run = doc, method_run
        controller.sigStarted.connect(self.clear)
        controller.sigStarted.connect(self._on_started)
        controller.sigSteps.connect(self.add_points)
        solved.connect(self._on_solved)

    def _on_started(self, _rid=None) -> None:
        hard = self._doc.settings.landmark_mode == "hard" and any(
            p.matched for p in self._doc.landmarks)
        self.set_method(self._method_run(), hard)

    def _on_solved(self, out) -> None:
        if out.result.history:
            # a few ms after the result: the rescaled axes repaint then, not in the same UI
            # block as the morph view's first frame (a zero delay runs in the same pass)
            self._pending = out.result.history
            QTimer.singleShot(_AFTER_MS, self, self._show_pending)

    def _show_pending(self) -> None:
        history, self._pending = self._pending, None
        if history is not None:  # None: a new solve started meanwhile (clear)
            self.set_history(history)
