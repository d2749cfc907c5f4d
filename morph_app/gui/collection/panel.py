"""Collection mode: a folder of shapes on a 2-D map, their mean and its principal modes.

Left, the map (:mod:`~morph_app.gui.collection.map`): classical MDS of the elastic
distance matrix, filled in while the matrix is computed; click two shapes and *Open pair*
sends them to Curves mode. Once the matrix is complete the map rings the outliers of the
elastic depth, and *Clusters* colours it by k-medoids (or linkage) clusters. Right, the
Karcher mean with its landmarks over the aligned shapes, and a slider (and Play) along
each principal mode.

The matrix, then the mean, run on the app's one worker mechanism
(:class:`~morph_app.gui.common.jobs.JobRunner`): the distance job reports each solved pair, the
panel enters them into the :class:`~morph_app.model.collection.state.CollectionModel`, and the
map grows as shapes' rows complete. Opening another folder supersedes the running job.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QFileDialog,
    QHBoxLayout,
    QLabel,
    QProgressBar,
    QPushButton,
    QSlider,
    QSpinBox,
    QSplitter,
    QVBoxLayout,
    QWidget,
)

from ...core.errors import InputError
from ...model.collection.jobs import (
    DistanceOutput,
    MeanOutput,
    PairDistance,
    run_distances,
    run_mean,
)
from ...model.collection.state import (
    CLUSTER_METHODS,
    MAX_CLUSTERS,
    MODE_SIGMA,
    CollectionModel,
    ShapeView,
)
from ...model.palette import LANDMARK_COLOR, LANDMARK_EDGE, SOURCE_COLOR
from ..common.jobs import JobRunner
from ..common.style import make_plot, pen, qcolor
from .map import CollectionMap

__all__ = ["CollectionPanel", "choose_folder", "SLIDER_STEPS", "PLAY_PERIOD_S"]

#: slider ticks on each side of the mean (the slider runs over ±MODE_SIGMA)
SLIDER_STEPS = 50
#: one back-and-forth sweep along a mode while playing (seconds)
PLAY_PERIOD_S = 4.0
_FRAME_MS = 40
_ALIGNED = (0.55, 0.55, 0.55, 1.0)


def choose_folder(parent, start: str = "") -> str:
    """File ▸ Open Folder…: a folder of curve files, or "" if cancelled."""
    return QFileDialog.getExistingDirectory(parent, "Open a folder of shapes", start)


@dataclass(frozen=True)
class _MeanStep:
    """A progress item of the mean job: the alignment pass and the current F."""

    evaluations: int
    value: float


class CollectionPanel(QWidget):
    """Collection mode's widget.

    Signals
    -------
    sigOpenPair(object, object) : two :class:`~morph_app.model.collection.shapes.Shape` to open
        in Curves mode (source, target).
    sigStatus(str) : a line for the status bar.
    sigError(str) : a job failed (the message).
    sigMeanShown() : the mean and its modes are shown.
    """

    sigOpenPair = Signal(object, object)
    sigStatus = Signal(str)
    sigError = Signal(str)
    sigMeanShown = Signal()

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.model = CollectionModel()
        self.runner = JobRunner("collection", parent=self)
        self.status_text = "open a folder of shapes (File ▸ Open Folder…)"
        self._build()
        self._play_timer = QTimer(self)
        self._play_timer.setInterval(_FRAME_MS)
        self._play_timer.timeout.connect(self._advance)
        self._play_t0 = 0.0
        self._connect()
        self._on_selection(())
        self._show_mean(None)

    # -- layout ---------------------------------------------------------------------------
    def _build(self) -> None:
        self.open_button = QPushButton("Open Folder…")
        self.folder_label = QLabel("no folder")
        self.progress = QProgressBar()
        self.progress.setFormat("no shapes yet")  # not "0 / 1 pairs" before any folder
        self.progress.setRange(0, 1)
        self.progress.setValue(0)
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setEnabled(False)
        self.pair_button = QPushButton("Open pair in Curves mode")
        self.pair_button.setToolTip("Click two shapes on the map: the first is the source")
        top = QHBoxLayout()
        for w in (self.open_button, self.folder_label):
            top.addWidget(w)
        top.addWidget(self.progress, 1)
        for w in (self.cancel_button, self.pair_button):
            top.addWidget(w)

        self.map = CollectionMap(self.model)
        self.map_title = QLabel("Map of the collection (classical MDS of elastic distances)")
        self.cluster_spin = QSpinBox()
        self.cluster_spin.setRange(0, MAX_CLUSTERS)
        self.cluster_spin.setSpecialValueText("off")
        self.cluster_spin.setToolTip("Colour the map by this many clusters of the elastic "
                                     "distances (once they are all known)")
        self.cluster_method = QComboBox()
        for name in CLUSTER_METHODS:
            self.cluster_method.addItem(name)
        self.groups_label = QLabel("")
        groups = QHBoxLayout()
        groups.addWidget(QLabel("Clusters"))
        groups.addWidget(self.cluster_spin)
        groups.addWidget(self.cluster_method)
        groups.addWidget(self.groups_label, 1)
        left = QWidget()
        lv = QVBoxLayout(left)
        lv.setContentsMargins(0, 0, 0, 0)
        lv.addWidget(self.map_title)
        lv.addWidget(self.map.widget, 1)
        lv.addLayout(groups)

        self.mean_plot = make_plot(aspect=True)
        mp = self.mean_plot.getPlotItem()
        mp.hideAxis("left")
        mp.hideAxis("bottom")
        self.aligned_items: list[pg.PlotDataItem] = []
        self.mean_item = pg.PlotDataItem(pen=pen(SOURCE_COLOR, 3.0))
        self.mean_item.setZValue(5)
        mp.addItem(self.mean_item)
        self.landmark_item = pg.ScatterPlotItem(size=11, pen=pen(LANDMARK_EDGE, 1.5),
                                                brush=pg.mkBrush(qcolor(LANDMARK_COLOR)))
        self.landmark_item.setZValue(6)
        mp.addItem(self.landmark_item)
        self.landmark_labels: list[pg.TextItem] = []
        self.mean_caption = QLabel("mean: not computed yet")
        self.mode_combo = QComboBox()
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setRange(-SLIDER_STEPS, SLIDER_STEPS)
        self.slider.setValue(0)
        self.slider.setToolTip(f"Along the mode, from -{MODE_SIGMA:g} σ to +{MODE_SIGMA:g} σ")
        self.play_button = QPushButton("Play")
        self.play_button.setCheckable(True)
        controls = QHBoxLayout()
        controls.addWidget(QLabel("Mode"))
        controls.addWidget(self.mode_combo)
        controls.addWidget(QLabel(f"-{MODE_SIGMA:g} σ"))
        controls.addWidget(self.slider, 1)
        controls.addWidget(QLabel(f"+{MODE_SIGMA:g} σ"))
        controls.addWidget(self.play_button)
        right = QWidget()
        rv = QVBoxLayout(right)
        rv.setContentsMargins(0, 0, 0, 0)
        rv.addWidget(self.mean_caption)
        rv.addWidget(self.mean_plot, 1)
        rv.addLayout(controls)

        self.splitter = QSplitter(Qt.Orientation.Horizontal)
        self.splitter.addWidget(left)
        self.splitter.addWidget(right)
        self.splitter.setSizes([640, 520])
        layout = QVBoxLayout(self)
        layout.addLayout(top)
        layout.addWidget(self.splitter, 1)

    def _connect(self) -> None:
        self.open_button.clicked.connect(self.open_folder_dialog)
        self.cancel_button.clicked.connect(self.cancel)
        self.pair_button.clicked.connect(self.open_pair)
        self.mode_combo.currentIndexChanged.connect(self._on_mode_chosen)
        self.slider.valueChanged.connect(self._on_slider)
        self.play_button.toggled.connect(self.set_playing)
        self.cluster_spin.valueChanged.connect(self._on_clusters_asked)
        self.cluster_method.currentTextChanged.connect(self._on_clusters_asked)
        self.runner.sigProgress.connect(self._on_progress)
        self.runner.sigResult.connect(self._on_result)
        self.runner.sigFailed.connect(self._on_failed)
        self.runner.sigCancelled.connect(self._on_cancelled)
        self.runner.sigBusy.connect(self.cancel_button.setEnabled)
        ev = self.model.events
        ev.distances.connect(self._on_distances)
        ev.selection.connect(self._on_selection)
        ev.mean.connect(self._show_mean)
        ev.mode.connect(self._show_view)
        ev.groups.connect(self._show_groups)

    # -- opening ----------------------------------------------------------------------
    def open_folder_dialog(self) -> None:
        start = str(self.model.folder) if self.model.folder else ""
        folder = choose_folder(self, start)
        if folder:
            try:
                self.open_folder(folder)
            except InputError as exc:
                self._say(str(exc))
                self.sigError.emit(str(exc))

    def open_folder(self, folder, **settings) -> None:
        """Load ``folder``'s shapes and start the distance matrix (supersedes a running job).

        Raises
        ------
        InputError
            The folder holds no collection (see ``model.collection.shapes.load_folder``).
        """
        self.set_playing(False)
        self.model.open_folder(folder, **settings)
        same = self.model.duplicates()
        said = f" · identical: {'; '.join(' = '.join(g) for g in same)}" if same else ""
        self.folder_label.setText(f"{Path(folder).name}/ · {len(self.model)} shapes{said}")
        self.progress.setFormat("%v / %m pairs")
        self.progress.setRange(0, self.model.n_pairs)
        self.progress.setValue(self.model.n_known)
        self.start_distances()

    def start_distances(self) -> int:
        """Solve the pairs still unknown, then the mean (one job after the other)."""
        req = self.model.distance_request()
        self._say(f"computing {len(req.pairs)} elastic distances "
                  f"(N = {self.model.options.n_samples})…")

        def body(ctx):
            return run_distances(req, progress=ctx.progress, cancel=ctx.cancel)

        return self.runner.submit(body)

    def start_mean(self) -> int:
        req = self.model.mean_request()
        self._say(f"computing the mean of {len(req.curves)} shapes…")
        self.mean_caption.setText(f"mean: computing the Karcher mean of {len(req.curves)} "
                                  "shapes…")

        def body(ctx, r=req):
            return run_mean(r, progress=lambda e, f: ctx.progress(_MeanStep(e, f)),
                            cancel=ctx.cancel)

        return self.runner.submit(body)

    def cancel(self) -> None:
        self.runner.cancel()

    def shutdown(self, timeout_s: float = 1.0) -> bool:
        """Window close: stop playing and the running job."""
        self.set_playing(False)
        return self.runner.shutdown(timeout_s)

    @property
    def busy(self) -> bool:
        return not self.runner.idle

    # -- job results -------------------------------------------------------------------
    def _on_progress(self, _rid: int, batch) -> None:
        pairs = [item for item in batch if isinstance(item, PairDistance)]
        if pairs:
            self.model.add_distances(pairs)
        steps = [item for item in batch if isinstance(item, _MeanStep)]
        if steps:
            s = steps[-1]
            self._say(f"mean: alignment pass {s.evaluations}, mean squared distance / 2 = "
                      f"{s.value:.4g}")

    def _on_result(self, _rid: int, value) -> None:
        if isinstance(value, DistanceOutput):
            self.model.add_distances(value.pairs)
            if self.model.complete and self.model.has_parts:
                self._say(f"{self.model.n_pairs} distances done (shapes of several parts: "
                          "no mean)")
                self.mean_caption.setText("mean: not computed for shapes of several parts "
                                          "(the map and the distances are theirs)")
            elif self.model.complete:
                self._say(f"{self.model.n_pairs} distances done; computing the mean…")
                self.start_mean()
        elif isinstance(value, MeanOutput):
            self.model.set_result(value)
            left_out = (f"; labels not on every shape left out: {', '.join(value.dropped)}"
                        if value.dropped else "")
            self._say(f"mean: {value.mean.message}{left_out}")
            self.sigMeanShown.emit()

    def _on_failed(self, _rid: int, message: str) -> None:
        self._say(f"failed: {message}")
        self.sigError.emit(message)

    def _on_cancelled(self, _rid: int) -> None:
        self._say(f"cancelled: {self.model.n_known} of {self.model.n_pairs} distances known")

    def _on_distances(self, n_known: int) -> None:
        self.progress.setValue(n_known)

    def _say(self, text: str) -> None:
        self.status_text = text
        self.sigStatus.emit(text)

    # -- the pair ---------------------------------------------------------------------
    def pick(self, index: int) -> None:
        """Toggle shape ``index`` (what a click on its thumbnail does)."""
        self.model.toggle(index)

    def _on_selection(self, selection) -> None:
        self.pair_button.setEnabled(len(selection) == 2)
        names = [self.model.shapes[i].name for i in selection]
        if len(names) == 2:
            d = self.model.distances[selection[0], selection[1]]
            dist = f", distance {d:.4f}" if np.isfinite(d) else ""
            self.map_title.setText(f"source {names[0]}, target {names[1]}{dist}")
        elif names:
            self.map_title.setText(f"picked {names[0]}: click a second shape")
        else:
            self.map_title.setText("Map of the collection (classical MDS of elastic "
                                   "distances): click two shapes to compare them")

    def open_pair(self) -> None:
        """Send the two picked shapes to Curves mode (first picked: the source)."""
        try:
            a, b = self.model.selected_pair()
        except InputError as exc:
            self._say(str(exc))
            return
        self.sigOpenPair.emit(a, b)

    # -- depth and clusters -----------------------------------------------------------
    def set_clusters(self, k: int, method: str | None = None) -> None:
        """Colour the map by ``k`` clusters (0: off) — what the Clusters box does."""
        if method is not None:
            self.cluster_method.setCurrentText(method)
        self.cluster_spin.setValue(int(k))

    def _on_clusters_asked(self, *_args) -> None:
        try:
            self.model.set_clusters(self.cluster_spin.value(),
                                    self.cluster_method.currentText())
        except InputError as exc:
            self._say(str(exc))

    def _show_groups(self, _model=None) -> None:
        """The line under the map: clusters (sizes, silhouette) and outliers by name."""
        parts = []
        clusters = self.model.clusters
        if clusters is not None:
            sizes = " + ".join(str(int(n)) for n in clusters.sizes)
            parts.append(f"{clusters.k} clusters ({sizes}), mean silhouette "
                         f"{clusters.mean_silhouette:.2f}")
        elif self.model.n_clusters >= 2 and not self.model.complete:
            parts.append("clusters once the distances are known")
        outliers = self.model.outliers()
        if self.model.depth is not None:
            if outliers:
                names = ", ".join(self.model.shapes[i].name for i in outliers[:3])
                more = f" and {len(outliers) - 3} more" if len(outliers) > 3 else ""
                parts.append(f"outliers (least deep, ringed): {names}{more}")
            else:
                least = self.model.shapes[int(self.model.depth.ranking[0])].name
                parts.append(f"no outliers (least deep: {least})")
        self.groups_label.setText(" · ".join(parts))

    # -- mean and modes ---------------------------------------------------------------
    def _show_mean(self, result: MeanOutput | None) -> None:
        plot = self.mean_plot.getPlotItem()
        for item in self.aligned_items:
            plot.removeItem(item)
        self.aligned_items = []
        self.mode_combo.blockSignals(True)
        self.mode_combo.clear()
        self.mode_combo.blockSignals(False)
        self.slider.blockSignals(True)
        self.slider.setValue(0)
        self.slider.blockSignals(False)
        ready = result is not None
        for w in (self.mode_combo, self.slider, self.play_button):
            w.setEnabled(ready)
        if result is None:
            self.set_playing(False)
            self.mean_item.setData([], [])
            self.landmark_item.setData([], [])
            self._set_landmark_labels((), np.zeros((0, 2)))
            self.mean_caption.setText("mean: computed once the distances are done")
            return
        for curve in result.mean.aligned:  # the members, aligned to the mean, behind it
            pts = curve.nodes()[0] if curve.closed else curve.points
            item = pg.PlotDataItem(pts[:, 0], pts[:, 1], pen=pen(_ALIGNED, 1.0, alpha=0.6))
            plot.addItem(item)
            self.aligned_items.append(item)
        self.mode_combo.blockSignals(True)
        for j, share in enumerate(self.model.explained()):
            self.mode_combo.addItem(f"{j + 1} ({100 * share:.0f}%)")
        self.mode_combo.blockSignals(False)
        plot.getViewBox().autoRange(padding=0.1)

    def _show_view(self, view: ShapeView) -> None:
        c = view.curve
        pts = c.nodes()[0] if c.closed else c.points
        self.mean_item.setData(pts[:, 0], pts[:, 1])
        lm = view.landmarks
        self.landmark_item.setData(pos=lm[:, :2] if len(lm) else np.zeros((0, 2)))
        self._set_landmark_labels(view.labels, lm)
        self.mean_caption.setText(view.caption)

    def _set_landmark_labels(self, labels, points) -> None:
        plot = self.mean_plot.getPlotItem()
        for item in self.landmark_labels:
            plot.removeItem(item)
        self.landmark_labels = []
        for name, p in zip(labels, points, strict=True):
            item = pg.TextItem(name, color="k", anchor=(0.0, 1.0))
            item.setPos(float(p[0]), float(p[1]))
            plot.addItem(item)
            self.landmark_labels.append(item)

    def shown_points(self) -> np.ndarray:
        """The displayed mean (or mode) shape's points, ``(N, 2)`` (tests, screenshots)."""
        x, y = self.mean_item.getData()
        return np.c_[x, y] if x is not None else np.zeros((0, 2))

    def sigma(self) -> float:
        return MODE_SIGMA * self.slider.value() / SLIDER_STEPS

    def _on_slider(self, _value: int) -> None:
        if self.model.result is not None:
            self.model.set_sigma(self.sigma())

    def _on_mode_chosen(self, index: int) -> None:
        if self.model.result is not None and index >= 0:
            self.model.set_mode(index)

    def set_playing(self, on: bool) -> None:
        """Sweep the slider back and forth along the current mode."""
        on = bool(on) and self.model.result is not None
        if self.play_button.isChecked() != on:
            self.play_button.blockSignals(True)
            self.play_button.setChecked(on)
            self.play_button.blockSignals(False)
        self.play_button.setText("Pause" if on else "Play")
        if on:
            self._play_t0 = time.perf_counter()
            self._play_timer.start()
        else:
            self._play_timer.stop()

    def toggle_play(self) -> None:
        self.set_playing(not self._play_timer.isActive())

    def _advance(self) -> None:
        phase = 2 * math.pi * (time.perf_counter() - self._play_t0) / PLAY_PERIOD_S
        self.slider.setValue(round(SLIDER_STEPS * math.sin(phase)))
