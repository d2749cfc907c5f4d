"""The morph view: the geodesic with a time slider, playback, strobe and colouring.

Parametrization colouring bins the segments by colour
(:func:`morph_app.model.palette.color_bins`) and draws every bin with one
:class:`~morph_app.gui.common.segments_item.ColourSegments` item: a bin's segments of every shape
shown (one frame, or the k strobe shapes side by side like the paper's Figs. 3–4 rows) are
one group in its pen.
Landmarks are carried along: each frame shows the point at the landmark's source
parameter.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QElapsedTimer, Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDoubleSpinBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from ...model import palette
from ...model.curves.anchor import ANCHOR_WORDS, Anchor, anchor_frames
from ...model.curves.document import Document
from ...model.curves.frame_overlays import stretch_bins
from ...model.curves.solve import SolveOutput
from ...model.curves.timing_state import Loop, PlaybackClock
from ..common.label_layer import LabelLayer, LabelledPlot, ViewToScene
from ..common.option_bar import OptionBar
from ..common.scatter_points import set_points
from ..common.segments_item import ColourSegments
from ..common.style import make_plot, pen, qcolor
from ..common.time_slider import JumpSlider

__all__ = ["MorphView", "frame_at", "segment_pairs", "strobe_offsets", "landmark_points"]

N_BINS = 24
_SLIDER_STEPS = 1000
LINEAR_COLOR = (0.45, 0.45, 0.45, 1.0)
BASELINE_COLOR = (0.55, 0.15, 0.65, 1.0)
_MARKER_SIZE = 9  # landmark dots, pixels


def frame_at(frames: np.ndarray, t: float) -> np.ndarray:
    """The shape at time ``t`` in [0, 1], linear between stored frames. (n, d) array."""
    k = len(frames)
    x = min(max(float(t), 0.0), 1.0) * (k - 1)
    i = min(int(np.floor(x)), k - 2) if k > 1 else 0
    if k == 1:
        return frames[0]
    u = x - i
    return (1.0 - u) * frames[i] + u * frames[i + 1]


def segment_pairs(points: np.ndarray, segments: np.ndarray, closed: bool) -> np.ndarray:
    """Endpoints of the given segments, interleaved for ``connect="pairs"``: (2m, d)."""
    n = len(points)
    j = np.asarray(segments, dtype=int)
    nxt = (j + 1) % n if closed else np.minimum(j + 1, n - 1)
    out = np.empty((2 * len(j), points.shape[1]))
    out[0::2] = points[j]
    out[1::2] = points[nxt]
    return out


def strobe_offsets(frames: np.ndarray, k: int, aspect: float = 16 / 9) -> np.ndarray:
    """Offsets that lay ``k`` shapes out in reading order, without overlap: (k, 2).

    The number of columns is the one that shows the shapes largest in a view of the given
    width/height ``aspect`` (a wide view gets one row, like the paper's figures).
    """
    w = float(np.max(frames[..., 0].max(axis=1) - frames[..., 0].min(axis=1)))
    h = float(np.max(frames[..., 1].max(axis=1) - frames[..., 1].min(axis=1)))
    sw, sh = 1.15 * max(w, 1e-9), 1.15 * max(h, 1e-9)
    best_cols, best_scale = 1, -1.0
    for cols in range(1, k + 1):
        rows = -(-k // cols)
        scale = min(aspect / (cols * sw), 1.0 / (rows * sh))
        if scale > best_scale * (1 + 1e-9):
            best_cols, best_scale = cols, scale
    idx = np.arange(k)
    off = np.zeros((k, 2))
    off[:, 0] = sw * (idx % best_cols)
    off[:, 1] = -sh * (idx // best_cols)
    return off


def landmark_points(shape: np.ndarray, params: np.ndarray, s0s, closed: bool) -> np.ndarray:
    """Points of ``shape`` (sampled at source ``params``) at landmark parameters ``s0s``."""
    s0s = np.asarray(list(s0s), dtype=float)
    if len(s0s) == 0:
        return np.zeros((0, shape.shape[1]))
    p, pts = np.asarray(params, dtype=float), shape
    if closed:
        p = np.append(p, p[0] + 1.0)
        pts = np.vstack([pts, pts[:1]])
        s0s = np.mod(s0s - p[0], 1.0) + p[0]
    return np.stack([np.interp(s0s, p, pts[:, k]) for k in range(pts.shape[1])], axis=1)


class MorphView(LabelledPlot, QWidget):
    """Shows the document's last :class:`SolveOutput` as an animated morph.

    Signals
    -------
    sigTime(float) : the shown time changed.
    sigRedrawn() : the shapes were drawn again (overlays redraw with them).
    """

    sigTime = Signal(float)
    sigRedrawn = Signal()

    def __init__(self, doc: Document, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.output: SolveOutput | None = None
        self.t = 0.0
        self._bins: list[tuple[np.ndarray, np.ndarray]] = []
        # "parameter" or "stretch" (|φ′|, gui/curves/stretch.py offers the choice)
        self.colouring = "parameter"
        # playback's clock: easing and holds of the document's timing
        self.playback = PlaybackClock(doc.timing)
        self._played_t = 0.0
        # the frames as shown: the output's geodesic placed by the anchor option
        self.frames: np.ndarray | None = None
        self._baseline_frames: np.ndarray | None = None
        self._busy = False
        self._preparing: str | None = None  # what an empty view says while solvers start

        self.plot = make_plot()
        self.plot.getPlotItem().setTitle("Morph")
        self.plot.setToolTip("The geodesic between the curves; colours follow the "
                             "parametrization, so equal colours are matched points")
        item = self.plot.getPlotItem()
        self._src_overlay = pg.PlotCurveItem(pen=pen(palette.SOURCE_COLOR, 1.5, alpha=0.25))
        self._tgt_overlay = pg.PlotCurveItem(pen=pen(palette.TARGET_COLOR, 1.5, alpha=0.25))
        self._linear = pg.PlotCurveItem(pen=pen(LINEAR_COLOR, 1.5, dash=True), connect="pairs")
        self._baseline = pg.PlotCurveItem(pen=pen(BASELINE_COLOR, 1.5, dash=True),
                                          connect="pairs")
        self._plain = pg.PlotCurveItem(pen=pen((0.1, 0.1, 0.1, 1.0), 2.5), connect="pairs")
        self._landmarks = pg.ScatterPlotItem(size=_MARKER_SIZE, pen=pg.mkPen("k", width=1.2),
                                             brush=pg.mkBrush(255, 255, 255), pxMode=True)
        for it in (self._src_overlay, self._tgt_overlay, self._linear, self._baseline,
                   self._plain):
            item.addItem(it)
        # every colour bin in one item: one update, one bounding box and one paint per result
        self.segments = ColourSegments()
        item.addItem(self.segments)
        self._bin_pens: list = []  # each bin's pen, remade only when its colour changes
        self._bin_colours: list[tuple] = []
        self._bins_key: tuple | None = None
        self._brush_key: tuple | None = None
        self._brush_list: list = []
        # one brush object per colour, kept: pyqtgraph renders a symbol per brush object,
        # so new brushes for unchanged colours re-rendered a thousand symbols (0.4 s) when
        # a pair was added, deleted or its source marker moved
        self._brush_of: dict[tuple, object] = {}
        self._brush_by_s0: tuple[bool, dict[float, object]] = (False, {})  # closed, brushes
        self._bins_value: list = []
        self._label_layer = LabelLayer(item.getViewBox())  # every pair's label, one item
        self._label_pts = np.zeros((0, 2))
        self._marker_pts = np.zeros((0, 2))
        item.getViewBox().sigTransformChanged.connect(self._layout_labels)
        self._empty = pg.TextItem("Draw or load two curves, then Solve", color=(90, 90, 90),
                                  anchor=(0.5, 0.5))
        item.addItem(self._empty)

        self.slider = JumpSlider(Qt.Orientation.Horizontal)
        self.slider.setRange(0, _SLIDER_STEPS)
        self.slider.setPageStep(_SLIDER_STEPS // 10)  # Page Up/Down: t ± 0.1
        self.slider.setToolTip("Time along the morph: 0 = source, 1 = target; click to "
                               "jump there, Page Up/Down steps by 0.1")
        self.play_btn = QPushButton("Play")
        self.play_btn.setCheckable(True)
        self.play_btn.setToolTip("Play / pause (Space)")
        self.loop = QComboBox()
        self.loop.addItems(["Once", "Loop", "Ping-pong"])
        self.loop.setCurrentIndex(2)
        self.loop.setToolTip("What playback does at the end")
        self.speed = QDoubleSpinBox()
        self.speed.setRange(0.05, 10.0)
        self.speed.setValue(1.0)
        self.speed.setSingleStep(0.25)
        self.speed.setSuffix("×")
        self.speed.setToolTip("Playback speed (1× = 2 s from source to target)")
        self.strobe = QCheckBox("Strobe")
        self.strobe.setToolTip("Show k intermediate shapes side by side (the paper's rows)")
        self.strobe_k = QSpinBox()
        self.strobe_k.setRange(2, 15)
        self.strobe_k.setValue(6)
        self.colour = QCheckBox("Colours")
        self.colour.setChecked(True)
        self.colour.setToolTip("Colour along the curve by parameter, carried along the morph")
        self.overlays = QCheckBox("Overlays")
        self.overlays.setChecked(True)
        self.overlays.setToolTip("Faint source and target behind the morph")
        self.show_linear = QCheckBox("Linear blend")
        self.show_linear.setToolTip("Compare: naive point-to-point linear blend (grey dashes)")
        self.show_baseline = QCheckBox("No landmarks")
        self.show_baseline.setToolTip("Compare: the morph without landmarks, λ = 0 "
                                      "(purple dashes)")
        self.anchor = QComboBox()
        for a in Anchor:
            self.anchor.addItem(ANCHOR_WORDS[a], a.value)
        self.anchor.setToolTip(
            "Where the in-between shapes sit (their shapes do not change). Centroid: the "
            "geodesic as computed, the centre moves on a straight line and open ends may "
            "drift. First point: each in-between is shifted so its first point moves on a "
            "straight line. Both ends (open curves): each is rotated, scaled and shifted so "
            "both end points move on straight lines. Also used by File ▸ Export")
        self.time_label = QLabel("t = 0.00")

        row1 = QHBoxLayout()
        row1.addWidget(self.play_btn)
        row1.addWidget(self.slider, 1)
        row1.addWidget(self.time_label)
        row2 = OptionBar("Morph options", self)  # folds into "»" when the view is narrow
        self.options_bar = row2
        for w in (self.loop, self.speed, self.strobe, self.strobe_k, self.colour, self.overlays,
                  self.show_linear, self.show_baseline):
            row2.add_widget(w)
        row2.add_widget(self.anchor, "Anchor:")
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.plot, 1)
        lay.addLayout(row1)
        lay.addWidget(row2)
        self._layout = lay

        self.timer = QTimer(self)
        self.timer.setInterval(30)
        self.timer.timeout.connect(self._tick)
        self._clock = QElapsedTimer()
        self.slider.valueChanged.connect(lambda v: self.set_time(v / _SLIDER_STEPS, False))
        self.play_btn.toggled.connect(self.set_playing)
        for w in (self.strobe, self.colour, self.overlays, self.show_linear, self.show_baseline):
            w.toggled.connect(lambda _=False: self.redraw(fit=True))
        self.strobe_k.valueChanged.connect(lambda _: self.redraw(fit=True))
        self.anchor.currentIndexChanged.connect(lambda _: self._place_frames(fit=True))
        doc.events.output.connect(self._on_output)
        doc.events.timing.connect(self.playback.set_timing)
        doc.events.landmarks.connect(self._on_landmarks)
        doc.events.changed.connect(lambda _names: self._update_empty())
        self._s0s: tuple = ()
        self._shapes: list[np.ndarray] = []  # the shapes drawn (the markers sit on them)
        self._names: list[str] = []  # the labels' texts by pair index

    def add_strip(self, widget: QWidget) -> None:
        """Put ``widget`` (the start-point strip) between the morph and its controls."""
        self._layout.insertWidget(1, widget)

    # -- playback -------------------------------------------------------------------------
    def set_playing(self, on: bool) -> None:
        if self.play_btn.isChecked() != on:
            self.play_btn.setChecked(on)
            return
        self.play_btn.setText("Pause" if on else "Play")
        if on:
            self.playback.seek(self.t)
            if self.playback.at_end() and self.loop.currentIndex() == 0:
                self.playback.seek(0.0)
                self.set_time(0.0)
            self._played_t = self.t
            self._clock.start()
            self.timer.start()
        else:
            self.timer.stop()

    def toggle_play(self) -> None:
        self.set_playing(not self.play_btn.isChecked())

    def _tick(self) -> None:
        dt = self._clock.restart() / 1000.0
        if self.t != self._played_t:  # the slider moved meanwhile: play on from there
            self.playback.seek(self.t)
        step = self.playback.advance(dt * self.speed.value(), Loop(self.loop.currentIndex()))
        self.set_time(step.t)
        self._played_t = self.t
        if step.stopped:
            self.set_playing(False)

    def set_time(self, t: float, move_slider: bool = True) -> None:
        self.t = min(max(float(t), 0.0), 1.0)
        if move_slider:
            self.slider.blockSignals(True)
            self.slider.setValue(round(self.t * _SLIDER_STEPS))
            self.slider.blockSignals(False)
        self.time_label.setText(f"t = {self.t:.2f}")
        self.redraw()
        self.sigTime.emit(self.t)

    # -- drawing --------------------------------------------------------------------------
    @property
    def anchor_mode(self) -> Anchor:
        return Anchor(self.anchor.currentData())

    def set_busy(self, busy: bool) -> None:
        """A solve started or ended: an empty view says "solving…" meanwhile."""
        self._busy = bool(busy)
        self._update_empty()

    def set_preparing(self, text: str | None) -> None:
        """While the solvers start, an empty view with something to solve says ``text``
        (what the Solver panel and the status bar say); None: they are ready."""
        self._preparing = text
        self._update_empty()

    def _update_empty(self) -> None:
        if self.output is not None:
            self._empty.setVisible(False)
            return
        solvable = self.doc.problem() is None
        if solvable and self._preparing is not None and not self._busy:
            self._empty.setText(self._preparing)
        else:
            self._empty.setText("solving…" if solvable and (self._busy or self.doc.auto_solve)
                                else "Draw or load two curves, then Solve")
        (x0, x1), (y0, y1) = self.plot.getPlotItem().getViewBox().viewRange()
        self._empty.setPos((x0 + x1) / 2, (y0 + y1) / 2)  # in the middle of what is shown
        self._empty.setVisible(True)

    def _place_frames(self, fit: bool = False) -> None:
        out = self.output
        if out is None:
            self.frames = self._baseline_frames = None
        else:
            closed = out.request.source.closed
            self.frames = anchor_frames(out.frames, self.anchor_mode, closed)
            self._baseline_frames = (None if out.baseline_frames is None else
                                     anchor_frames(out.baseline_frames, self.anchor_mode,
                                                   closed))
        self.redraw(fit=fit)

    def _on_output(self, output: SolveOutput | None) -> None:
        old = self.output
        self.output = output
        if output is not None:
            self._bins = self._cached_bins(output)
            keys = [tuple(np.round(np.asarray(col, dtype=float), 6)) for col, _ in self._bins]
            if keys != self._bin_colours:
                self._bin_pens = [pen(col, 2.5) for col, _segs in self._bins]
                self._bin_colours = keys
        # refit for other curves (a new example) or when part of the path is out of view;
        # a drag's re-solves of the same curves keep the view steady
        new_curves = (old is None or output is None
                      or old.request.source is not output.request.source
                      or old.request.target is not output.request.target)
        self._place_frames(fit=False)
        if output is not None and (new_curves or not self._path_in_view()):
            self.fit_view()

    def _on_landmarks(self, pairs) -> None:
        # dragging a target marker leaves every s0 alone: nothing on the morph moves
        s0s = tuple(p.s0 for p in pairs)
        if s0s != self._s0s:
            # the shapes stay as they are until the result: only the markers and labels
            # change (what :meth:`redraw` would draw, without redrawing the rest)
            self._draw_landmarks()

    def shown_times(self) -> np.ndarray:
        if self.strobe.isChecked():
            return np.linspace(0.0, 1.0, self.strobe_k.value())
        return np.array([self.t])

    def redraw(self, fit: bool = False) -> None:
        out = self.output
        self._update_empty()
        if out is None or self.frames is None:
            for it in (self._src_overlay, self._tgt_overlay, self._linear, self._baseline,
                       self._plain):
                it.setData([], [])
            self.segments.clear()
            self._shapes = []
            self._draw_landmarks()
            self.sigRedrawn.emit()
            return
        closed = out.request.source.closed
        times = self.shown_times()
        offsets = self._offsets(out, len(times))
        shapes = [frame_at(self.frames, t) + off for t, off in zip(times, offsets, strict=True)]
        n = len(out.frame_params)
        all_segs = np.arange(n if closed else n - 1)

        colour = self.colour.isChecked()
        if colour:
            self.segments.set_groups(
                [np.vstack([segment_pairs(s, segs, closed) for s in shapes])
                 for _col, segs in self._bins], self._bin_pens)
        else:
            self.segments.clear()
        if colour:
            self._plain.setData([], [])
        else:
            pp = np.vstack([segment_pairs(s, all_segs, closed) for s in shapes])
            self._plain.setData(pp[:, 0], pp[:, 1], connect="pairs")

        for item, frames, box in ((self._linear, out.linear_frames, self.show_linear),
                                  (self._baseline, self._baseline_frames,
                                   self.show_baseline)):
            if box.isChecked() and frames is not None:
                cmp = [frame_at(frames, t) + off for t, off in zip(times, offsets, strict=True)]
                pp = np.vstack([segment_pairs(s, all_segs, closed) for s in cmp])
                item.setData(pp[:, 0], pp[:, 1], connect="pairs")
            elif item.xData is None or len(item.xData):  # empty already: no update
                item.setData([], [])

        if self.overlays.isChecked():
            for item, frame, off in ((self._src_overlay, self.frames[0], offsets[0]),
                                     (self._tgt_overlay, self.frames[-1], offsets[-1])):
                f = np.vstack([frame, frame[:1]]) if closed else frame
                item.setData(f[:, 0] + off[0], f[:, 1] + off[1])
        else:
            self._src_overlay.setData([], [])
            self._tgt_overlay.setData([], [])

        self._shapes = shapes
        self._draw_landmarks()
        if fit:
            self.fit_view()
        self.sigRedrawn.emit()

    def _draw_landmarks(self) -> None:
        """The markers of every pair on each shape drawn (``_shapes``, kept by
        :meth:`redraw`), and their labels on the first one."""
        out = self.output
        s0s = tuple(p.s0 for p in self.doc.landmarks)
        self._s0s = s0s
        shown = out is not None and self.frames is not None
        shapes = self._shapes if shown else []
        if s0s and shapes:
            assert out is not None
            closed = out.request.source.closed
            pts = np.vstack([landmark_points(s, out.frame_params, s0s, closed)
                             for s in shapes])
            set_points(self._landmarks, pts, brush=self._brushes(s0s, closed, len(shapes)))
            self._marker_pts = pts
            self._set_labels(pts[:len(s0s)])  # labels on the first shape shown
        else:
            set_points(self._landmarks, np.zeros((0, 2)))
            self._marker_pts = np.zeros((0, 2))
            self._set_labels(np.zeros((0, 2)))
        if shown and self._landmarks.scene() is None:
            self.plot.getPlotItem().addItem(self._landmarks)

    def _brushes(self, s0s: tuple, closed: bool, copies: int) -> list:
        # the markers' colours follow s0 alone: a drag of their partners keeps the brushes,
        # and a pair added or deleted keeps the others' (each s0's brush is kept)
        key = (s0s, closed)
        if self._brush_key != key:
            by_s0 = self._brush_by_s0
            if by_s0[0] != closed or len(self._brush_of) > 8 * max(len(s0s), 256):
                # colours of long-gone pairs, or of the other closedness
                self._brush_of.clear()
                by_s0 = self._brush_by_s0 = (closed, {})
            known = by_s0[1]
            new = sorted(set(s0s).difference(known))
            if new:
                cols = palette.parameter_colors(new, closed)
                for s0, c in zip(new, np.asarray(cols, dtype=float).tolist(), strict=True):
                    colour = tuple(c)  # not `key`: that one is the cache's, kept below
                    brush = self._brush_of.get(colour)
                    if brush is None:
                        brush = self._brush_of[colour] = pg.mkBrush(qcolor(c))
                    known[s0] = brush
            self._brush_key, self._brush_list = key, [known[s0] for s0 in s0s]
        return self._brush_list * copies

    def _cached_bins(self, output: SolveOutput) -> list[tuple[np.ndarray, np.ndarray]]:
        # parameter colours depend on the grid alone: a drag's results share them
        if self.colouring != "parameter":
            return self.colour_bins(output)
        key = (output.request.source.closed, output.frame_params.tobytes())
        if self._bins_key != key:
            self._bins_key, self._bins_value = key, self.colour_bins(output)
        return self._bins_value

    def colour_bins(self, output: SolveOutput) -> list[tuple[np.ndarray, np.ndarray]]:
        """Segments grouped by colour: by parameter, or by stretch |φ′| (``colouring``)."""
        closed = output.request.source.closed
        if self.colouring == "stretch":
            return stretch_bins(output.result.warp, output.frame_params, closed)
        return palette.color_bins(output.frame_params, N_BINS, closed=closed)

    def set_colouring(self, mode: str) -> None:
        """Colour by ``"parameter"`` or by ``"stretch"`` (|φ′| on a scale centred on 1)."""
        if mode not in ("parameter", "stretch"):
            raise ValueError(f"colouring is 'parameter' or 'stretch', not {mode!r}")
        self.colouring = mode
        if self.output is not None:
            self._on_output(self.output)

    def _set_labels(self, pts: np.ndarray) -> None:
        self._label_pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        self._layout_labels()

    def _layout_labels(self, *_args) -> None:
        """Labels where they cover no marker (of any shape shown) and no other label."""
        pts = self._label_pts
        if not len(pts):
            self._label_layer.set_labels([], np.zeros((0, 2)))
            return
        to_px = ViewToScene(self.plot.getPlotItem().getViewBox())
        if not to_px.invertible:
            return  # no size yet
        px = to_px(pts)
        others = to_px(self._marker_pts[len(pts):]) if len(self._marker_pts) > len(pts) \
            else None
        if not np.all(np.isfinite(px)):
            return  # no size yet
        names = self._names  # palette.label_for(i), kept between layouts
        if len(names) < len(pts):
            names.extend(palette.label_for(i) for i in range(len(names), len(pts)))
        texts = names[:len(pts)]
        self._label_layer.place(texts, px, _MARKER_SIZE / 2, other_markers=others)


    def _offsets(self, out: SolveOutput, k: int) -> np.ndarray:
        if k <= 1:
            return np.zeros((1, 2))
        vb = self.plot.getPlotItem().getViewBox()
        r = vb.boundingRect()
        aspect = r.width() / r.height() if r.height() > 10 else 16 / 9
        assert self.frames is not None  # set with the output
        return strobe_offsets(self.frames, k, aspect)

    def path_bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(lo, hi)`` of every shape the view can show: all frames of the path at every
        time (and the comparisons when shown), at the strobe offsets. None if no result."""
        out = self.output
        if out is None or self.frames is None:
            return None
        times = self.shown_times()
        offsets = self._offsets(out, len(times))
        sets = [self.frames]
        if self.show_linear.isChecked():
            sets.append(out.linear_frames)
        if self.show_baseline.isChecked() and self._baseline_frames is not None:
            sets.append(self._baseline_frames)
        lo0 = np.min([f[..., :2].min(axis=(0, 1)) for f in sets], axis=0)
        hi0 = np.max([f[..., :2].max(axis=(0, 1)) for f in sets], axis=0)
        return lo0 + offsets.min(axis=0), hi0 + offsets.max(axis=0)

    def _path_in_view(self) -> bool:
        b = self.path_bounds()
        if b is None:
            return True
        (x0, x1), (y0, y1) = self.plot.getPlotItem().getViewBox().viewRange()
        lo, hi = b
        return bool(lo[0] >= x0 and hi[0] <= x1 and lo[1] >= y0 and hi[1] <= y1)

    def fit_view(self) -> None:
        """Show the whole path: every in-between of it fits, not only the keys."""
        b = self.path_bounds()
        if b is None:
            return
        lo, hi = b
        pad = 0.06 * max(float(np.max(hi - lo)), 1e-9)
        self.plot.getPlotItem().getViewBox().setRange(
            xRange=(lo[0] - pad, hi[0] + pad), yRange=(lo[1] - pad, hi[1] + pad), padding=0)

    def current_shapes(self) -> list[np.ndarray]:
        """The shapes drawn now (for tests and export): list of (n, d) arrays."""
        out = self.output
        if out is None:
            return []
        times = self.shown_times()
        offsets = self._offsets(out, len(times))
        assert self.frames is not None  # set with the output
        return [frame_at(self.frames, t) + off for t, off in zip(times, offsets, strict=True)]
