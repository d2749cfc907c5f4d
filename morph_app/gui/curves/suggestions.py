"""Suggested landmark pairs: a "Suggest" job, ghost pairs on the canvas, accept or reject.

:class:`SuggestionPanel` runs :func:`morph_app.core.suggest.suggest_landmarks` for the
document's curves and matched pairs on its own :class:`~morph_app.gui.common.jobs.JobRunner` and
lists what it finds, most confident first. :class:`GhostPairs` draws each pending pair on
the editing canvas as hollow markers on both curves joined by a dashed line, labelled once,
at the line's middle, with the letter it would get ("c?"). Accept pushes an ordinary
undoable add-landmark edit; Reject drops the ghost. A changed curve makes the suggestions
stale: they are cleared.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QHBoxLayout,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from ...model.curves import edits
from ...model.curves.document import Document
from ...model.curves.suggestion_state import DEFAULT_COUNT, Ghost, Pending, suggest_for
from ..common import solver_pool
from ..common.jobs import JobContext, JobRunner

__all__ = ["SuggestionPanel", "GhostPairs"]

_GHOST = (120, 120, 120)


class GhostPairs:
    """Pending suggestions drawn on a canvas plot (hollow markers, dashed link, letters)."""

    def __init__(self, plot_item):
        self.plot_item = plot_item
        self.markers = pg.ScatterPlotItem(size=12, pxMode=True, symbol="o",
                                          pen=pg.mkPen(color=_GHOST, width=2),
                                          brush=pg.mkBrush(255, 255, 255, 60))
        self.links = pg.PlotCurveItem(pen=pg.mkPen(color=_GHOST, width=1.2,
                                                   style=Qt.PenStyle.DashLine),
                                      connect="pairs")
        for it in (self.links, self.markers):
            it.setZValue(15)
            plot_item.addItem(it)
        self.labels: list[pg.TextItem] = []
        self._drawn: tuple | None = None  # what is drawn: (ghosts, source, target)

    def show(self, ghosts: list[Ghost], source, target) -> None:
        """Draw ``ghosts`` on the ``source`` and ``target`` curves (None: draw nothing)."""
        key = (tuple(ghosts), source, target) if ghosts else ()
        old = self._drawn
        if old is not None and len(old) == len(key) and (
                not key or (old[0] == key[0] and old[1] is source and old[2] is target)):
            return  # a landmark drag calls this at every move: an unchanged picture stays
        self._drawn = key
        if not ghosts or source is None or target is None:
            self.markers.setData([])
            self.links.setData([], [])
            for lbl in self.labels:
                lbl.setVisible(False)
            return
        a = source.sample([g.s0 for g in ghosts])[:, :2]
        b = target.sample([g.s1 for g in ghosts])[:, :2]
        self.markers.setData(pos=np.vstack([a, b]))
        pairs = np.empty((2 * len(a), 2))
        pairs[0::2], pairs[1::2] = a, b
        self.links.setData(pairs[:, 0], pairs[:, 1], connect="pairs")
        # one label per pair, at the middle of its dashed link: it names the pair (the
        # letter it would get), not one of its ends
        while len(self.labels) < len(ghosts):
            ti = pg.TextItem(color=_GHOST, anchor=(0.5, 1.1))
            ti.setZValue(16)
            self.plot_item.addItem(ti)
            self.labels.append(ti)
        middles = 0.5 * (a + b)
        for k, lbl in enumerate(self.labels):
            if k < len(ghosts):
                lbl.setText(ghosts[k].letter + "?")
                lbl.setPos(float(middles[k, 0]), float(middles[k, 1]))
                lbl.setVisible(True)
            else:
                lbl.setVisible(False)

    def shown(self) -> np.ndarray:
        """The ghost markers' positions: source ends, then target ends, (2k, 2)."""
        data = self.markers.data
        return np.c_[data["x"], data["y"]] if len(data) else np.zeros((0, 2))


class SuggestionPanel(QWidget):
    """Suggest, then accept or reject each suggested pair.

    Parameters
    ----------
    doc : Document
    push : callable
        Pushes an Edit on the undo stack (the window's ``push``).
    ghosts : GhostPairs, optional
        Where the pending pairs are drawn.
    suggest : callable, optional
        Replaces :func:`morph_app.core.suggest.suggest_landmarks` (tests).

    Signals
    -------
    sigMessage(str) : a line for the status bar.
    sigPending(int) : how many suggestions are pending.
    """

    sigMessage = Signal(str)
    sigPending = Signal(int)

    def __init__(self, doc: Document, push: Callable[[edits.Edit], None],
                 ghosts: GhostPairs | None = None, suggest: Callable | None = None,
                 parent=None):
        super().__init__(parent)
        self.doc = doc
        self._push = push
        self._suggest = suggest
        self.ghosts = ghosts
        self.pending = Pending()
        self._shown_none = False  # the list and the ghosts show nothing (after a refresh)
        self.runner = JobRunner("suggest", parent=self)
        self.suggest_btn = QPushButton("Suggest")
        self.suggest_btn.setToolTip("Suggest landmark pairs: salient points (curvature extrema "
                                    "and corners) of both curves that the current match pairs")
        self.suggest_btn.clicked.connect(self.suggest)
        self.list = QListWidget()
        self.list.setToolTip("Suggested pairs, most confident first; they show as grey ghost "
                             "pairs on the canvas")
        self.accept_btn = QPushButton("Accept")
        self.accept_btn.setToolTip("Add the selected suggestion as a landmark pair (undoable)")
        self.accept_btn.clicked.connect(lambda: self.accept(self._selected()))
        self.reject_btn = QPushButton("Reject")
        self.reject_btn.clicked.connect(lambda: self.reject(self._selected()))
        self.info = QLabel("")
        self.info.setWordWrap(True)
        row = QHBoxLayout()
        for b in (self.suggest_btn, self.accept_btn, self.reject_btn):
            row.addWidget(b)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addLayout(row)
        lay.addWidget(self.list, 1)
        lay.addWidget(self.info)
        self.runner.sigResult.connect(lambda _rid, pend: self._set_pending(pend, fresh=True))
        self.runner.sigFailed.connect(lambda _rid, msg: self._say(f"suggest failed: {msg}"))
        self.runner.sigBusy.connect(self._on_busy)
        doc.events.source.connect(self._on_curves)
        doc.events.target.connect(self._on_curves)
        doc.events.landmarks.connect(lambda _p: self._refresh())
        self._refresh()

    # -- actions ----------------------------------------------------------------------
    def suggest(self) -> int | None:
        """Start the suggestion job for the current curves and matched pairs."""
        why = self.doc.problem()
        if why is not None:
            self._say(why)
            return None
        src, tgt = self.doc.source, self.doc.target
        existing = [(p.s0, p.s1) for p in self.doc.landmarks if p.matched]
        opts = self.doc.settings
        if not src.closed:  # rotation and reversal are closed-curve settings
            opts = opts.replace(rotation=None, allow_reversal=False)
        suggest = self._suggest
        if suggest is None:
            body = solver_pool.process_body(
                solver_pool.BACKGROUND, suggest_for, (src, tgt, existing, opts),
                {"k": DEFAULT_COUNT, "cancel": solver_pool.CANCEL})
        else:
            def body(ctx: JobContext) -> Pending:
                return suggest_for(src, tgt, existing, opts, k=DEFAULT_COUNT,
                                   cancel=ctx.cancel, suggest=suggest)

        self._say("looking for salient points both curves share…")
        return self.runner.submit(body, supersede=True)

    def accept(self, k: int | None) -> bool:
        """Accept suggestion ``k``: an undoable add-landmark edit."""
        if k is None or not self.pending.current(self.doc):
            return False
        edit, rest = self.pending.accept(self.doc, k)
        self.pending = rest
        self._push(edit)
        self._refresh()
        return True

    def reject(self, k: int | None) -> bool:
        if k is None or k >= len(self.pending):
            return False
        self._set_pending(self.pending.reject(k))
        return True

    def clear(self) -> None:
        self._set_pending(Pending())

    def shutdown(self, timeout_s: float = 1.0) -> bool:
        return self.runner.shutdown(timeout_s)

    # -- internals --------------------------------------------------------------------
    def _selected(self) -> int | None:
        if not len(self.pending):
            return None
        row = self.list.currentRow()
        return row if 0 <= row < len(self.pending) else 0

    def _on_busy(self, busy: bool) -> None:
        self.suggest_btn.setEnabled(not busy)

    def _on_curves(self, _curve) -> None:
        if len(self.pending) and not self.pending.current(self.doc):
            self.clear()

    def _set_pending(self, pending: Pending, fresh: bool = False) -> None:
        self.pending = pending
        if fresh:
            n = len(pending)
            self._say(f"{n} suggested pair{'s' if n != 1 else ''}: accept or reject each"
                      if n else "no pair to suggest: the curves share no salient point the "
                      "match agrees on")
        self._refresh()

    def _refresh(self) -> None:
        ghosts = self.pending.ghosts(self.doc) if self.pending.current(self.doc) else []
        if not ghosts and not self.list.count() and self._shown_none:
            return  # nothing was shown and nothing is: a landmark drag changes nothing here
        self._shown_none = not ghosts
        row = self.list.currentRow()
        self.list.clear()
        for g in ghosts:
            QListWidgetItem(f"{g.letter}: s0 {g.s0:.4f} → s1 {g.s1:.4f}   "
                            f"confidence {g.confidence:.0%}", self.list)
        if ghosts:
            self.list.setCurrentRow(min(max(row, 0), len(ghosts) - 1))
        self.accept_btn.setEnabled(bool(ghosts))
        self.reject_btn.setEnabled(bool(ghosts))
        if self.ghosts is not None:
            self.ghosts.show(ghosts, self.doc.source, self.doc.target)
        self.sigPending.emit(len(ghosts))

    def _say(self, text: str) -> None:
        self.info.setText(text)
        self.sigMessage.emit(text)
