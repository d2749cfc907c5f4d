"""The landmark audit in the app: a background job after each solve, cost bars in the list.

:class:`AuditController` audits every full solve's matched pairs on its own
:class:`~morph_app.gui.common.jobs.JobRunner` (latest wins; a new solve cancels a running audit)
and emits an :class:`~morph_app.model.curves.audit_state.AuditView`. :class:`CostBarDelegate`
paints the bar in the landmark list's cost column: its length is the pair's cost over the
largest cost, red for the flagged pair (the rule is in :mod:`morph_app.model.curves.audit_state`:
more than 3× the median of the other pairs' costs and more than 10 % of the energy).
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QObject, QRectF, Qt, Signal
from PySide6.QtGui import QColor, QPainter
from PySide6.QtWidgets import QStyledItemDelegate

from ...model.curves.audit_state import AuditView, audit_request, run_audit, run_audit_parallel
from ...model.curves.document import Document
from ...model.curves.landmark_rows import STALE_WORDS, cost_text, state_words
from ..common import solver_pool
from ..common.jobs import JobContext, JobRunner

__all__ = ["AuditController", "CostBarDelegate", "BAR_ROLE", "FLAG_ROLE", "STALE_ROLE",
           "STALE_WORDS", "cost_text", "state_words", "AUDIT_DELAY_S"]

BAR_ROLE = int(Qt.ItemDataRole.UserRole) + 1    # float in [0, 1], or None: no bar
FLAG_ROLE = int(Qt.ItemDataRole.UserRole) + 2   # bool: the flagged pair
STALE_ROLE = int(Qt.ItemDataRole.UserRole) + 3  # bool: the audit of a superseded solve
_BAR = QColor(90, 120, 170)
_FLAG = QColor(200, 30, 30)
_STALE = QColor(150, 150, 150)
# an audit waits this long after its solve's result (a new solve meanwhile cancels it)
AUDIT_DELAY_S = 0.25


class AuditController(QObject):
    """Audits the document's solves in the background.

    Parameters
    ----------
    doc : Document
    audit : callable, optional
        Replaces :func:`morph_app.core.audit.audit_landmarks` (tests).

    Signals
    -------
    sigAudit(object) : a fresh :class:`AuditView` (or None: the shown one is stale).
    sigBusy(bool) : whether an audit runs.
    sigStale(bool) : the shown view's solve has been superseded (a new solve started, say
        after a λ change): the list greys it until the new audit lands (False then).
    """

    sigAudit = Signal(object)
    sigBusy = Signal(bool)
    sigStale = Signal(bool)

    def __init__(self, doc: Document, audit: Callable | None = None, parent=None):
        super().__init__(parent)
        self.doc = doc
        self._audit = audit
        self.view: AuditView | None = None
        self.stale = False  # the view's solve has been superseded
        self.runner = JobRunner("audit", parent=self)
        self.runner.sigResult.connect(self._on_result)
        self.runner.sigBusy.connect(self.sigBusy)
        doc.events.landmarks.connect(self._on_landmarks)

    def on_solve_started(self, _rid=None) -> None:
        """A new solve supersedes the audit of the old one (shown greyed meanwhile)."""
        self.runner.cancel()
        self._set_stale(self.view is not None)

    def _set_stale(self, stale: bool) -> None:
        if stale != self.stale:
            self.stale = stale
            self.sigStale.emit(stale)

    def on_solved(self, output) -> int | None:
        """Audit ``output`` (a SolveOutput) unless it is a preview or has no pairs."""
        req = audit_request(output, self.doc.landmarks)
        if req is None:
            if not output.request.landmarks:
                self._show(None)
            return None
        remote: Callable[[JobContext], AuditView]
        if self._audit is None:
            remote = solver_pool.process_body(solver_pool.BACKGROUND, run_audit_parallel,
                                              (req,), {"cancel": solver_pool.CANCEL})
        else:
            def remote(ctx: JobContext) -> AuditView:
                return run_audit(req, cancel=ctx.cancel, audit=self._audit)

        def body(ctx: JobContext) -> AuditView:
            # let the UI thread draw the result first: the audit competes for the cores
            ctx.cancel.wait(AUDIT_DELAY_S)
            ctx.check()
            return remote(ctx)

        return self.runner.submit(body, supersede=True)

    def shutdown(self, timeout_s: float = 1.0) -> bool:
        return self.runner.shutdown(timeout_s)

    def _on_landmarks(self, pairs) -> None:
        # bars belong to the pairs audited: moved, added or removed pairs wait for the audit
        if self.view is not None:
            matched = tuple((p.s0, p.s1) for p in pairs if p.matched)
            if matched != self.view.pairs:
                self._show(None)

    def _on_result(self, _rid: int, view: AuditView) -> None:
        matched = tuple((p.s0, p.s1) for p in self.doc.landmarks if p.matched)
        self._show(view if matched == view.pairs else None)

    def _show(self, view: AuditView | None) -> None:
        if view is self.view:
            return
        self.view = view
        self.sigAudit.emit(view)
        self._set_stale(False)


class CostBarDelegate(QStyledItemDelegate):
    """Paints ``BAR_ROLE`` as a horizontal bar (red when ``FLAG_ROLE``, grey when
    ``STALE_ROLE``), then the text. A pair that costs nothing has no bar."""

    def paint(self, painter: QPainter, option, index) -> None:
        frac = index.data(BAR_ROLE)
        if frac is not None and float(frac) > 0.0:
            painter.save()
            r = QRectF(option.rect).adjusted(2, 3, -2, -3)
            r.setWidth(max(r.width() * float(frac), 1.0))
            colour = (_STALE if index.data(STALE_ROLE)
                      else _FLAG if index.data(FLAG_ROLE) else _BAR)
            painter.fillRect(r, QColor(colour.red(), colour.green(), colour.blue(), 110))
            painter.restore()
        super().paint(painter, option, index)
