"""The pairing of two shapes of several parts: see it, scrub the morph, re-pair by dragging.

:class:`PartsView` shows the source shape on the left, the morph at the slider's time in
the middle and the target on the right. Every pair has one colour in all three; a part
that vanishes or appears is drawn dashed (and its pair's entry in the list below says so).
Dragging a source part onto a target part pins that pairing (dropping it on empty space
pins it to vanish); the shapes are matched again with the pins, off the GUI thread, and the
view redraws when the result is in. In Landmark mode (or with Shift) the drag instead joins
the point of the source part under the press to the point of the target part under the
release as a part landmark (it pins the pair). The landmark count per part is listed with
each pair;
"Audit landmarks" audits them per pair of parts
(:func:`~morph_app.core.parts_audit.audit_shape_landmarks`) and lists each pair's cost and
contradicting landmarks beside its count. Re-pairing a part drops the landmarks that tied
it to its old partner (they named the old pair).
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSlider,
    QVBoxLayout,
    QWidget,
)

from ...core.errors import InputError
from ...core.parts import ShapeMatch, match_shapes
from ...core.parts_audit import ShapeAudit, audit_shape_landmarks
from ...io.shape_frames import PART_COLORS, SHAPE_FORMATS, export_shapes
from ..common.heap import collect_on_ui_thread
from ..common.style import make_plot, pen

__all__ = ["PartsView", "PairingViewBox"]

_POLL_MS = 25
_CONTRADICTED = (214 / 255, 39 / 255, 40 / 255, 1.0)  # #d62728: a contradictory landmark
LANDMARK_LAM = 10.0  # λ when part landmarks are given without one (as morph-app match)
_GAP = 0.35       # space between the three panels, a fraction of the widest shape
_PICK = 0.06      # how near (a fraction of the view's width) a press must be to a part


class PairingViewBox(pg.ViewBox):
    """A ViewBox whose left-button drag from a source part re-pairs it (else it pans); in
    landmark mode (or with Shift) the drag joins a point of a source part to a point of a
    target part as a part landmark."""

    def __init__(self, owner: PartsView):
        super().__init__()
        self._owner = owner
        self._dragged: int | None = None
        self._start = None
        self._landmark = False

    def mouseDragEvent(self, ev, axis=None):  # pyqtgraph's name
        if ev.button() != Qt.MouseButton.LeftButton:
            return super().mouseDragEvent(ev, axis)
        if ev.isStart():
            start = self.mapSceneToView(ev.buttonDownScenePos())
            self._start = (start.x(), start.y())
            self._dragged = self._owner.source_part_at(self._start)
            self._landmark = (self._owner.landmark_button.isChecked()
                              or bool(ev.modifiers() & Qt.KeyboardModifier.ShiftModifier))
        if self._dragged is None:
            return super().mouseDragEvent(ev, axis)
        ev.accept()
        if ev.isFinish():
            end = self.mapSceneToView(ev.scenePos())
            source, self._dragged = self._dragged, None
            if self._landmark:
                self._owner.add_landmark_between(self._start, (end.x(), end.y()))
            else:
                self._owner.drop_on(source, (end.x(), end.y()))


class PartsView(QWidget):
    """Two shapes of several parts, their pairing and the morph between them.

    Parameters
    ----------
    source_parts, target_parts : list of Curve
    landmarks : (L, 2, 2) array_like, optional
        Part landmarks ``((i, s0), (j, s1))`` (:func:`~morph_app.core.parts.match_shapes`).
    source_holes, target_holes : list of bool, optional
        Which parts are holes (kept for saving; default: none).
    source_elements, target_elements : list of int, optional
        The drawn element each part came from (kept for saving; default: all 0).
    pins : list of (int or None, int or None), optional
        Pairings fixed from the start (a saved project's).
    settings : dict
        Solver keywords for every pair (``n_samples``, ``lam`` ...); with part landmarks
        and no ``lam``, ``lam`` is ``LANDMARK_LAM`` (10, as on the command line).

    Signals
    -------
    solved(ShapeMatch)
        A (re)pairing is in and drawn.
    audited(ShapeAudit)
        The per-part landmark audit is in and listed.
    failed(str)
        The solve raised; the message says why (the previous pairing stays).
    """

    solved = Signal(object)
    audited = Signal(object)
    failed = Signal(str)
    pinsChanged = Signal()  # noqa: N815 (Qt's signal naming): pins or part landmarks

    def __init__(self, source_parts, target_parts, landmarks=None, parent=None, *,
                 source_holes=None, target_holes=None, source_elements=None,
                 target_elements=None, pins=(), **settings):
        super().__init__(parent)
        collect_on_ui_thread()  # its solves run in a pool thread (see heap.py)
        self.source_parts = list(source_parts)
        self.target_parts = list(target_parts)
        self.source_holes = _flags(source_holes, len(self.source_parts), False)
        self.target_holes = _flags(target_holes, len(self.target_parts), False)
        self.source_elements = _flags(source_elements, len(self.source_parts), 0)
        self.target_elements = _flags(target_elements, len(self.target_parts), 0)
        self.landmarks = landmarks
        if "lam" not in settings and "options" not in settings and self.part_landmarks():
            # landmarks with λ = 0 would do nothing: the command line's weight, as there
            settings = {**settings, "lam": LANDMARK_LAM}
        self.settings = settings
        self.pins: list[tuple] = [tuple(p) for p in pins]
        self.result: ShapeMatch | None = None
        self.audit: ShapeAudit | None = None
        self._audit_future: Future | None = None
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
        self.landmark_button = QPushButton("Landmark")
        self.landmark_button.setCheckable(True)
        self.landmark_button.setToolTip("drag from a point of a source part to a point of a "
                                        "target part to add a part landmark (it pins the "
                                        "pair); Shift+drag does the same")
        self.clear_button = QPushButton("Clear landmarks")
        self.clear_button.clicked.connect(self.clear_landmarks)
        self.clear_button.setEnabled(bool(self.part_landmarks()))
        self.audit_button = QPushButton("Audit landmarks")
        self.audit_button.setToolTip("what each part landmark costs in its pair's match, and "
                                     "which contradict the parts' shapes (per pair of parts)")
        self.audit_button.clicked.connect(self.run_audit)
        self.audit_button.setEnabled(bool(self.part_landmarks()))
        row.addWidget(self.slider, 1)
        row.addWidget(self.landmark_button)
        row.addWidget(self.clear_button)
        row.addWidget(self.audit_button)
        row.addWidget(self.export_button)
        lay.addLayout(row)
        lay.addWidget(self.status)
        self._offsets = self._panel_offsets()
        self._morph_items: list = []
        self._part_items: list = []
        self._landmark_items: list = []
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
        return any(f is not None and not f.done() for f in (self._future, self._audit_future))

    def run_audit(self) -> None:
        """Audit the part landmarks per pair of parts on the worker thread."""
        rows = self.part_landmarks()
        if not rows:
            self.status.setText("no part landmarks to audit")
            return
        settings = {k: v for k, v in self.settings.items()
                    if k not in ("placement_weight", "unmatched_cost", "screen_samples")}
        self._audit_future = self._pool.submit(audit_shape_landmarks, self.source_parts,
                                               self.target_parts, rows, **settings)
        self.audit_button.setEnabled(False)
        self._poll.start()

    def _collect(self) -> None:
        self._collect_audit()
        if self._future is None or not self._future.done():
            if self._future is None and self._audit_future is None:
                self._poll.stop()
            return
        if self._audit_future is None:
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

    def _collect_audit(self) -> None:
        future = self._audit_future
        if future is None or not future.done():
            return
        self._audit_future = None
        self.audit_button.setEnabled(bool(self.part_landmarks()))
        if future.cancelled():
            return
        try:
            audit = future.result()
        except Exception as exc:  # noqa: BLE001 (shown to the user)
            self.status.setText(f"could not audit the landmarks: {exc}")
            self.failed.emit(str(exc))
            return
        self.audit = audit
        if self.result is not None:
            self._draw()
        self.audited.emit(audit)

    def pin(self, source: int | None, target: int | None) -> None:
        """Pin ``source`` to ``target`` (None: vanish / appear), dropping pins it overrides
        and the part landmarks that tied either part to another, and solve again."""
        self.pins = [p for p in self.pins
                     if not ((source is not None and p[0] == source)
                             or (target is not None and p[1] == target))]
        self.pins.append((source, target))
        rows = self.part_landmarks()
        kept = [r for r in rows if (r[0][0], r[1][0]) == (source, target)
                or (r[0][0] != source and r[1][0] != target)]
        if len(kept) != len(rows):  # they named the old pairs
            self._set_landmarks(kept)
        self.pinsChanged.emit()
        self.solve()

    def _set_landmarks(self, rows) -> None:
        self.landmarks = list(rows) or None
        self.audit = None
        self.audit_button.setEnabled(bool(rows))
        self.clear_button.setEnabled(bool(rows))
        if rows and "lam" not in self.settings and "options" not in self.settings:
            self.settings = {**self.settings, "lam": LANDMARK_LAM}

    def add_landmark_between(self, start, end) -> bool:
        """A part landmark from the source part nearest ``start`` (view coordinates) to the
        target part nearest ``end``, at the nearest points' parameters; it pins the pair
        (pins and landmarks tying either part elsewhere are dropped). Solves again."""
        i, j = self.source_part_at(start), self.target_part_at(end)
        if i is None or j is None:
            self.status.setText("a landmark joins a point of a source part (left) to a point "
                                "of a target part (right)")
            return False
        s0 = _nearest_param(self.source_parts[i], np.asarray(start) - [self._offsets[0], 0])
        s1 = _nearest_param(self.target_parts[j], np.asarray(end) - [self._offsets[2], 0])
        self.pins = [p for p in self.pins if p[0] != i and p[1] != j]
        rows = [r for r in self.part_landmarks() if (r[0][0], r[1][0]) == (i, j)
                or (r[0][0] != i and r[1][0] != j)]
        self._set_landmarks(rows + [((i, s0), (j, s1))])
        self.pinsChanged.emit()
        self.solve()
        return True

    def clear_landmarks(self) -> None:
        """Drop every part landmark (the pins stay) and solve again."""
        if not self.part_landmarks():
            return
        self._set_landmarks([])
        self.pinsChanged.emit()
        self.solve()

    def part_landmarks(self) -> list:
        """The part landmarks as rows ``((i, s0), (j, s1))`` of Python numbers."""
        if self.landmarks is None:
            return []
        rows = np.asarray(self.landmarks, dtype=float).reshape(-1, 4)
        return [((int(i), float(s0)), (int(j), float(s1))) for i, s0, j, s1 in rows.tolist()]

    def shapes(self):
        """The two shapes, the pins and the part landmarks, as a project keeps them
        (:class:`~morph_app.io.project.ProjectShapes`)."""
        from ...io.project import ProjectShapes
        from ...io.svg import ShapeParts

        return ProjectShapes(
            source=ShapeParts(parts=list(self.source_parts), holes=list(self.source_holes),
                              elements=list(self.source_elements)),
            target=ShapeParts(parts=list(self.target_parts), holes=list(self.target_holes),
                              elements=list(self.target_elements)),
            pins=list(self.pins), part_landmarks=self.part_landmarks())

    @classmethod
    def from_shapes(cls, shapes, parent=None, **settings) -> PartsView:
        """A view on a project's :class:`~morph_app.io.project.ProjectShapes`."""
        landmarks = shapes.part_landmarks or None
        return cls(shapes.source.parts, shapes.target.parts, landmarks, parent,
                   source_holes=shapes.source.holes, target_holes=shapes.target.holes,
                   source_elements=shapes.source.elements,
                   target_elements=shapes.target.elements, pins=shapes.pins, **settings)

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
        if res is None:  # nothing matched yet: the parts' items (and landmarks) cleared
            self._draw_landmarks()
            return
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
                         + (f" ({n_lm} landmark{'s' if n_lm != 1 else ''}"
                            f"{self._audit_words((i, j))})" if n_lm else "")
                         + (" (pinned)" if (i, j) in self.pins else ""))
        self._draw_landmarks()
        self.status.setText("pairs: " + ", ".join(words))
        self._draw_morph()

    def _draw_landmarks(self) -> None:
        """A marker at each part landmark's two points (its pair's colour; red when the
        audit finds it contradictory), joined by a faint line."""
        item = self.plot.getPlotItem()
        for it in self._landmark_items:
            item.removeItem(it)
        self._landmark_items = []
        rows = self.part_landmarks()
        if not rows or self.result is None:
            return
        entry_of = {pair: k for k, pair in enumerate(self.result.pairs)}
        bad = set(self.audit.contradictory) if self.audit is not None else set()
        for n, ((i, s0), (j, s1)) in enumerate(rows):
            a = self.source_parts[i].sample([s0])[0] + [self._offsets[0], 0.0]
            b = self.target_parts[j].sample([s1])[0] + [self._offsets[2], 0.0]
            colour = _CONTRADICTED if n in bad else self.pair_color(entry_of.get((i, j), 0))
            line = item.plot([a[0], b[0]], [a[1], b[1]], pen=pen(colour, 0.8, alpha=0.35))
            dots = pg.ScatterPlotItem([a[0], b[0]], [a[1], b[1]], symbol="o", size=9,
                                      pen=pen((0.1, 0.1, 0.1, 1.0), 1.0),
                                      brush=pg.mkBrush(*(round(255 * c) for c in colour[:3])))
            dots.setZValue(5)
            item.addItem(dots)
            self._landmark_items.extend([line, dots])

    def _audit_words(self, pair) -> str:
        """", cost 0.18, 1 contradicts" for a pair the audit covers, else ""."""
        part = None if self.audit is None else self.audit.for_pair(pair)
        if part is None:
            return ""
        bad = len(part.audit.contradictory)
        return (f", cost {part.total_cost:.3g}"
                + (f", {bad} contradict{'s' if bad == 1 else ''}" if bad else ""))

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
            # a vanishing (appearing) part stays where it is in the source (target): it
            # sits in the middle panel as the source (target) shape does there
            where = (self._offsets[1] if pair[1] is None
                     else self._offsets[2] - step if pair[0] is None else shift)
            pts = points + [where, 0.0]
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
        from ..common.dialogs import export_to_chosen_file

        export_to_chosen_file(self, "Export the morph", "morph.gif",
                              "GIF (*.gif);;MP4 (*.mp4);;PNG frames (*)",
                              lambda name: self.export(name, overwrite=True), self.status)

    def closeEvent(self, event):  # Qt's name
        self._poll.stop()
        for future in (self._future, self._audit_future):
            if future is not None:
                future.cancel()
        self._pool.shutdown(wait=False, cancel_futures=True)
        super().closeEvent(event)


def _nearest_param(curve, point) -> float:
    """The reference parameter of ``curve``'s point nearest ``point``."""
    k = int(np.argmin(np.linalg.norm(curve.points - np.asarray(point, dtype=float), axis=1)))
    return float(curve.params[k])


def _flags(values, n: int, default) -> list:
    if values is None:
        return [default] * n
    values = list(values)
    if len(values) != n:
        raise InputError(f"{len(values)} flags for {n} parts")
    return values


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
