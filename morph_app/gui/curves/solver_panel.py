"""The solver panel: method, λ, landmark mode, DP and gradient options, Solve / Cancel."""

from __future__ import annotations

import math
from collections.abc import Callable

from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDoubleSpinBox,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QProgressBar,
    QPushButton,
    QSlider,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from ...core.errors import InputError
from ...core.options import BOUNDS, LandmarkMode, Method, SolveOptions
from ...model.curves import edits
from ...model.curves.document import Document
from ...model.curves.solve import method_run
from ...model.words import method_words

__all__ = ["SolverPanel", "lam_to_slider", "slider_to_lam"]

_LAM_MIN_EXP, _LAM_MAX_EXP, _SLIDER_MAX = -2.0, 4.0, 120
BUSY_AFTER_MS = 400  # a solve still running after this shows the animated busy indicator
DONE_AFTER_MS = 80  # idle this long after a solve before the bar says "done"
_METHOD_TIP = ("DP + polish: the DP, then (open curves) a short descent kept where lower. "
               "DP: global optimum on the grid (paper §3.2). Gradient: descent from the "
               "identity (§3.1). DP + gradient: DP, then sub-grid refinement")
_METHOD_HARD_TIP = (". With hard landmarks every method is a DP solve: the warp is "
                    "constrained to pass through them, and the gradient refinement does not run")
_LAM_HARD_TIP = ("λ has no effect with hard landmarks: the warp passes exactly through them "
                 "(choose Soft to weigh them with λ)")


def slider_to_lam(v: int) -> float:
    """Slider position -> λ: 0 is λ = 0, then log-spaced from 1e-2 to 1e4."""
    if v <= 0:
        return 0.0
    e = _LAM_MIN_EXP + (v - 1) * (_LAM_MAX_EXP - _LAM_MIN_EXP) / (_SLIDER_MAX - 1)
    return 10.0 ** e


def lam_to_slider(lam: float) -> int:
    if lam <= 0:
        return 0
    e = min(max(math.log10(lam), _LAM_MIN_EXP), _LAM_MAX_EXP)
    return 1 + round((e - _LAM_MIN_EXP) * (_SLIDER_MAX - 1) / (_LAM_MAX_EXP - _LAM_MIN_EXP))


class SolverPanel(QWidget):
    """Edits the document's :class:`SolveOptions` through the undo stack; Solve / Cancel.

    Signals
    -------
    sigSolve() : the Solve button.
    sigCancel() : the Cancel button.
    sigMessage(str)
    sigLamReleased() : a drag of the λ slider ended.
    """

    sigSolve = Signal()
    sigCancel = Signal()
    sigMessage = Signal(str)
    sigLamReleased = Signal()

    def __init__(self, doc: Document, push: Callable[[edits.Edit], None], parent=None):
        super().__init__(parent)
        self.doc = doc
        self._push = push
        self._syncing = False
        self._slider_key: int | None = None

        self.method = QComboBox()
        self.method.addItem("DP + polish (default)", "auto")
        self.method.addItem("Dynamic programming", "dp")
        self.method.addItem("Gradient descent", "gradient")
        self.method.addItem("DP + gradient", "dp+gradient")
        self.method.setToolTip(_METHOD_TIP)
        self.lam_slider = QSlider(Qt.Orientation.Horizontal)
        self.lam_slider.setRange(0, _SLIDER_MAX)
        self.lam_slider.setProperty("soft_tip", "Landmark weight λ, log scale (far left: λ = 0)")
        self.lam_spin = QDoubleSpinBox()
        self.lam_spin.setRange(0.0, 1e6)
        self.lam_spin.setDecimals(3)
        self.lam_spin.setProperty("soft_tip", "Landmark weight λ (0 = purely elastic)")
        self.mode = QComboBox()
        self.mode.addItem("Soft", "soft")
        self.mode.addItem("Hard", "hard")
        self.mode.setToolTip("Soft: landmarks pull with weight λ. Hard: the warp passes "
                             "exactly through every landmark (pairs must not cross)")
        self.samples = QSpinBox()
        self.samples.setRange(*BOUNDS["n_samples"])
        self.samples.setToolTip("Grid size of the solver (points per curve)")
        self.neighborhood = QSpinBox()
        self.neighborhood.setRange(*BOUNDS["neighborhood"])
        self.neighborhood.setToolTip("DP slope neighbourhood (paper Fig. 1): larger is more "
                                     "exact and slower")
        self.max_iter = QSpinBox()
        self.max_iter.setRange(max(BOUNDS["max_iter"][0], 1), BOUNDS["max_iter"][1])
        self.max_iter.setToolTip("Gradient descent: most iterations")
        self.tol = QDoubleSpinBox()
        self.tol.setDecimals(10)
        self.tol.setRange(1e-12, 1.0)
        self.tol.setSingleStep(1e-6)
        self.tol.setToolTip("Gradient descent: stop when the relative decrease is below this")
        self.rotation = QCheckBox("Factor out rotation")
        self.rotation.setToolTip("Closed curves: align the target's rotation optimally")
        self.reversal = QCheckBox("Allow reversal")
        self.reversal.setToolTip("Closed curves: also try the target traversed backwards")
        self.auto = QCheckBox("Re-solve automatically")
        self.auto.setToolTip("Every edit re-solves in the background (latest edit wins)")

        self.solve_btn = QPushButton("Solve")
        self.solve_btn.setToolTip("Match the curves now (F5)")
        self.cancel_btn = QPushButton("Cancel")
        self.cancel_btn.setToolTip("Stop the running solve (Esc)")
        self.cancel_btn.setEnabled(False)
        self.progress = QProgressBar()
        self.progress.setRange(0, 1)
        self.progress.setValue(0)
        self.progress.setTextVisible(True)
        self.progress.setFormat("idle")
        self._preparing: str | None = None  # what the bar says while the solvers start
        self._busy_later = QTimer(self)
        self._busy_later.setSingleShot(True)
        self._busy_later.setInterval(BUSY_AFTER_MS)
        self._busy_later.timeout.connect(self._show_busy)
        self._done_later = QTimer(self)
        self._done_later.setSingleShot(True)
        self._done_later.setInterval(DONE_AFTER_MS)
        self._done_later.timeout.connect(self._show_done)

        lam_row = QHBoxLayout()
        lam_row.addWidget(self.lam_slider, 1)
        lam_row.addWidget(self.lam_spin)
        form = QFormLayout()
        form.addRow("Method", self.method)
        form.addRow("λ", lam_row)
        form.addRow("Landmarks", self.mode)
        form.addRow("Samples", self.samples)
        form.addRow("DP neighbourhood", self.neighborhood)
        grad = QGroupBox("Gradient descent")
        gform = QFormLayout(grad)
        gform.addRow("Iterations", self.max_iter)
        gform.addRow("Tolerance", self.tol)
        closed = QGroupBox("Closed curves")
        cl = QVBoxLayout(closed)
        cl.addWidget(self.rotation)
        cl.addWidget(self.reversal)
        buttons = QHBoxLayout()
        buttons.addWidget(self.solve_btn)
        buttons.addWidget(self.cancel_btn)
        lay = QVBoxLayout(self)
        lay.addLayout(form)
        lay.addWidget(grad)
        lay.addWidget(closed)
        lay.addWidget(self.auto)
        lay.addLayout(buttons)
        lay.addWidget(self.progress)
        lay.addStretch(1)

        self.method.currentIndexChanged.connect(
            lambda _: self._set(method=self.method.currentData()))
        self.mode.currentIndexChanged.connect(
            lambda _: self._set(landmark_mode=self.mode.currentData()))
        self.lam_slider.sliderPressed.connect(self._on_slider_pressed)
        self.lam_slider.sliderReleased.connect(self._on_slider_released)
        self.lam_slider.valueChanged.connect(self._on_slider)
        self.lam_spin.valueChanged.connect(lambda v: self._set(lam=float(v)))
        self.samples.valueChanged.connect(lambda v: self._set(n_samples=int(v)))
        self.neighborhood.valueChanged.connect(lambda v: self._set(neighborhood=int(v)))
        self.max_iter.valueChanged.connect(lambda v: self._set(max_iter=int(v)))
        self.tol.valueChanged.connect(lambda v: self._set(tol=float(v)))
        self.rotation.toggled.connect(lambda v: self._set(rotation=bool(v)))
        self.reversal.toggled.connect(lambda v: self._set(allow_reversal=bool(v)))
        self.auto.toggled.connect(self._on_auto)
        self.solve_btn.clicked.connect(self.sigSolve)
        self.cancel_btn.clicked.connect(self.sigCancel)
        doc.events.settings.connect(self._sync)
        doc.events.auto_solve.connect(lambda _v: self._sync(self.doc.settings))
        doc.events.source.connect(self._on_curves)
        doc.events.landmarks.connect(self._update_enabled)
        self._sync(doc.settings)
        self._on_curves(None)

    # -- document -> widgets --------------------------------------------------------------
    def _sync(self, s: SolveOptions) -> None:
        self._syncing = True
        try:
            self.method.setCurrentIndex(self.method.findData(s.method.value))
            self.mode.setCurrentIndex(self.mode.findData(s.landmark_mode.value))
            if not self.lam_slider.isSliderDown():
                self.lam_slider.setValue(lam_to_slider(s.lam))
            self.lam_spin.setValue(s.lam)
            self.samples.setValue(s.n_samples)
            self.neighborhood.setValue(s.neighborhood)
            self.max_iter.setValue(s.max_iter)
            self.tol.setValue(s.tol)
            self.rotation.setChecked(s.rotation is not False)  # None: on for closed curves
            self.reversal.setChecked(s.allow_reversal)
            self.auto.setChecked(self.doc.auto_solve)
        finally:
            self._syncing = False
        self._update_enabled()

    def method_run(self) -> Method:
        """The method a solve of the document runs now (hard landmarks: DP)."""
        return method_run(self.doc.settings, any(p.matched for p in self.doc.landmarks))

    def _update_enabled(self, _value=None) -> None:
        """Grey out what has no effect on the next solve, and say why in the tooltip."""
        s = self.doc.settings
        ran = self.method_run()
        hard = s.landmark_mode is LandmarkMode.HARD
        grad = ran is not Method.DP
        self.max_iter.setEnabled(grad)
        self.tol.setEnabled(grad)
        self.neighborhood.setEnabled(ran is not Method.GRADIENT)
        for w in (self.lam_slider, self.lam_spin):
            w.setEnabled(not hard)
            w.setToolTip(_LAM_HARD_TIP if hard else w.property("soft_tip"))
        self.method.setToolTip(_METHOD_TIP + (_METHOD_HARD_TIP if ran is not s.method else ""))

    def _on_curves(self, _value) -> None:
        closed = self.doc.source is not None and self.doc.source.closed
        self.rotation.setEnabled(closed)
        self.reversal.setEnabled(closed)

    # -- widgets -> document --------------------------------------------------------------
    def _set(self, merge_key=None, **changes) -> None:
        if self._syncing:
            return
        current = self.doc.settings
        if all(getattr(current, k) == v for k, v in changes.items()):
            return
        self._push_settings(merge_key, **changes)

    def _on_auto(self, on: bool) -> None:
        if not self._syncing and bool(on) != self.doc.auto_solve:
            self._push_settings(None, auto_solve=bool(on))

    def _push_settings(self, merge_key=None, **changes) -> None:
        try:
            self._push(edits.change_settings(self.doc, merge_key=merge_key, **changes))
        except InputError as exc:
            self.sigMessage.emit(str(exc))
            self._sync(self.doc.settings)

    def _on_slider_pressed(self) -> None:
        self._slider_key = edits.new_merge_key()  # one slider drag = one undo step

    def _on_slider_released(self) -> None:
        self._slider_key = None
        self.sigLamReleased.emit()

    def lam_dragging(self) -> bool:
        """True while the λ slider is held down."""
        return self.lam_slider.isSliderDown()

    def _on_slider(self, v: int) -> None:
        if self._syncing:
            return
        self._set(merge_key=self._slider_key, lam=round(slider_to_lam(v), 6))

    # -- solve state ----------------------------------------------------------------------
    def set_preparing(self, text: str | None) -> None:
        """While the solvers start (``text``: what the status bar says too) the bar says
        so instead of "idle"; None: they are ready (the bar says "idle" again, unless a
        solve has started meanwhile)."""
        self._preparing = text
        if text is None and self.cancel_btn.isEnabled():
            return  # a solve has started: its words stay
        # (a busy bar would hide the words)
        _set_bar(self.progress, 1, 0, "idle" if text is None else text)

    def set_busy(self, busy: bool) -> None:
        if busy:
            self.cancel_btn.setEnabled(True)
            # the animated busy indicator only for a solve that takes a while: it repaints
            # many times a second, a cost a drag's quick previews would pay all along
            self._done_later.stop()
            if not self._busy_later.isActive() and self.progress.maximum() != 0:
                _set_bar(self.progress, 1, 0, f"solving ({method_words(self.method_run())})…")
                self._busy_later.start()
        else:
            # "done" once no solve follows at once: a drag's previews, one after another,
            # keep the bar as it is instead of repainting it twice a result
            self._busy_later.stop()
            self._done_later.start()

    def _show_done(self) -> None:
        self.cancel_btn.setEnabled(False)
        _set_bar(self.progress, 1, 1, "done")

    def _show_busy(self) -> None:
        if self.cancel_btn.isEnabled() and self.progress.maximum() == 1:  # no steps yet
            self.progress.setRange(0, 0)

    def set_progress(self, step: int, energy: float) -> None:
        """A step reported by the solver; the text fits the method that runs.

        Only gradient descent has numbered steps out of ``max_iter``; a DP solve reports
        its energy once, and its bar keeps saying that it solves.
        """
        ran = self.method_run()
        if ran is Method.DP or (ran is Method.AUTO and step == 0):
            # a DP solve reports its energy once, at the end: the status bar shows it, and
            # rewriting the bar each result repaints it at a drag's rate (the default's
            # polish then numbers its steps)
            self.progress.setFormat(f"solving ({method_words(ran)})…")
            return
        total = max(self.doc.settings.max_iter, 1)
        what = "polish" if ran is Method.AUTO else "gradient"
        _set_bar(self.progress, total, min(step, total),
                 f"{what} step {step}/{total}  E = {energy:.5g}")


def _set_bar(bar: QProgressBar, maximum: int, value: int, text: str) -> None:
    """Show ``value`` of ``0..maximum`` and ``text`` on ``bar``, drawn with the next paint.

    ``QProgressBar.setValue`` repaints the bar at once (a paint and a flush of its own, a
    few milliseconds of every edit that starts a solve); with updates off meanwhile the
    bar is drawn once, with whatever else the edit changed.
    """
    bar.setUpdatesEnabled(False)
    try:
        bar.setRange(0, maximum)
        bar.setValue(value)
        bar.setFormat(text)
    finally:
        bar.setUpdatesEnabled(True)  # (asks for a paint)
