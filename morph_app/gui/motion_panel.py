"""The app's Motion mode: blend two BVH walks with feature times (paper §4.2, Figs. 5–6).

One self-contained widget, :class:`MotionPanel`. Two clips play side by side in a side
projection (forward to the right, up), each over a timeline that plots its knee signal
(left knee ahead of the right knee) with the feature times as draggable markers: double-click
a timeline to add one, drag to move, right-click a marker to delete it, *Detect* to find
the first three knee crossings. The blend (slider t, method selector) plays in a third view,
with its foot trajectories drawn as in the paper's figures. The solve runs in a superqt
worker thread; a newer request supersedes the result of an older one.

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
from PySide6.QtCore import QPointF, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QImage, QPainter, QPen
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
from superqt.utils import thread_worker

from ..core.errors import InputError
from ..motion import (
    BlendMethod,
    Motion,
    align_motions,
    blend_motions,
    detect_knee_crossings,
    foot_tracks,
    forward_kinematics,
    knee_signal,
    read_bvh,
    write_bvh,
)

__all__ = ["MotionPanel"]

FOOT_COLORS = {"L": (31, 119, 180), "R": (255, 127, 14)}
CLIPS = ("A", "B")


def _bone_pairs(motion: Motion, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x (forward), y (up) arrays of bone end points in pairs, for ``connect="pairs"``."""
    idx = [(j.parent, k) for k, j in enumerate(motion.skeleton.joints) if j.parent >= 0]
    pairs = np.array(idx).reshape(-1)
    return positions[pairs, 2], positions[pairs, 1]


def _compute(a, b, t, method, features, cache):
    """Worker body: align (reusing ``cache`` when the key matches) and blend."""
    key = (method, None if method not in ("features",) else
           tuple(map(tuple, features)))
    alignment = cache.get(key)
    if alignment is None:
        alignment = align_motions(a, b, method, features if method == "features" else "auto")
    return key, alignment, blend_motions(a, b, t, alignment=alignment)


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

    # -- data -------------------------------------------------------------------------
    def set_motion(self, motion: Motion) -> None:
        self.motion = motion
        self.positions = forward_kinematics(motion).positions
        self.signal.setData(motion.times, knee_signal(motion))
        self.timeline.setXRange(0, motion.duration, padding=0.02)
        pos = self.positions
        self.view.setXRange(pos[..., 2].min(), pos[..., 2].max(), padding=0.05)
        self.view.setYRange(min(pos[..., 1].min(), 0.0), pos[..., 1].max(), padding=0.05)
        self.set_features([])

    def feature_times(self) -> list[float]:
        return sorted(float(m.value()) for m in self.markers)

    def set_features(self, times) -> None:
        for m in self.markers:
            self.timeline.removeItem(m)
        self.markers = []
        for t in times:
            self.add_marker(float(t), notify=False)

    def add_marker(self, time: float, notify: bool = True) -> pg.InfiniteLine:
        line = pg.InfiniteLine(pos=time, angle=90, movable=True,
                               pen=pg.mkPen((200, 30, 30), width=2),
                               hoverPen=pg.mkPen((255, 80, 80), width=3))
        if self.motion is not None:
            line.setBounds((0.0, self.motion.duration))
        line.sigPositionChangeFinished.connect(lambda _l: self.panel._on_features_edited())
        line.sigClicked.connect(self._on_marker_click)
        self.timeline.addItem(line)
        self.markers.append(line)
        if notify:
            self.panel._on_features_edited()
        return line

    def remove_marker(self, line: pg.InfiniteLine) -> None:
        if line in self.markers:
            self.markers.remove(line)
            self.timeline.removeItem(line)
            self.panel._on_features_edited()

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

    def __init__(self, parent=None):
        super().__init__(parent)
        self.clips = {n: _ClipView(self, n) for n in CLIPS}
        self.result = None
        self._cache: dict = {}
        self._request = 0
        self._shown = 0
        self._worker = None
        self._pending = False
        self._frame = 0
        self.error_box: QMessageBox | None = None

        self.load_buttons = {n: QPushButton(f"Load {n}…") for n in CLIPS}
        for n, btn in self.load_buttons.items():
            btn.clicked.connect(lambda _c=False, n=n: self._on_load_clicked(n))
        self.method_box = QComboBox()
        for m in BlendMethod:
            self.method_box.addItem(m.value)
        self.method_box.setCurrentText(BlendMethod.FEATURES.value)
        self.method_box.currentTextChanged.connect(lambda _m: self.request_blend())
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setRange(0, 100)
        self.slider.setValue(50)
        self.slider.valueChanged.connect(self._on_slider)
        self.t_label = QLabel("t = 0.50")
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

        self.timer = QTimer(self)
        self.timer.timeout.connect(self._on_tick)

    # -- public API -------------------------------------------------------------------
    @property
    def t(self) -> float:
        return self.slider.value() / 100.0

    @property
    def method(self) -> str:
        return self.method_box.currentText()

    def load(self, path_a, path_b) -> None:
        """Load both clips (``InputError`` propagates for unreadable or mismatched files)."""
        a, b = read_bvh(path_a), read_bvh(path_b)
        diff = a.skeleton.difference(b.skeleton)
        if diff is not None:
            raise InputError(f"the two clips have different skeletons: {diff}")
        self.clips["A"].set_motion(a)
        self.clips["B"].set_motion(b)
        self._cache.clear()
        self.detect_features(request=False)
        self.status.setText(f"A: {Path(path_a).name} ({a.duration:.2f} s), "
                            f"B: {Path(path_b).name} ({b.duration:.2f} s)")
        self._show_frame()
        self.request_blend()

    def feature_times(self) -> tuple[list[float], list[float]]:
        return self.clips["A"].feature_times(), self.clips["B"].feature_times()

    def set_feature_times(self, times_a, times_b) -> None:
        self.clips["A"].set_features(times_a)
        self.clips["B"].set_features(times_b)
        self._on_features_edited()

    def detect_features(self, request: bool = True) -> None:
        """Place markers at the first three knee crossings of both clips."""
        for view in self.clips.values():
            if view.motion is not None:
                view.set_features(detect_knee_crossings(view.motion).times)
        if request:
            self._on_features_edited()

    def set_t(self, t: float) -> None:
        self.slider.setValue(int(round(100 * t)))

    def set_method(self, method: str) -> None:
        self.method_box.setCurrentText(BlendMethod(method).value)

    def request_blend(self) -> None:
        """Start a solve for the current settings; the newest request wins."""
        a, b = self.clips["A"].motion, self.clips["B"].motion
        if a is None or b is None:
            return
        self._request += 1
        if self._worker is not None:
            self._pending = True  # one at a time: run the newest state when this ends
            return
        self._start(self._request)

    def wait_idle(self) -> bool:
        """Whether no solve is running or pending (tests poll this)."""
        return self._worker is None and not self._pending

    def export_bvh(self, path) -> None:
        if self.result is None:
            raise InputError("there is no blend to export yet")
        write_bvh(path, self.result.motion)

    def export_frames(self, folder, size=(640, 360)) -> list[Path]:
        """PNG frames of the blend (skeleton and foot trajectories), drawn with QPainter."""
        if self.result is None:
            raise InputError("there is no blend to export yet")
        from ..io.encoders import write_png_sequence

        images = [_render_frame(self.result.motion, self._blend_pos, self._tracks, k, size)
                  for k in range(self.result.motion.n_frames)]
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

    # -- worker -----------------------------------------------------------------------
    def _start(self, request_id: int) -> None:
        self._pending = False
        a, b = self.clips["A"].motion, self.clips["B"].motion
        features = self.feature_times()
        worker = thread_worker(_compute, start_thread=False, ignore_errors=True)(
            a, b, self.t, self.method, features, dict(self._cache))
        worker.returned.connect(lambda out, rid=request_id: self._on_result(rid, out))
        worker.errored.connect(lambda exc, rid=request_id: self._on_failed(rid, exc))
        worker.finished.connect(self._on_worker_done)
        self._worker = worker
        self.status.setText("solving…")
        worker.start()

    def _on_worker_done(self) -> None:
        self._worker = None
        if self._pending:
            self._start(self._request)

    def _on_result(self, request_id: int, out) -> None:
        key, alignment, result = out
        self._cache[key] = alignment
        if request_id < self._shown or self._pending:
            return  # stale: a newer request is on its way
        self._shown = request_id
        self.result = result
        self._blend_pos = forward_kinematics(result.motion).positions
        self._tracks = foot_tracks(result.motion, floor="clip")
        for f, item in self.foot_items.items():
            tr = self._tracks[f]
            item.setData(tr.ankle[:, 2], tr.ankle[:, 1])
        pos = self._blend_pos
        self.blend_view.setXRange(pos[..., 2].min(), pos[..., 2].max(), padding=0.05)
        self.blend_view.setYRange(min(pos[..., 1].min(), 0.0), pos[..., 1].max(),
                                  padding=0.05)
        al = result.alignment
        self.status.setText(f"{result.method.value}, t = {result.t:.2f}: "
                            f"{result.motion.duration:.2f} s, solve {al.seconds:.3f} s")
        self._show_frame()
        self.sigBlendReady.emit(result)

    def _on_failed(self, request_id: int, exc: Exception) -> None:
        if request_id < self._request and self._pending:
            return
        msg = str(exc) if isinstance(exc, InputError) else f"{type(exc).__name__}: {exc}"
        self.status.setText(f"error: {msg}")
        self._show_error(msg)

    def _show_error(self, msg: str) -> None:
        self.error_box = QMessageBox(QMessageBox.Icon.Warning, "Motion", msg,
                                     QMessageBox.StandardButton.Ok, self)
        self.error_box.open()  # not exec(): never blocks the event loop
        self.sigError.emit(msg)

    # -- events -----------------------------------------------------------------------
    def _on_slider(self, value: int) -> None:
        self.t_label.setText(f"t = {value / 100:.2f}")
        self.request_blend()

    def _on_features_edited(self) -> None:
        self._cache = {k: v for k, v in self._cache.items() if k[0] != "features"}
        if self.method == "features":
            self.request_blend()

    def _on_tick(self) -> None:
        self._frame += 1
        self._show_frame()

    def _show_frame(self) -> None:
        n = self.result.motion.n_frames if self.result is not None else 100
        k = self._frame % max(n, 1)
        frac = k / max(n - 1, 1)
        for view in self.clips.values():
            view.show_frame(frac)
        if self.result is not None:
            x, y = _bone_pairs(self.result.motion, self._blend_pos[k])
            self.blend_bones.setData(x, y)

    def _on_load_clicked(self, name: str) -> None:
        path, _ = QFileDialog.getOpenFileName(self, f"Load clip {name}", "",
                                              "BVH motion (*.bvh)")
        if not path:
            return
        other = self.clips["B" if name == "A" else "A"]
        try:
            if other.motion is None:
                self.clips[name].set_motion(read_bvh(path))
                self.status.setText(f"{name}: {Path(path).name}; now load the other clip")
                self.detect_features(request=False)
                return
            m = read_bvh(path)
            diff = other.motion.skeleton.difference(m.skeleton)
            if diff is not None:
                raise InputError(f"the two clips have different skeletons: {diff}")
            self.clips[name].set_motion(m)
        except InputError as exc:
            self._show_error(str(exc))
            return
        self._cache.clear()
        self.detect_features()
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
        self.timer.stop()
        if self._worker is not None:
            self._worker.quit()
        super().closeEvent(event)


def _render_frame(motion: Motion, positions, tracks, k: int, size) -> np.ndarray:
    """(H, W, 3) uint8 side view of frame ``k``: bones and the feet's paths so far."""
    w, h = size
    z, y = positions[..., 2], positions[..., 1]
    zmin, zmax, ymin, ymax = z.min(), z.max(), min(y.min(), 0.0), y.max()
    scale = 0.9 * min(w / max(zmax - zmin, 1e-9), h / max(ymax - ymin, 1e-9))
    ox = (w - scale * (zmax - zmin)) / 2 - scale * zmin
    oy = (h + scale * (ymax - ymin)) / 2 + scale * ymin

    def pt(zz, yy):
        return QPointF(ox + scale * zz, oy - scale * yy)

    img = QImage(w, h, QImage.Format.Format_RGB888)
    img.fill(QColor(255, 255, 255))
    p = QPainter(img)
    p.setRenderHint(QPainter.RenderHint.Antialiasing)
    p.setPen(QPen(QColor(180, 180, 180), 1))
    p.drawLine(pt(zmin, 0.0), pt(zmax, 0.0))
    for f, tr in tracks.items():
        p.setPen(QPen(QColor(*FOOT_COLORS[f]), 2))
        a = tr.ankle
        for i in range(k):
            p.drawLine(pt(a[i, 2], a[i, 1]), pt(a[i + 1, 2], a[i + 1, 1]))
    p.setPen(QPen(QColor(40, 40, 40), 3))
    for j, joint in enumerate(motion.skeleton.joints):
        if joint.parent >= 0:
            p.drawLine(pt(z[k, joint.parent], y[k, joint.parent]), pt(z[k, j], y[k, j]))
    p.end()
    stride = img.bytesPerLine()
    arr = np.frombuffer(img.constBits(), dtype=np.uint8, count=stride * h).reshape(h, stride)
    return arr[:, : 3 * w].reshape(h, w, 3).copy()
