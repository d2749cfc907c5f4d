"""Motion mode's options panel: method, blend weight, feet, free ends, cyclic, solver.

Like the curves' :class:`~morph_app.gui.curves.solver_panel.SolverPanel`, a view of its model: it
shows :attr:`MotionModel.settings <morph_app.model.motion.state.MotionModel.settings>` and
writes every change back through ``set_settings``, which validates it
(:class:`~morph_app.model.motion.settings.MotionSettings`, bounds from ``SolveOptions``).
A refused value is reported by ``sigMessage`` and the controls show the settings again.

Signals
-------
sigMessage(str)
    A setting was refused (the message says why).
"""

from __future__ import annotations

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDoubleSpinBox,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QSlider,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from ...core.errors import InputError
from ...core.options import BOUNDS
from ...model.motion.settings import MotionSettings
from ...model.motion.state import MotionModel
from ...motion.methods import BlendMethod

__all__ = ["MotionOptions", "METHOD_TIPS"]

_T_STEPS = 100  # blend-weight slider resolution
_MIN_OVERLAP_RANGE = (0.05, 1.0)  # the spin box's range; align_motions checks the value

METHOD_TIPS = {
    BlendMethod.LINEAR: "frame by frame on normalized time (no alignment)",
    BlendMethod.ELASTIC: "identity alignment; reports its elastic (SRV) energy",
    BlendMethod.REPARAM: "DP time alignment of the joint-rotation curves (paper §4.2)",
    BlendMethod.FEATURES: "DP alignment with the feature times as landmarks (Remark 9)",
}


class MotionOptions(QWidget):
    """The blend settings of a :class:`MotionModel` (see module doc)."""

    sigMessage = Signal(str)

    def __init__(self, model: MotionModel, parent=None):
        super().__init__(parent)
        self.model = model
        self._syncing = False

        self.method = QComboBox()
        for m in BlendMethod:
            self.method.addItem(m.value, m.value)
            self.method.setItemData(self.method.count() - 1, METHOD_TIPS[m],
                                    Qt.ItemDataRole.ToolTipRole)
        self.method.setToolTip("how clip B's time is aligned to clip A's before blending")
        self.t_slider = QSlider(Qt.Orientation.Horizontal)
        self.t_slider.setRange(0, _T_STEPS)
        self.t_slider.setToolTip("blend weight t: 0 is clip A, 1 is clip B")
        self.t_spin = QDoubleSpinBox()
        self.t_spin.setRange(0.0, 1.0)
        self.t_spin.setSingleStep(0.05)
        self.t_spin.setDecimals(2)
        self.lock_feet = QCheckBox("lock planted feet")
        self.lock_feet.setToolTip("hold each foot the blend plants still on the ground "
                                  "(two-bone IK of the leg) to remove foot skating")

        self.feet = QLineEdit()
        self.feet.setPlaceholderText("auto (LeftFoot, RightFoot, …)")
        self.feet.setToolTip("the ankle joints LEFT,RIGHT, for rigs whose feet are not named "
                             "like LeftFoot (as --feet)")
        self.free_ends = QCheckBox("free ends")
        self.free_ends.setToolTip("partial overlap: the alignment may start and end inside "
                                  "the other clip")
        self.min_overlap = QDoubleSpinBox()
        self.min_overlap.setRange(*_MIN_OVERLAP_RANGE)
        self.min_overlap.setSingleStep(0.05)
        self.min_overlap.setToolTip("with free ends: the least overlap, a fraction of the "
                                    "shorter clip")
        self.cyclic = QCheckBox("cyclic (loops)")
        self.cyclic.setToolTip("both clips are loops: align them as closed curves")

        self.landmark_mode = QComboBox()
        self.landmark_mode.addItem("hard (forced)", "hard")
        self.landmark_mode.addItem("soft (weighed by λ)", "soft")
        self.lam = QDoubleSpinBox()
        self.lam.setRange(0.0, 1e6)
        self.lam.setDecimals(3)
        self.lam.setToolTip("landmark weight λ of soft feature times")
        self.neighborhood = QSpinBox()
        self.neighborhood.setRange(*BOUNDS["neighborhood"])
        self.neighborhood.setToolTip("largest DP step: slopes up to it are reachable")
        self.samples = QSpinBox()
        lo, hi = BOUNDS["n_samples"]
        self.samples.setRange(lo - 1, hi)  # the value below the bound means "auto"
        self.samples.setSpecialValueText("auto")
        self.samples.setToolTip("solver grid size (auto: the larger frame count, at most 240)")
        self._layout()
        self._connect()
        model.events.settings.connect(self._on_settings)
        self._on_settings(model.settings)

    def _layout(self) -> None:
        blend = QGroupBox("Blend")
        f = QFormLayout(blend)
        f.addRow("method", self.method)
        row = QHBoxLayout()
        row.addWidget(self.t_slider, 1)
        row.addWidget(self.t_spin)
        f.addRow("weight t", row)
        f.addRow(self.lock_feet)
        align = QGroupBox("Alignment")
        f = QFormLayout(align)
        f.addRow("feet", self.feet)
        f.addRow(self.free_ends)
        f.addRow("min overlap", self.min_overlap)
        f.addRow(self.cyclic)
        solver = QGroupBox("Solver (reparam, features)")
        f = QFormLayout(solver)
        f.addRow("features", self.landmark_mode)
        f.addRow("λ", self.lam)
        f.addRow("neighbourhood", self.neighborhood)
        f.addRow("samples", self.samples)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        for box in (blend, align, solver):
            lay.addWidget(box)
        note = QLabel("Drag the red feature markers on the timelines; Ctrl+Z undoes.")
        note.setWordWrap(True)
        lay.addWidget(note)
        lay.addStretch(1)

    def _connect(self) -> None:
        self.method.currentIndexChanged.connect(
            lambda i: self._change(method=self.method.itemData(i)))
        self.t_slider.valueChanged.connect(lambda v: self._change(t=v / _T_STEPS))
        self.t_spin.valueChanged.connect(lambda v: self._change(t=round(v, 2)))
        self.lock_feet.toggled.connect(lambda on: self._change(lock_feet=on))
        self.feet.editingFinished.connect(lambda: self._change(feet=self.feet.text()))
        self.free_ends.toggled.connect(lambda on: self._change(free_ends=on))
        self.min_overlap.valueChanged.connect(lambda v: self._change(min_overlap=v))
        self.cyclic.toggled.connect(lambda on: self._change(cyclic=on))
        self.landmark_mode.currentIndexChanged.connect(
            lambda i: self._change(landmark_mode=self.landmark_mode.itemData(i)))
        self.lam.valueChanged.connect(lambda v: self._change(lam=v))
        self.neighborhood.valueChanged.connect(lambda v: self._change(neighborhood=v))
        self.samples.valueChanged.connect(
            lambda v: self._change(n_samples=None if v < BOUNDS["n_samples"][0] else v))

    # -- view -> model ----------------------------------------------------------------
    def _change(self, **changes) -> None:
        if self._syncing:
            return
        try:
            self.model.set_settings(**changes)
        except InputError as exc:
            self.sigMessage.emit(str(exc))
            self._on_settings(self.model.settings)  # show what is in force

    # -- model -> view ----------------------------------------------------------------
    def _on_settings(self, s: MotionSettings) -> None:
        self._syncing = True
        try:
            self.method.setCurrentIndex(self.method.findData(s.method.value))
            self.t_slider.setValue(round(s.t * _T_STEPS))
            self.t_spin.setValue(s.t)
            self.lock_feet.setChecked(s.lock_feet)
            if not self.feet.hasFocus() or self.feet.text() != s.feet_spec:
                self.feet.setText(s.feet_spec)
            self.free_ends.setChecked(s.free_ends)
            self.min_overlap.setValue(s.min_overlap)
            self.cyclic.setChecked(s.cyclic)
            self.landmark_mode.setCurrentIndex(self.landmark_mode.findData(s.landmark_mode))
            self.lam.setValue(s.lam)
            self.neighborhood.setValue(s.neighborhood)
            self.samples.setValue(self.samples.minimum() if s.n_samples is None
                                  else s.n_samples)
            self._enable(s)
        finally:
            self._syncing = False

    def _enable(self, s: MotionSettings) -> None:
        solved = s.method in (BlendMethod.REPARAM, BlendMethod.FEATURES)
        self.min_overlap.setEnabled(s.free_ends)
        self.free_ends.setEnabled(not s.cyclic)
        self.cyclic.setEnabled(not s.free_ends)
        for w in (self.landmark_mode, self.lam):
            w.setEnabled(s.method is BlendMethod.FEATURES)
        self.lam.setEnabled(s.method is BlendMethod.FEATURES and s.landmark_mode == "soft")
        for box in (self.neighborhood, self.samples):
            box.setEnabled(solved or s.free_ends or s.cyclic)
