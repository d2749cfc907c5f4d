"""When to solve: the auto re-solve throttle, drag previews, explicit solves, results.

:class:`SolveScheduler` watches the document and hands requests to the
:class:`~morph_app.gui.curves.worker.SolveController`; it puts results into the document and
says what happened through signals (the window shows them).
"""

from __future__ import annotations

import time
from collections.abc import Callable

from PySide6.QtCore import QObject, QTimer, Signal

from ...core.errors import InputError
from ...model.curves.document import Document
from ...model.curves.solve import SolveOutput, method_run
from ...model.words import method_words
from ..common.solver_warmup import SolverWarmUp
from .worker import SolveController

__all__ = ["SolveScheduler", "DRAG_PREVIEW_SAMPLES", "describe_result", "preview_words"]

DRAG_PREVIEW_SAMPLES = 80  # solver grid while a drag is in progress
_THROTTLE_MS = 12


def describe_result(out: SolveOutput) -> str:
    """The status bar's summary of a result, naming the method that ran."""
    r = out.result
    req = out.request
    ran = method_run(req.settings, bool(req.landmarks))
    how = method_words(ran)
    if ran is not req.settings.method:
        how += " (hard landmarks)"
    return (f"E = {r.energy:.5g} (elastic {r.elastic_energy:.5g} + landmark "
            f"{r.landmark_energy:.5g})   distance {r.distance:.4g}   "
            f"{how}, {r.seconds * 1000:.0f} ms" + ("   reversed" if r.reversed else "")
            + (preview_words(req) if req.preview else ""))


def preview_words(req) -> str:
    """What a drag preview is, for the status bar."""
    full = f"the {req.full_samples}-sample solve" if req.full_samples else "the full solve"
    return (f"   preview while dragging: {req.settings.n_samples} samples, {req.n_frames} "
            f"frames ({full} follows the release)")


class SolveScheduler(QObject):
    """Solves the document in the background as it changes.

    Parameters
    ----------
    doc : Document
    dragging : callable
        Whether the user is dragging right now (results during a drag are coarse
        previews and never cancel the running solve).
    solve_fn : callable, optional
        Replaces :func:`morph_app.match` (tests).

    Signals
    -------
    sigSolved(object) : a result was put into the document (a SolveOutput).
    sigSolveFailed(str, bool) : the newest solve failed: message, whether the user had
        asked for it explicitly (then it deserves a dialog).
    sigResultText(str) : the one-line summary for the status bar.
    sigStatus(str) : a passing message.
    sigPreparing(bool) : the solvers are being prepared (requests wait), or are ready.
    sigCompiling() : while preparing: the numba cache is empty, the kernels compile.
    sigLoaded(bool) : every kernel is loaded (after sigPreparing(False)); whether the cache
        was empty (then the rest compiled meanwhile).
    """

    sigPreparing = Signal(bool)
    sigCompiling = Signal()
    sigLoaded = Signal(bool)
    sigSolved = Signal(object)
    sigSolveFailed = Signal(str, bool)
    sigResultText = Signal(str)
    sigStatus = Signal(str)

    def __init__(self, doc: Document, dragging: Callable[[], bool], solve_fn=None,
                 parent: QObject | None = None):
        super().__init__(parent)
        self.doc = doc
        self._dragging = dragging
        self.controller = SolveController(**({"solve_fn": solve_fn} if solve_fn else {}),
                                          parent=self)
        self.controller.preview_samples = DRAG_PREVIEW_SAMPLES
        self._explicit = False
        self._stopped = False
        self._warm_up: SolverWarmUp | None = None
        self._held = False  # a request came while the solvers were being prepared
        # a throttle (not a debounce), so dragging keeps producing results: a change solves
        # at the next turn of the event loop (all the changes of that turn at once) when the
        # last automatic solve was asked for at least _THROTTLE_MS ago, else _THROTTLE_MS
        # after that one
        self._last_auto = -1e9
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.timeout.connect(self._auto_solve)
        doc.events.changed.connect(self._on_doc_changed)
        c = self.controller
        c.sigResult.connect(self._on_result)
        c.sigFailed.connect(self._on_failed)
        c.sigCancelled.connect(lambda _rid: self.sigStatus.emit("solve cancelled"))

    @property
    def pending(self) -> bool:
        """An automatic solve is scheduled but not submitted yet."""
        return self._timer.isActive()

    @property
    def idle(self) -> bool:
        """Nothing is running, scheduled or waiting for the solvers."""
        return not self.controller.busy and not self._timer.isActive() and not self._held

    @property
    def ready(self) -> bool:
        """The solvers are prepared (always, unless :meth:`start_warm_up` runs)."""
        return self._warm_up is None or self._warm_up.done

    @property
    def loaded(self) -> bool:
        """Every kernel is loaded, in the solver processes and here (after :attr:`ready`:
        on an empty numba cache the rest compiles after the first solve's kernels)."""
        return self._warm_up is None or self._warm_up.loaded

    @property
    def warm_up_cold(self) -> bool:
        """The warm-up found the numba cache empty (its kernels compile)."""
        return self._warm_up is not None and bool(self._warm_up.cold)

    def start_warm_up(self, warm_up: SolverWarmUp | None = None) -> None:
        """Prepare the solvers in the background; requests made meanwhile wait, then the
        newest runs (the window shows at once, whatever the numba cache holds).

        ``warm_up`` replaces the default :class:`SolverWarmUp` (tests)."""
        if self._warm_up is not None or self._stopped:
            return
        self._warm_up = warm_up or SolverWarmUp(self, first_kind=self._first_kind)
        self._warm_up.sigDone.connect(self._on_ready)
        self._warm_up.sigCompiling.connect(self.sigCompiling)
        self._warm_up.sigLoaded.connect(lambda: self.sigLoaded.emit(bool(self._warm_up.cold)))
        self.sigPreparing.emit(True)
        self._warm_up.start()

    def _first_kind(self) -> str:
        """The curves the first solve will have (the warm-up compiles their kernels first):
        "closed" if the document holds a closed one, else "open" (what a stroke draws)."""
        curves = (self.doc.source, self.doc.target)
        return "closed" if any(c is not None and c.closed for c in curves) else "open"

    def _on_ready(self, _seconds: float, _cold: bool) -> None:
        self.sigPreparing.emit(False)
        held, self._held = self._held, False
        if held and not self._stopped and self.doc.problem() is None:
            self._submit(supersede=True)

    # -- requests ---------------------------------------------------------------------
    def _on_doc_changed(self, names: set) -> None:
        if self._stopped or not names & {"source", "target", "landmarks", "settings",
                                          "auto_solve"}:
            return
        st = self.doc.settings
        if "landmarks" in names and self.doc.landmarks and st.lam == 0.0 \
                and st.landmark_mode == "soft":
            self.sigStatus.emit("λ is 0, so soft landmarks have no effect yet: raise λ in the "
                                "Solver panel (or choose hard landmarks)")
        if names <= {"settings", "auto_solve"} and not self.doc.auto_solve:
            return
        if self.doc.auto_solve and not self._timer.isActive():
            since_ms = (time.perf_counter() - self._last_auto) * 1000.0
            self._timer.start(max(0, round(_THROTTLE_MS - since_ms)))

    def _auto_solve(self) -> None:
        if self._stopped or not self.doc.auto_solve:
            return
        self._last_auto = time.perf_counter()
        why = self.doc.problem()
        if why is not None:
            self.sigStatus.emit(why)
            return
        self._submit(supersede=not self._dragging())

    def drag_finished(self) -> None:
        """Results during the drag may be coarse previews: finish with the full grid."""
        if self.controller.previewing and self.doc.auto_solve and not self._stopped:
            self._timer.stop()
            self._submit(supersede=True)

    def solve(self) -> int | None:
        """Solve now (the Solve button, F5), superseding a running solve.

        Raises
        ------
        InputError
            There is nothing to solve (the message says why).
        """
        why = self.doc.problem()
        if why is not None:
            raise InputError(why)
        self._timer.stop()
        self._explicit = True
        return self._submit(supersede=True)

    def _submit(self, supersede: bool) -> int | None:
        if not self.ready:
            self._held = True  # the document as it is then is solved when they are ready
            return None
        try:
            req = self.doc.solve_request(with_baseline=True)
        except InputError as exc:
            self.sigStatus.emit(str(exc))
            return None
        return self.controller.submit(req, supersede=supersede)

    def cancel(self) -> None:
        self.controller.cancel()

    def reset(self) -> None:
        """A new document: stop the running solve and forget the scheduled one."""
        self._timer.stop()
        self._held = False
        self.controller.cancel()

    def stop(self, timeout_s: float = 1.0) -> bool:
        """Window close: no more solves; cancel and join the running one."""
        self._stopped = True
        self._timer.stop()
        self._held = False
        if self._warm_up is not None:
            self._warm_up.stop()
        return self.controller.shutdown(timeout_s)

    # -- results ----------------------------------------------------------------------
    def _on_result(self, out: SolveOutput) -> None:
        self.doc.set_output(out)
        self.sigResultText.emit(describe_result(out))
        self._explicit = False
        self.sigSolved.emit(out)

    def _on_failed(self, _rid: int, message: str) -> None:
        # the views keep the last good result; say plainly that it is not the current one
        shown = " (the views show the previous result)" if self.doc.output is not None else ""
        self.sigResultText.emit(f"solve failed: {message}{shown}")
        explicit, self._explicit = self._explicit, False
        self.sigSolveFailed.emit(message, explicit)
