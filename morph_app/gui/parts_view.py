"""The pairing of two shapes of several parts: see it, scrub the morph, re-pair by dragging.

:class:`PartsView` shows the source shape on the left, the morph at the slider's time in
the middle and the target on the right. Every pair has one colour in all three; a part
that vanishes or appears is drawn dashed (and its pair's entry in the list below says so).
Dragging a source part onto a target part pins that pairing (dropping it on empty space
pins it to vanish); the shapes are matched again with the pins, off the GUI thread, and the
view redraws when the result is in. The landmark count per part is listed with each pair.
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import (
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
from ..core.parts import ShapeMatch, match_shapes
from ..io.shape_frames import PART_COLORS, SHAPE_FORMATS, export_shapes
from .heap import collect_on_ui_thread
from .style import make_plot, pen

__all__ = ["PartsView", "PairingViewBox", "open_parts_window"]

_POLL_MS = 25
_GAP = 0.35       # space between the three panels, a fraction of the widest shape
_PICK = 0.06      # how near (a fraction of the view's width) a press must be to a part


class PairingViewBox(pg.ViewBox):
    """A ViewBox whose left-button drag from a source part re-pairs it (else it pans)."""

    def __init__(self, owner: PartsView):
        super().__init__()
        self._owner = owner
        self._dragged: int | None = None

    def mouseDragEvent(self, ev, axis=None):  # pyqtgraph's name
        if ev.button() != Qt.MouseButton.LeftButton:
            return super().mouseDragEvent(ev, axis)
        if ev.isStart():
            start = self.mapSceneToView(ev.buttonDownScenePos())
            self._dragged = self._owner.source_part_at((start.x(), start.y()))
        if self._dragged is None:
            return super().mouseDragEvent(ev, axis)
        ev.accept()
        if ev.isFinish():
            end = self.mapSceneToView(ev.scenePos())
            source, self._dragged = self._dragged, None
            self._owner.drop_on(source, (end.x(), end.y()))


class PartsView(QWidget):
    """Two shapes of several parts, their pairing and the morph between them.

    Parameters
    ----------
    source_parts, target_parts : list of Curve
    landmarks : (L, 2, 2) array_like, optional
        Part landmarks ``((i, s0), (j, s1))`` (:func:`~morph_app.core.parts.match_shapes`).
    settings : dict
        Solver keywords for every pair (``n_samples``, ``lam`` ...).

    Signals
    -------
    solved(ShapeMatch)
        A (re)pairing is in and drawn.
    failed(str)
        The solve raised; the message says why (the previous pairing stays).
    """

    solved = Signal(object)
    failed = Signal(str)

    def __init__(self, source_parts, target_parts, landmarks=None, parent=None, **settings):
        super().__init__(parent)
        collect_on_ui_thread()  # its solves run in a pool thread (see heap.py)
        self.source_parts = list(source_parts)
        self.target_parts = list(target_parts)
        self.landmarks = landmarks
        self.settings = settings
        self.pins: list[tuple] = []
        self.result: ShapeMatch | None = None
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="parts")
        self._future: Future | None = None
        self._poll = QTimer(self)
        self._poll.setInterval(_POLL_MS)
        self._poll.timeout.connect(self._collect)
        self.view_box = PairingViewBox(self)
        self.plot = make_plot(view_box=self.view_box)
        self.plot.setToolTip("drag a source part (left) onto a target part (right) to pair "
                             "them; onto empty space to let it vanish")
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setRange(0, 100)
        self.slider.setValue(50)
        self.slider.valueChanged.connect(lambda _v: self._draw_morph())
        self.status = QLabel("pairing the parts …")
        self.status.setWordWrap(True)
        self.export_button = QPushButton("Export…")
        self.export_button.setToolTip("write the morph with every part, holes as holes: "
                                      "GIF, MP4, or PNG / SVG frames (a folder)")
        self.export_button.clicked.connect(self._ask_export)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.plot, 1)
        row = QHBoxLayout()
        row.addWidget(self.slider, 1)
        row.addWidget(self.export_button)
        lay.addLayout(row)
        lay.addWidget(self.status)
        self._offsets = self._panel_offsets()
        self._morph_items: list = []
        self._part_items: list = []
        self.solve()

    # -- solving ---------------------------------------------------------------------------
    def solve(self) -> None:
        """Pair and match the parts (with the pins) on the worker thread."""
        if self._future is not None and not self._future.done():
            self._future.cancel()
        self._future = self._pool.submit(match_shapes, self.source_parts, self.target_parts,
                                         self.landmarks, pin=list(self.pins), **self.settings)
        self.status.setText("pairing the parts …")
        self._poll.start()

    def busy(self) -> bool:
        return self._future is not None and not self._future.done()

    def _collect(self) -> None:
        if self._future is None or not self._future.done():
            return
        self._poll.stop()
        future, self._future = self._future, None
        if future.cancelled():
            return
        try:
            result = future.result()
        except Exception as exc:  # shown to the user, the pairing stays
            self.status.setText(f"could not pair: {exc}")
            self.failed.emit(str(exc))
            return
        self.result = result
        self._draw()
        self.solved.emit(result)

    def pin(self, source: int | None, target: int | None) -> None:
        """Pin ``source`` to ``target`` (None: vanish / appear), dropping pins it overrides,
        and solve again."""
        self.pins = [p for p in self.pins
                     if not ((source is not None and p[0] == source)
                             or (target is not None and p[1] == target))]
        self.pins.append((source, target))
        self.solve()

    # -- picking -------------------------------------------------------------------------
    def _panel_offsets(self) -> np.ndarray:
        """x offsets of the source, morph and target panels (the shapes side by side)."""
        src = np.vstack([c.points for c in self.source_parts])
        tgt = np.vstack([c.points for c in self.target_parts])
        width = max(np.ptp(src[:, 0]), np.ptp(tgt[:, 0]), 1e-12)
        step = (1.0 + _GAP) * width
        # each shape's left edge at its panel's start
        return np.array([-src[:, 0].min(), step - src[:, 0].min(),
                         2 * step - tgt[:, 0].min()])

    def _nearest(self, parts, offset: float, point) -> int | None:
        """The part whose line passes nearest ``point`` (within reach), else the smallest
        closed part around it, else None."""
        p = np.asarray(point, dtype=float) - [offset, 0.0]
        dist = [np.min(np.linalg.norm(c.points - p, axis=1)) for c in parts]
        reach = _PICK * (self._offsets[1] - self._offsets[0] + 1e-12)
        best = int(np.argmin(dist))
        if dist[best] <= reach:
            return best
        around = [k for k, c in enumerate(parts) if c.closed and _inside(c.points, p)]
        return min(around, key=lambda k: parts[k].length()) if around else None

    def source_part_at(self, point) -> int | None:
        """The source part drawn nearest ``point`` (view coordinates), or None."""
        return self._nearest(self.source_parts, self._offsets[0], point)

    def target_part_at(self, point) -> int | None:
        """The target part drawn nearest ``point`` (view coordinates), or None."""
        return self._nearest(self.target_parts, self._offsets[2], point)

    def drop_on(self, source: int, point) -> None:
        """A source part dropped at ``point``: pair it with the target part there, or let it
        vanish when there is none."""
        self.pin(source, self.target_part_at(point))

    # -- drawing -------------------------------------------------------------------------
    def pair_color(self, entry: int):
        return PART_COLORS[entry % len(PART_COLORS)]

    def _draw(self) -> None:
        item = self.plot.getPlotItem()
        for it in self._part_items:
            item.removeItem(it)
        self._part_items = []
        res = self.result
        counts = _landmark_counts(self.landmarks)
        words = []
        for entry, (i, j) in enumerate(res.pairs):
            colour = self.pair_color(entry)
            lonely = i is None or j is None
            for part, offset in ((None if i is None else self.source_parts[i], 0),
                                 (None if j is None else self.target_parts[j], 2)):
                if part is None:
                    continue
                pts = part.nodes()[0] + [self._offsets[offset], 0.0]
                line = item.plot(pts[:, 0], pts[:, 1], pen=pen(colour, 2.4, dash=lonely))
                line.setZValue(2)
                self._part_items.append(line)
            n_lm = counts.get((i, j), 0)
            words.append(f"<span style='color:{_hex(colour)}'>■</span> "
                         + (f"{i} vanishes" if j is None else f"{j} appears" if i is None
                            else f"{i} → {j}")
                         + (f" ({n_lm} landmark{'s' if n_lm != 1 else ''})" if n_lm else "")
                         + (" (pinned)" if (i, j) in self.pins else ""))
        self.status.setText("pairs: " + ", ".join(words))
        self._draw_morph()

    def _draw_morph(self) -> None:
        if self.result is None:
            return
        item = self.plot.getPlotItem()
        for it in self._morph_items:
            item.removeItem(it)
        self._morph_items = []
        t = self.slider.value() / 100.0
        frame = self.result.path_at([t])[0]
        # the middle panel: the source's place there at t = 0, the target's at t = 1
        step = self._offsets[1] - self._offsets[0]
        shift = (1.0 - t) * self._offsets[1] + t * (self._offsets[2] - step)
        for entry, points in enumerate(frame):
            pair = self.result.pairs[entry]
            part = (self.source_parts[pair[0]] if pair[0] is not None
                    else self.target_parts[pair[1]])
            pts = points + [shift, 0.0]
            if part.closed:
                pts = np.vstack([pts, pts[:1]])
            line = item.plot(pts[:, 0], pts[:, 1], pen=pen(self.pair_color(entry), 2.0))
            self._morph_items.append(line)

    def export(self, out, n_frames: int = 40, fps: float = 25.0, size=(640, 480),
               overwrite: bool = False) -> list:
        """Write the morph with every part: a ``.gif`` or ``.mp4`` file by the name's ending;
        a name ending in ``.svg`` is a folder of SVG frames, any other a folder of PNG
        frames. Returns the files written."""
        if self.result is None:
            raise InputError("the parts are not paired yet")
        suffix = str(out).lower().rsplit(".", 1)[-1] if "." in str(out) else "png"
        fmt = suffix if suffix in SHAPE_FORMATS else "png"
        closed = [(self.source_parts[i] if i is not None else self.target_parts[j]).closed
                  for i, j in self.result.pairs]
        return export_shapes(self.result.path(n_frames), out, fmt=fmt, closed=closed,
                             fps=fps, size=size, overwrite=overwrite)

    def _ask_export(self) -> None:
        name, _ = QFileDialog.getSaveFileName(self, "Export the morph", "morph.gif",
                                              "GIF (*.gif);;MP4 (*.mp4);;PNG frames (*)")
        if not name:
            return
        try:
            written = self.export(name, overwrite=True)  # the dialog asked about replacing
        except InputError as exc:
            QMessageBox.warning(self, "Export", str(exc))
            return
        self.status.setText(f"wrote {len(written)} file(s) to {name}")

    def closeEvent(self, event):  # Qt's name
        self._poll.stop()
        self._pool.shutdown(wait=False, cancel_futures=True)
        super().closeEvent(event)


def open_parts_window(files, **settings) -> PartsView | None:
    """A :class:`PartsView` on two drawings when either file has several parts (``morph-app
    b.svg 8.svg``), else None (the main window opens them as curves, and reports a bad
    file itself)."""
    from ..io.shape_files import load_shape

    if len(files) != 2 or not all(str(f).lower().endswith(".svg") for f in files):
        return None
    try:
        shapes = [load_shape(f) for f in files]
    except InputError:
        return None
    if all(len(s) == 1 for s in shapes):
        return None
    view = PartsView(shapes[0].parts, shapes[1].parts, **settings)
    view.setWindowTitle(f"morph-app — {files[0]} → {files[1]} (parts)")
    view.resize(1100, 560)
    return view


def _inside(polygon: np.ndarray, point: np.ndarray) -> bool:
    """Whether ``point`` lies inside the closed polygon (even-odd crossings of a ray)."""
    a = polygon - point
    b = np.roll(a, -1, axis=0)
    crosses = (a[:, 1] > 0) != (b[:, 1] > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = a[:, 0] + (0 - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return bool(np.count_nonzero(crosses & (x > 0)) % 2)


def _landmark_counts(landmarks) -> dict:
    if landmarks is None:
        return {}
    rows = np.asarray(landmarks, dtype=float).reshape(-1, 4)
    out: dict = {}
    for i, _, j, _ in rows.tolist():
        out[(int(i), int(j))] = out.get((int(i), int(j)), 0) + 1
    return out


def _hex(rgb) -> str:
    return "#" + "".join(f"{int(round(v * 255)):02x}" for v in rgb[:3])
