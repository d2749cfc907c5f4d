"""The app's Motion mode: blend two BVH clips with feature times (paper §4.2, Figs. 5–6).

A view of a :class:`~morph_app.model.motion.state.MotionModel`:

* a skeleton view (:func:`~morph_app.gui.motion.skeleton_view3d.make_skeleton_view`: the 3-D
  view where OpenGL works, else the 2-D side view; *Side view* switches) showing A, B and
  the blend, side by side or overlaid, over the ground with the feet's contact marks;
  beside it, the blend's foot trajectories as in the paper's figures;
* a timeline per clip (:class:`~morph_app.gui.motion.timeline.MotionTimeline`): contacts,
  the feature times as draggable markers (each drag is a command on :attr:`undo_stack`),
  the time warp;
* one :class:`~morph_app.gui.motion.playhead.Playhead` on the blend's clock driving every view
  (each clip at the instant the blend takes from it), with play, loop and speed;
* the options (:class:`~morph_app.gui.motion.options.MotionOptions`) and a picker for the
  bundled clips.

Blends run on the app's one worker mechanism (:class:`~morph_app.gui.common.jobs.JobRunner`):
the newest request wins; changes within one event-loop turn make one request.

Signals
-------
sigBlendReady(object)
    A :class:`~morph_app.motion.BlendResult` has been shown.
sigError(str)
    A blend, load or edit failed (also shown in a message box).
sigStatus(str)
    The status line changed (:attr:`MotionPanel.status_text`).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtGui import QUndoStack
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QFileDialog,
    QHBoxLayout,
    QMessageBox,
    QPushButton,
    QSplitter,
    QStackedWidget,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from ...core.errors import InputError
from ...model.motion.state import CLIPS, BlendOutput, MotionModel, run_blend
from ...model.motion.views import ClipFigure
from ...motion import BlendMethod, read_bvh, write_bvh
from ..common import solver_pool
from ..common.jobs import JobRunner
from ..common.style import configure_pyqtgraph, pen
from .options import MotionOptions
from .playhead import Playhead, PlayheadBar, TimeMap
from .skeleton_view3d import (
    SkeletonSideView,
    SkeletonView3D,
    make_skeleton_view,
    opengl_available,
)
from .timeline import FeatureTimesCommand, FeatureTimesEdit, MotionTimeline

__all__ = ["MotionPanel", "BUNDLED_PAIRS", "CLIP_COLORS", "is_motion_file"]

CLIP_COLORS = {"A": (0.16, 0.44, 0.80, 1.0), "B": (0.90, 0.45, 0.10, 1.0),
               "blend": (0.20, 0.20, 0.24, 1.0)}
FOOT_COLORS = {"L": (0.12, 0.47, 0.71, 1.0), "R": (1.0, 0.50, 0.05, 1.0)}
BUNDLED_PAIRS = {  # picker entry -> (clip A, clip B) in resources/motion
    "Fig. 5: walk_a + walk_b_delayed": ("walk_a", "walk_b_delayed"),
    "Fig. 6: obstacle_low + obstacle_high": ("obstacle_low", "obstacle_high"),
}
_PICKER_PROMPT = "Bundled clips…"
MOTION_SUFFIX = ".bvh"


def is_motion_file(path) -> bool:
    return str(path).lower().endswith(MOTION_SUFFIX)


class MotionPanel(QWidget):
    """Load two BVH clips, place feature times, blend, play and export (see module doc).

    Parameters
    ----------
    model : MotionModel, optional
    prefer_3d : bool
        Start with the 3-D view where OpenGL works.
    """

    sigBlendReady = Signal(object)
    sigError = Signal(str)
    sigStatus = Signal(str)

    def __init__(self, model: MotionModel | None = None, prefer_3d: bool = True, parent=None):
        super().__init__(parent)
        configure_pyqtgraph()
        self.model = model if model is not None else MotionModel()
        self.undo_stack = QUndoStack(self)
        self.runner = JobRunner("motion", parent=self)
        self.playhead = Playhead(0.0, parent=self)
        self.error_box: QMessageBox | None = None
        self.status_text = "Motion: load two BVH clips, or pick a bundled pair"
        self._blend_timer = QTimer(self)  # coalesces the changes of one event-loop turn
        self._blend_timer.setSingleShot(True)
        self._blend_timer.setInterval(0)
        self._blend_timer.timeout.connect(self.request_blend)
        self._new_clips = True
        self._feet = self.model.settings.feet

        self.options = MotionOptions(self.model)
        self.timelines = {n: MotionTimeline(n) for n in CLIPS}
        self.playhead_bar = PlayheadBar(self.playhead)
        self.view_stack = QStackedWidget()
        self.skeleton_view = self._add_view(make_skeleton_view(prefer_3d))
        self.foot_plot = pg.PlotWidget(title="foot trajectories of the blend")
        self.foot_plot.setBackground("w")
        self.foot_plot.setLabel("bottom", "forward")
        self.foot_plot.setLabel("left", "height")
        self.foot_plot.addLegend(offset=(10, 5))
        self.foot_items = {f: self.foot_plot.plot([], [], pen=pen(c, 2.0),
                                                  name="left foot" if f == "L" else "right foot")
                           for f, c in FOOT_COLORS.items()}
        self._make_toolbar()
        self._layout()
        self._connect()
        self._show_clips()

    # -- construction -----------------------------------------------------------------
    def _add_view(self, view):
        self.view_stack.addWidget(view)
        self.view_stack.setCurrentWidget(view)
        view.attach_playhead(self.playhead)
        return view

    def _make_toolbar(self) -> None:
        self.load_buttons = {n: QPushButton(f"Load {n}…") for n in CLIPS}
        for n, btn in self.load_buttons.items():
            btn.setToolTip(f"open a BVH file as clip {n}")
        self.picker = QComboBox()
        self.picker.addItem(_PICKER_PROMPT)
        for label in BUNDLED_PAIRS:
            self.picker.addItem(label)
        self.picker.setToolTip("open a pair of the bundled clips (resources/motion)")
        self.picker.setSizeAdjustPolicy(
            QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        self.picker.setMinimumContentsLength(14)  # the labels are long: keep the bar narrow
        self.detect_button = QPushButton("Detect features")
        self.detect_button.setToolTip("feature times at the first three knee crossings of "
                                      "both clips")
        self.add_button = QPushButton("Add pair")
        self.add_button.setToolTip("a feature on both clips at the playhead's instant")
        self.remove_button = QPushButton("Remove pair")
        self.remove_button.setToolTip("remove the feature pair nearest the playhead")
        self.side_view_box = QCheckBox("Side view")
        self.side_view_box.setToolTip("the 2-D side view instead of the 3-D view")
        if not opengl_available():
            self.side_view_box.setChecked(True)
            self.side_view_box.setEnabled(False)
            self.side_view_box.setToolTip("the 3-D view needs OpenGL, unavailable here")
        else:
            self.side_view_box.setChecked(isinstance(self.skeleton_view, SkeletonSideView))
        self.export_button = QPushButton("Export BVH…")
        self.frames_button = QPushButton("Export frames…")

    def _layout(self) -> None:
        bar = QHBoxLayout()
        for w in (*self.load_buttons.values(), self.picker, self.detect_button,
                  self.add_button, self.remove_button, self.side_view_box):
            bar.addWidget(w)
        bar.addStretch(1)
        bar.addWidget(self.export_button)
        bar.addWidget(self.frames_button)
        self.view_tabs = QTabWidget()
        self.view_tabs.addTab(self.view_stack, "Skeletons")
        self.view_tabs.addTab(self.foot_plot, "Foot trajectories")
        lines = QWidget()
        col = QVBoxLayout(lines)
        col.setContentsMargins(0, 0, 0, 0)
        col.addWidget(self.playhead_bar)
        row = QHBoxLayout()  # side by side: each timeline keeps the height to read it
        for n in CLIPS:
            row.addWidget(self.timelines[n], 1)
        col.addLayout(row, 1)
        self.splitter = QSplitter(Qt.Orientation.Vertical)
        self.splitter.addWidget(self.view_tabs)
        self.splitter.addWidget(lines)
        self.splitter.setStretchFactor(0, 3)
        self.splitter.setStretchFactor(1, 2)
        self.splitter.setSizes([420, 280])  # the timelines need height to be read
        body = QHBoxLayout()
        body.addWidget(self.splitter, 1)
        self.options.setMaximumWidth(290)
        body.addWidget(self.options)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addLayout(bar)
        lay.addLayout(body, 1)

    def _connect(self) -> None:
        for n, btn in self.load_buttons.items():
            btn.clicked.connect(lambda _c=False, n=n: self._on_load_clicked(n))
        self.picker.activated.connect(self._on_picked)
        self.detect_button.clicked.connect(self.detect_features)
        self.add_button.clicked.connect(self.add_feature_pair)
        self.remove_button.clicked.connect(self.remove_feature_pair)
        self.side_view_box.toggled.connect(self.set_side_view)
        self.export_button.clicked.connect(self._on_export_clicked)
        self.frames_button.clicked.connect(self._on_frames_clicked)
        self.options.sigMessage.connect(self._show_error)
        for tl in self.timelines.values():
            tl.sigFeatureTimesEdited.connect(self._on_timeline_edit)
        ev = self.model.events
        ev.clips.connect(self._on_clip)
        ev.features.connect(self._on_features)
        ev.settings.connect(lambda _s: self._on_settings())
        ev.output.connect(self._on_output)
        self.runner.sigResult.connect(lambda _rid, out: self._accept(out))
        self.runner.sigFailed.connect(lambda _rid, msg: self._on_failed(msg))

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
        self._new_clips = True
        self.model.set_clips(a, b, (Path(path_a).name, Path(path_b).name))
        self.undo_stack.clear()  # edits of the previous clips mean nothing now
        self.model.detect_features()
        self._schedule_blend()

    def open_clips(self, paths) -> None:
        """Two paths: clips A and B; one: the first empty clip (else A). ``InputError``
        for anything else or an unreadable file."""
        paths = [str(p) for p in paths]
        if len(paths) == 2:
            self.load(*paths)
            return
        if len(paths) != 1:
            raise InputError(f"{len(paths)} BVH files given: open one clip, or two (A and B)")
        name = next((n for n in CLIPS if self.model.clips[n] is None), "A")
        self.load_clip(name, paths[0])

    def load_clip(self, name: str, path) -> None:
        """Load one clip (``InputError`` for unreadable files or another skeleton)."""
        motion = read_bvh(path)
        self._new_clips = True
        self.model.set_clip(name, motion, Path(path).name)
        self.undo_stack.clear()
        if self.model.ready:
            self.model.detect_features()
            self._schedule_blend()
        else:
            other = "B" if name == "A" else "A"
            self._set_status(f"{name}: {Path(path).name} ({motion.n_frames} frames); now "
                             f"load clip {other}")

    def open_bundled(self, label: str) -> None:
        """Open a pair of :data:`BUNDLED_PAIRS` by its picker label."""
        from ...motion.make_clips import clip_path

        if label not in BUNDLED_PAIRS:
            raise InputError(f"no bundled pair {label!r}; choose one of "
                             f"{', '.join(BUNDLED_PAIRS)}")
        a, b = BUNDLED_PAIRS[label]
        self.load(clip_path(a), clip_path(b))

    def feature_times(self) -> tuple[list[float], list[float]]:
        return list(self.model.features("A")), list(self.model.features("B"))

    def edit_features(self, changes: dict, text: str = "") -> bool:
        """Set feature times ``{clip: times}`` as one undoable command; False (and an
        error shown) if the model refuses them."""
        edits = [FeatureTimesEdit(n, np.asarray(self.model.features(n)), np.asarray(t))
                 for n, t in changes.items()]
        try:
            for e in edits:
                self.model.check_features(e.clip, e.new)
        except InputError as exc:
            self._show_error(str(exc))
            self._on_features_all()
            return False
        if len(edits) == 1 and not text:
            self.undo_stack.push(FeatureTimesCommand(edits[0], self._apply_features))
            return True
        self.undo_stack.beginMacro(text or "change the features")
        for e in edits:
            self.undo_stack.push(FeatureTimesCommand(e, self._apply_features))
        self.undo_stack.endMacro()
        return True

    def set_feature_times(self, times_a, times_b) -> bool:
        return self.edit_features({"A": times_a, "B": times_b}, "set the feature times")

    def detect_features(self) -> None:
        """Features at the first three knee crossings of both clips (undoable)."""
        try:
            found = self.model.detected_features()
        except InputError as exc:
            self._show_error(str(exc))
            return
        if found:
            self.edit_features(found, "detect the features")

    def clip_times(self) -> dict[str, float]:
        """Each clip's own time at the playhead (the instants the blend shows)."""
        out = self.model.output
        t = self.playhead.time
        if out is None:
            return {n: t for n in CLIPS}
        maps = self._time_maps(out)
        return {n: maps[n](t) for n in CLIPS}

    def add_feature_pair(self) -> None:
        """A feature on both clips at the playhead's instant of each (undoable)."""
        if not self.model.ready:
            return
        times = self.clip_times()
        self.edit_features({n: [*self.model.features(n), times[n]] for n in CLIPS},
                           "add a feature pair")

    def remove_feature_pair(self) -> None:
        """Remove the pair whose feature on A is nearest the playhead (undoable)."""
        fa, fb = self.feature_times()
        if not fa or len(fa) != len(fb):
            self._show_error("no feature pair to remove (the clips need as many features)")
            return
        k = int(np.argmin(np.abs(np.asarray(fa) - self.clip_times()["A"])))
        self.edit_features({"A": fa[:k] + fa[k + 1:], "B": fb[:k] + fb[k + 1:]},
                           f"remove feature pair {k + 1}")

    def set_t(self, t: float) -> None:
        self.model.set_t(t)

    def set_method(self, method: str) -> None:
        try:
            self.model.set_method(method)
        except InputError as exc:
            self._show_error(str(exc))

    def set_settings(self, **changes) -> None:
        """Change blend settings (``InputError`` propagates)."""
        self.model.set_settings(**changes)

    def request_blend(self) -> None:
        """Blend the current settings in the background; the newest request wins."""
        self._blend_timer.stop()
        req = self.model.blend_request()
        if req is None:
            return
        self._set_status("blending…")
        self.runner.submit(solver_pool.process_body(solver_pool.BACKGROUND, run_blend, (req,),
                                                    {"cancel": solver_pool.CANCEL}))

    def wait_idle(self) -> bool:
        """Whether no blend is running, pending or scheduled (tests poll this)."""
        return self.runner.idle and not self._blend_timer.isActive()

    def shutdown(self, timeout_s: float = 1.0) -> bool:
        """Stop playing, cancel the blend and join its thread (window close)."""
        self.playhead.pause()
        self._blend_timer.stop()
        return self.runner.shutdown(timeout_s)

    def set_playing(self, on: bool) -> None:
        if on:
            self.playhead.play()
        else:
            self.playhead.pause()

    def toggle_play(self) -> None:
        self.playhead.toggle()

    def set_side_view(self, on: bool) -> None:
        """The 2-D side view (on) or the 3-D view (where OpenGL works)."""
        want = SkeletonSideView if on or not opengl_available() else SkeletonView3D
        if isinstance(self.skeleton_view, want):
            return
        old = self.skeleton_view
        found = [w for w in (self.view_stack.widget(i) for i in range(self.view_stack.count()))
                 if isinstance(w, want)]
        self.skeleton_view = found[0] if found else self._add_view(want())
        self.view_stack.setCurrentWidget(self.skeleton_view)
        self.skeleton_view.set_layout(old.layout_mode)
        self._new_clips = True
        self._show_clips()
        self.side_view_box.blockSignals(True)  # showing the view is no request to switch
        self.side_view_box.setChecked(isinstance(self.skeleton_view, SkeletonSideView))
        self.side_view_box.blockSignals(False)

    def export_bvh(self, path) -> None:
        if self.result is None:
            raise InputError("there is no blend to export yet")
        write_bvh(path, self.result.motion)

    def export_frames(self, folder, size=(640, 360)) -> list[Path]:
        """PNG frames of the blend (skeleton and foot trajectories), as the CLI draws them."""
        if self.result is None:
            raise InputError("there is no blend to export yet")
        from ...io.encoders import write_png_sequence
        from ...motion.render import render_side_frames

        images = render_side_frames(self.result.motion, size=size)
        return write_png_sequence(folder, images, fps=1.0 / self.result.motion.frame_time,
                                  overwrite=True)

    # -- model -> views ---------------------------------------------------------------
    def _apply_features(self, name: str, times) -> None:
        """What a feature command does and undoes."""
        self.model.set_features(name, list(times))

    def _on_clip(self, name: str) -> None:
        fig = self.model.figure(name)
        if fig is None:  # the clip was closed again before this signal arrived
            return
        tl = self.timelines[name]
        tl.set_clip(fig.n_frames, fig.fps)
        tl.set_contacts(fig.contacts)
        self._show_clips()

    def _on_features(self, name: str) -> None:
        self.timelines[name].set_feature_times(self.model.features(name))
        if self.model.method is BlendMethod.FEATURES:
            self._schedule_blend()

    def _on_features_all(self) -> None:
        for n in CLIPS:
            if self.model.clips[n] is not None:
                self.timelines[n].set_feature_times(self.model.features(n))

    def _on_settings(self) -> None:
        if self.model.settings.feet != self._feet:  # contacts depend on the feet
            self._feet = self.model.settings.feet
            for n in CLIPS:
                fig = self.model.figure(n)
                if fig is not None:
                    self.timelines[n].set_contacts(fig.contacts)
            self._show_clips()
        self._schedule_blend()

    def _accept(self, out: BlendOutput) -> None:
        if not self.model.accept(out):
            self._schedule_blend()  # the clips changed while it ran

    def _on_output(self, out: BlendOutput | None) -> None:
        if out is None:
            for item in self.foot_items.values():
                item.setData([], [])
            for n in CLIPS:
                self.timelines[n].set_warp([], [])
            self._show_clips()
            return
        for f, item in self.foot_items.items():
            tr = out.tracks.get(f)
            if tr is None:
                item.setData([], [])
            else:
                item.setData(tr.ankle[:, 2], tr.ankle[:, 1])
        w = out.warp
        self.timelines["A"].set_warp(w.a, w.b, "B")
        self.timelines["B"].set_warp(w.b, w.a, "A")
        self._show_clips()
        self._set_status(self._describe(out))
        self.sigBlendReady.emit(out.result)

    def _describe(self, out: BlendOutput) -> str:
        r, al = out.result, out.alignment
        energy = "energy —" if al.energy is None else f"energy {al.energy:.4g}"
        text = (f"Motion: blend {r.motion.n_frames} frames ({r.motion.duration:.2f} s) · "
                f"{r.method.value}, t = {r.t:.2f} · {energy} · solve {al.seconds:.3f} s")
        return text + "".join(f" · warning: {w}" for w in out.warnings)

    def _time_maps(self, out: BlendOutput) -> dict[str, TimeMap]:
        tm = out.times
        return {"A": TimeMap(tm.shared, tm.a, tm.period_a),
                "B": TimeMap(tm.shared, tm.b, tm.period_b)}

    def _skeleton_clip(self, fig: ClipFigure, color_key: str,
                       time_map: TimeMap | None) -> ClipFigure:
        contacts = fig.contacts if fig.feet else ()
        return dataclasses.replace(fig, contacts=contacts, color=CLIP_COLORS[color_key],
                                   time_map=time_map)

    def _show_clips(self) -> None:
        """Hand the views and the playhead what they show now: the clips, and the blend
        on the playhead's clock with each clip at the instant it contributes."""
        out = self.model.output
        figs = {n: self.model.figure(n) for n in CLIPS}
        maps: dict[str, TimeMap | None]
        if out is not None:
            maps = dict(self._time_maps(out))
            clips = [self._skeleton_clip(f, n, maps[n]) for n, f in figs.items()
                     if f is not None]  # a blend has both clips
            clips.append(self._skeleton_clip(out.figure, "blend", None))
            duration = out.times.duration
        else:
            maps = {n: None for n in CLIPS}
            clips = [self._skeleton_clip(f, n, None) for n, f in figs.items() if f is not None]
            duration = max([f.duration for f in figs.values() if f is not None], default=0.0)
        for n in CLIPS:
            if figs[n] is not None:
                self.timelines[n].attach_playhead(self.playhead, maps[n])
        self.playhead.set_duration(duration)
        if clips:
            reset = self._new_clips or len(clips) != len(self.skeleton_view.clips)
            self.skeleton_view.set_clips(clips, reset_camera=reset)
            self._new_clips = False

    def _schedule_blend(self) -> None:
        if self.model.ready:
            self._blend_timer.start()

    def _on_timeline_edit(self, clip: str, old, new) -> None:
        self.edit_features({clip: new})

    def _on_failed(self, message: str) -> None:
        self._set_status(f"Motion: blend failed: {message}")
        self._show_error(message)

    def _set_status(self, text: str) -> None:
        if text != self.status_text:
            self.status_text = text
            self.sigStatus.emit(text)

    def _show_error(self, msg: str) -> None:
        self.error_box = QMessageBox(QMessageBox.Icon.Warning, "Motion", msg,
                                     QMessageBox.StandardButton.Ok, self)
        self.error_box.open()  # not exec(): never blocks the event loop
        self.sigError.emit(msg)

    # -- dialogs ----------------------------------------------------------------------
    def _on_picked(self, index: int) -> None:
        label = self.picker.itemText(index)
        self.picker.setCurrentIndex(0)
        if label in BUNDLED_PAIRS:
            try:
                self.open_bundled(label)
            except InputError as exc:
                self._show_error(str(exc))

    def _on_load_clicked(self, name: str) -> None:
        path, _ = QFileDialog.getOpenFileName(self, f"Load clip {name}", "",
                                              "BVH motion (*.bvh)")
        if path:
            try:
                self.load_clip(name, path)
            except InputError as exc:
                self._show_error(str(exc))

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

    def closeEvent(self, event) -> None:  # Qt override
        self.shutdown()
        super().closeEvent(event)
