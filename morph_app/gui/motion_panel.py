"""The app's Motion mode: blend two BVH walks with feature times (paper §4.2, Figs. 5–6).

A view of a :class:`~morph_app.model.motion.MotionModel`. Two clips play side by side in a
side projection (forward to the right, up), each over a timeline that plots its knee signal
(left knee ahead of the right knee) with the feature times as draggable markers: double-click
a timeline to add one, drag to move, right-click a marker to delete it, *Detect* to find
the first three knee crossings. The blend (slider t, method selector) plays in a third view,
with its foot trajectories drawn as in the paper's figures. Blends run on the app's one
worker mechanism (:class:`~morph_app.gui.jobs.JobRunner`): the newest request wins.

Signals
-------
sigBlendReady(object)
    A :class:`~morph_app.motion.BlendResult` has been shown.
sigError(str)
    A blend or load failed (also shown in a message box).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QFileDialog,
    QHBoxLayout,
    QLabel,
    QMessageBox,
    QPushButton,
    QSlider,
    QVBoxLayout,
    QWidget,
)

from ..core.errors import InputError
from ..model.motion import CLIPS, BlendOutput, MotionModel, run_blend
from ..motion import BlendMethod, Motion, forward_kinematics, knee_signal, read_bvh, write_bvh
from .jobs import JobRunner

__all__ = ["MotionPanel"]

FOOT_COLORS = {"L": (31, 119, 180), "R": (255, 127, 14)}


def _bone_pairs(motion: Motion, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x (forward), y (up) arrays of bone end points in pairs, for ``connect="pairs"``."""
    idx = [(j.parent, k) for k, j in enumerate(motion.skeleton.joints) if j.parent >= 0]
    pairs = np.array(idx).reshape(-1)
    return positions[pairs, 2], positions[pairs, 1]


class _ClipView:
    """A skeleton view and a timeline with feature markers for one clip."""

    def __init__(self, panel: MotionPanel, name: str):
        self.panel = panel
        self.name = name
        self.motion: Motion | None = None
        self.positions: np.ndarray | None = None
        self.view = pg.PlotWidget(title=f"clip {name}")
        self.view.setAspectLocked(True)
        self.view.hideButtons()
        self.bones = self.view.plot([], [], pen=pg.mkPen((55, 55, 65), width=3), connect="pairs")
        self.timeline = pg.PlotWidget()
        self.timeline.setMaximumHeight(110)
        self.timeline.setLabel("bottom", "time (s)")
        self.timeline.setMouseEnabled(x=False, y=False)
        self.timeline.hideButtons()
        self.signal = self.timeline.plot([], [], pen=pg.mkPen((120, 120, 120)))
        self.cursor = pg.InfiniteLine(angle=90, movable=False, pen=pg.mkPen((0, 160, 0)))
        self.timeline.addItem(self.cursor)
        self.markers: list[pg.InfiniteLine] = []
        self.timeline.scene().sigMouseClicked.connect(self._on_timeline_click)

    # -- model -> view ----------------------------------------------------------------
    def set_motion(self, motion: Motion) -> None:
        self.motion = motion
        self.positions = forward_kinematics(motion).positions
        self.signal.setData(motion.times, knee_signal(motion))
        self.timeline.setXRange(0, motion.duration, padding=0.02)
        pos = self.positions
        self.view.setXRange(pos[..., 2].min(), pos[..., 2].max(), padding=0.05)
        self.view.setYRange(min(pos[..., 1].min(), 0.0), pos[..., 1].max(), padding=0.05)

    def feature_times(self) -> list[float]:
        return sorted(float(m.value()) for m in self.markers)

    def show_features(self, times) -> None:
        """Markers at ``times`` (the model's), unless they are there already."""
        times = sorted(float(t) for t in times)
        if len(self.markers) == len(times) and np.allclose(self.feature_times(), times):
            return
        for m in self.markers:
            self.timeline.removeItem(m)
        self.markers = [self._make_marker(float(t)) for t in times]

    def _make_marker(self, time: float) -> pg.InfiniteLine:
        line = pg.InfiniteLine(pos=time, angle=90, movable=True,
                               pen=pg.mkPen((200, 30, 30), width=2),
                               hoverPen=pg.mkPen((255, 80, 80), width=3))
        if self.motion is not None:
            line.setBounds((0.0, self.motion.duration))
        line.sigPositionChangeFinished.connect(lambda _l: self._edited())
        line.sigClicked.connect(self._on_marker_click)
        self.timeline.addItem(line)
        return line

    # -- view -> model ----------------------------------------------------------------
    def _edited(self) -> None:
        self.panel.edit_features(self.name, self.feature_times())

    def add_marker(self, time: float) -> None:
        self.panel.edit_features(self.name, [*self.feature_times(), float(time)])

    def remove_marker(self, line: pg.InfiniteLine) -> None:
        if line in self.markers:
            times = [float(m.value()) for m in self.markers if m is not line]
            self.panel.edit_features(self.name, times)

    # -- display ----------------------------------------------------------------------
    def show_frame(self, frac: float) -> None:
        if self.motion is None:
            return
        k = int(round(frac * (self.motion.n_frames - 1)))
        x, y = _bone_pairs(self.motion, self.positions[k])
        self.bones.setData(x, y)
        self.cursor.setValue(k * self.motion.frame_time)

    def _on_timeline_click(self, ev) -> None:
        if self.motion is None or not ev.double():
            return
        x = self.timeline.getPlotItem().vb.mapSceneToView(ev.scenePos()).x()
        if 0.0 <= x <= self.motion.duration:
            self.add_marker(float(x))

    def _on_marker_click(self, line, ev) -> None:
        if ev.button() == Qt.MouseButton.RightButton:
            self.remove_marker(line)


class MotionPanel(QWidget):
    """Load two BVH clips, place feature times, blend, play and export (see module doc)."""

    sigBlendReady = Signal(object)
    sigError = Signal(str)

    def __init__(self, model: MotionModel | None = None, parent=None):
        super().__init__(parent)
        self.model = model if model is not None else MotionModel()
        self.clips = {n: _ClipView(self, n) for n in CLIPS}
        self.runner = JobRunner("motion", parent=self)
        self.error_box: QMessageBox | None = None

        self.load_buttons = {n: QPushButton(f"Load {n}…") for n in CLIPS}
        for n, btn in self.load_buttons.items():
            btn.clicked.connect(lambda _c=False, n=n: self._on_load_clicked(n))
        self.method_box = QComboBox()
        for m in BlendMethod:
            self.method_box.addItem(m.value)
        self.method_box.setCurrentText(self.model.method.value)
        self.method_box.currentTextChanged.connect(self.set_method)
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setRange(0, 100)
        self.slider.setValue(int(round(100 * self.model.t)))
        self.slider.valueChanged.connect(lambda v: self.set_t(v / 100.0))
        self.t_label = QLabel(f"t = {self.model.t:.2f}")
        self.detect_button = QPushButton("Detect features")
        self.detect_button.clicked.connect(self.detect_features)
        self.play_button = QPushButton("Play")
        self.play_button.setCheckable(True)
        self.play_button.toggled.connect(self.set_playing)
        self.export_button = QPushButton("Export BVH…")
        self.export_button.clicked.connect(self._on_export_clicked)
        self.frames_button = QPushButton("Export frames…")
        self.frames_button.clicked.connect(self._on_frames_clicked)
        self.status = QLabel("Load two BVH clips.")

        self.blend_view = pg.PlotWidget(title="blend")
        self.blend_view.setAspectLocked(True)
        self.blend_view.hideButtons()
        self.blend_bones = self.blend_view.plot([], [], pen=pg.mkPen((55, 55, 65), width=3),
                                                connect="pairs")
        self.foot_plot = pg.PlotWidget(title="foot trajectories of the blend")
        self.foot_plot.setLabel("bottom", "forward")
        self.foot_plot.setLabel("left", "height")
        self.foot_plot.addLegend(offset=(10, 5))
        self.foot_items = {f: self.foot_plot.plot([], [], pen=pg.mkPen(c, width=2),
                                                  name="left foot" if f == "L" else "right foot")
                           for f, c in FOOT_COLORS.items()}
        self._layout()

        self.timer = QTimer(self)
        self.timer.timeout.connect(lambda: self.model.advance())
        ev = self.model.events
        ev.clips.connect(self._on_clip)
        ev.features.connect(self._on_features)
        ev.settings.connect(lambda _v: self.request_blend())
        ev.output.connect(self._on_output)
        ev.frame.connect(lambda _k: self._show_frame())
        self.runner.sigResult.connect(lambda _rid, out: self.model.accept(out))
        self.runner.sigFailed.connect(lambda _rid, msg: self._on_failed(msg))

    def _layout(self) -> None:
        top = QHBoxLayout()
        for w in (*self.load_buttons.values(), QLabel("method"), self.method_box,
                  self.t_label, self.slider, self.detect_button, self.play_button,
                  self.export_button, self.frames_button):
            top.addWidget(w)
        views = QHBoxLayout()
        for n in CLIPS:
            col = QVBoxLayout()
            col.addWidget(self.clips[n].view, 3)
            col.addWidget(self.clips[n].timeline, 1)
            views.addLayout(col, 1)
        views.addWidget(self.blend_view, 1)
        lay = QVBoxLayout(self)
        lay.addLayout(top)
        lay.addLayout(views, 3)
        lay.addWidget(self.foot_plot, 2)
        lay.addWidget(self.status)

    # -- public API -------------------------------------------------------------------
    @property
    def result(self):
        """The shown :class:`~morph_app.motion.BlendResult` (None before the first)."""
        return self.model.output.result if self.model.output is not None else None

    @property
    def t(self) -> float:
        return self.model.t

    @property
    def method(self) -> str:
        return self.model.method.value

    def load(self, path_a, path_b) -> None:
        """Load both clips (``InputError`` propagates for unreadable or mismatched files)."""
        a, b = read_bvh(path_a), read_bvh(path_b)
        self.model.set_clips(a, b)
        self.model.detect_features()
        self.status.setText(f"A: {Path(path_a).name} ({a.duration:.2f} s), "
                            f"B: {Path(path_b).name} ({b.duration:.2f} s)")
        self.request_blend()

    def feature_times(self) -> tuple[list[float], list[float]]:
        return list(self.model.features("A")), list(self.model.features("B"))

    def set_feature_times(self, times_a, times_b) -> None:
        self.edit_features("A", times_a)
        self.edit_features("B", times_b)

    def edit_features(self, name: str, times) -> None:
        try:
            self.model.set_features(name, times)
        except InputError as exc:
            self._show_error(str(exc))
            self.clips[name].show_features(self.model.features(name))

    def detect_features(self) -> None:
        """Place markers at the first three knee crossings of both clips."""
        self.model.detect_features()

    def set_t(self, t: float) -> None:
        self.model.set_t(t)

    def set_method(self, method: str) -> None:
        try:
            self.model.set_method(method)
        except InputError as exc:
            self._show_error(str(exc))

    def request_blend(self) -> None:
        """Blend the current settings in the background; the newest request wins."""
        req = self.model.blend_request()
        if req is None:
            return
        self.status.setText("solving…")
        self.runner.submit(lambda ctx, req=req: run_blend(req, cancel=ctx.cancel))

    def wait_idle(self) -> bool:
        """Whether no blend is running or pending (tests poll this)."""
        return self.runner.idle

    def shutdown(self, timeout_s: float = 1.0) -> bool:
        """Stop playing, cancel the blend and join its thread (window close)."""
        self.timer.stop()
        return self.runner.shutdown(timeout_s)

    def export_bvh(self, path) -> None:
        if self.result is None:
            raise InputError("there is no blend to export yet")
        write_bvh(path, self.result.motion)

    def export_frames(self, folder, size=(640, 360)) -> list[Path]:
        """PNG frames of the blend (skeleton and foot trajectories), as the CLI draws them."""
        if self.result is None:
            raise InputError("there is no blend to export yet")
        from ..io.encoders import write_png_sequence
        from ..motion.render import render_side_frames

        images = render_side_frames(self.result.motion, size=size)
        return write_png_sequence(folder, images, fps=1.0 / self.result.motion.frame_time,
                                  overwrite=True)

    def set_playing(self, on: bool) -> None:
        if on:
            self.timer.start(33)
        else:
            self.timer.stop()
        self.play_button.setText("Pause" if on else "Play")
        if self.play_button.isChecked() != on:
            self.play_button.setChecked(on)

    # -- model -> views ---------------------------------------------------------------
    def _on_clip(self, name: str) -> None:
        self.clips[name].set_motion(self.model.clips[name])
        self._show_frame()

    def _on_features(self, name: str) -> None:
        self.clips[name].show_features(self.model.features(name))
        if self.model.method is BlendMethod.FEATURES:
            self.request_blend()

    def _on_output(self, out: BlendOutput | None) -> None:
        if out is None:
            return
        result = out.result
        for f, item in self.foot_items.items():
            tr = out.tracks[f]
            item.setData(tr.ankle[:, 2], tr.ankle[:, 1])
        pos = out.positions
        self.blend_view.setXRange(pos[..., 2].min(), pos[..., 2].max(), padding=0.05)
        self.blend_view.setYRange(min(pos[..., 1].min(), 0.0), pos[..., 1].max(),
                                  padding=0.05)
        self.status.setText(f"{result.method.value}, t = {result.t:.2f}: "
                            f"{result.motion.duration:.2f} s, solve "
                            f"{out.alignment.seconds:.3f} s")
        self._show_frame()
        self.sigBlendReady.emit(result)

    def _on_failed(self, message: str) -> None:
        self.status.setText(f"error: {message}")
        self._show_error(message)

    def _show_error(self, msg: str) -> None:
        self.error_box = QMessageBox(QMessageBox.Icon.Warning, "Motion", msg,
                                     QMessageBox.StandardButton.Ok, self)
        self.error_box.open()  # not exec(): never blocks the event loop
        self.sigError.emit(msg)

    def _show_frame(self) -> None:
        m = self.model
        self.t_label.setText(f"t = {m.t:.2f}")
        if self.slider.value() != int(round(100 * m.t)):
            self.slider.setValue(int(round(100 * m.t)))
        if self.method_box.currentText() != m.method.value:
            self.method_box.setCurrentText(m.method.value)
        frac = m.fraction
        for view in self.clips.values():
            view.show_frame(frac)
        if m.output is not None:
            k = m.frame % m.n_frames
            x, y = _bone_pairs(m.output.result.motion, m.output.positions[k])
            self.blend_bones.setData(x, y)

    # -- dialogs ----------------------------------------------------------------------
    def _on_load_clicked(self, name: str) -> None:
        path, _ = QFileDialog.getOpenFileName(self, f"Load clip {name}", "",
                                              "BVH motion (*.bvh)")
        if not path:
            return
        try:
            self.model.set_clip(name, read_bvh(path))
        except InputError as exc:
            self._show_error(str(exc))
            return
        if not self.model.ready:
            self.status.setText(f"{name}: {Path(path).name}; now load the other clip")
        self.model.detect_features()
        self.request_blend()

    def _on_export_clicked(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Export blend", "blend.bvh",
                                              "BVH motion (*.bvh)")
        if path:
            try:
                self.export_bvh(path)
            except (InputError, OSError) as exc:
                self._show_error(str(exc))

    def _on_frames_clicked(self) -> None:
        folder = QFileDialog.getExistingDirectory(self, "Export frames into")
        if folder:
            try:
                self.export_frames(folder)
            except (InputError, OSError) as exc:
                self._show_error(str(exc))

    def closeEvent(self, event) -> None:  # noqa: N802 - Qt override
        self.shutdown()
        super().closeEvent(event)
