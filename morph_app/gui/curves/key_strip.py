"""The strip of keys in Curves mode: a keyframe chain built from the targets (issue 31).

"Add target as key" appends the current target to the chain with the landmarks placed
between the source and the target as that pair's landmarks (the first time, the source
goes in first); the target then becomes the source, so the next target drawn or opened,
and the landmarks placed on it, make the next pair. Keys are reordered with ◀ / ▶ (a
pair's landmarks follow its two keys, :class:`~morph_app.model.curves.key_chain.KeyChain`) and
removed with Remove. The chain is the document's (``doc.chain``): every change is an
undoable edit and a project saves it. Beside the strip, the morph through the whole chain
(:func:`~morph_app.core.chain.match_chain`, solved off the GUI thread with the document's
settings) is scrubbed with a slider over the chain's time and exported as GIF, MP4,
Lottie, animated SVG or PNG frames.

:func:`install_key_strip` puts the strip in a "Keys" dock of the Curves mode.
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
from PySide6.QtCore import QPointF, QSize, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QIcon, QPainter, QPen, QPixmap, QPolygonF
from PySide6.QtWidgets import (
    QDockWidget,
    QHBoxLayout,
    QLabel,
    QListView,
    QListWidget,
    QListWidgetItem,
    QPushButton,
    QSlider,
    QVBoxLayout,
    QWidget,
)

from ...core.errors import InputError
from ...model.curves import edits
from ...model.curves.key_chain import KeyChain
from ..common.heap import collect_on_ui_thread
from ..common.style import make_plot, pen

__all__ = ["KeyStrip", "install_key_strip", "EXPORT_FORMATS"]

_POLL_MS = 25
_THUMB = QSize(72, 56)
_KEY_COLOUR = (0.55, 0.55, 0.6, 1.0)
_MORPH_COLOUR = (0.12, 0.47, 0.71, 1.0)
#: file endings the chain exports to, and the format each writes (anything else: PNG frames)
EXPORT_FORMATS = {"gif": "gif", "mp4": "mp4", "json": "lottie", "svg": "animated-svg"}


class KeyStrip(QWidget):
    """The keys of a chain, the buttons that change it and the morph through it.

    Parameters
    ----------
    doc : Document
        The Curves mode's document (its source, target, landmarks and settings).
    push : callable
        Pushes an :class:`~morph_app.model.curves.edits.Edit` (the window's ``push``).

    Signals
    -------
    chainChanged(KeyChain) : the keys or their landmarks changed.
    solved(ChainMatch) : the morph through the chain is in and drawn.
    failed(str) : adding a key or solving failed; the message says why.
    """

    chainChanged = Signal(object)  # noqa: N815 (Qt's signal naming)
    solved = Signal(object)
    failed = Signal(str)

    def __init__(self, doc, push, parent=None):
        super().__init__(parent)
        collect_on_ui_thread()  # its solves run in a pool thread (see heap.py)
        self.doc, self.push = doc, push
        self.result = None
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="chain")
        self._future: Future | None = None
        self._poll = QTimer(self)
        self._poll.setInterval(_POLL_MS)
        self._poll.timeout.connect(self._collect)

        self.list = QListWidget()
        self.list.setViewMode(QListView.ViewMode.IconMode)
        self.list.setFlow(QListView.Flow.LeftToRight)
        self.list.setWrapping(False)
        self.list.setIconSize(_THUMB)
        self.list.setMovement(QListView.Movement.Static)
        self.list.setFixedHeight(_THUMB.height() + 46)
        self.list.currentRowChanged.connect(lambda _r: self._update_buttons())
        self.add_button = QPushButton("Add target as key")
        self.add_button.setToolTip("append the target to the chain with the landmarks placed "
                                   "on it; it then becomes the source of the next pair")
        self.add_button.clicked.connect(self.add_current)
        self.left_button = QPushButton("◀")
        self.left_button.setToolTip("move the selected key earlier")
        self.left_button.clicked.connect(lambda: self.move_selected(-1))
        self.right_button = QPushButton("▶")
        self.right_button.setToolTip("move the selected key later")
        self.right_button.clicked.connect(lambda: self.move_selected(+1))
        self.remove_button = QPushButton("Remove")
        self.remove_button.clicked.connect(self.remove_selected)
        self.export_button = QPushButton("Export…")
        self.export_button.setToolTip("the morph through every key: GIF, MP4, Lottie (.json), "
                                      "animated SVG (.svg) or PNG frames (a folder)")
        self.export_button.clicked.connect(self._ask_export)
        self.plot = make_plot()
        self.plot.setMinimumWidth(220)
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setRange(0, 1000)
        self.slider.valueChanged.connect(lambda _v: self._draw_morph())
        self.status = QLabel("no keys: add the target as the first key (the source comes too)")
        self.status.setWordWrap(True)

        buttons = QHBoxLayout()
        for b in (self.add_button, self.left_button, self.right_button, self.remove_button,
                  self.export_button):
            buttons.addWidget(b)
        buttons.addStretch(1)
        left = QVBoxLayout()
        left.addWidget(self.list)
        left.addLayout(buttons)
        left.addWidget(self.status)
        left.addStretch(1)
        right = QVBoxLayout()
        right.addWidget(self.plot, 1)
        right.addWidget(self.slider)
        lay = QHBoxLayout(self)
        lay.addLayout(left, 3)
        lay.addLayout(right, 2)
        self._morph_item = None
        self._key_items: list = []
        self._refresh()
        doc.events.chain.connect(self._on_chain)

    @property
    def chain(self) -> KeyChain:
        """The document's chain."""
        return self.doc.chain

    # -- the chain ---------------------------------------------------------------------------
    def set_chain(self, chain: KeyChain, text: str = "Change the keys", **changes) -> None:
        """Make ``chain`` the document's (one undoable edit, with any other ``changes``)."""
        self.push(edits.set_chain(self.doc, chain, text, **changes))

    def _on_chain(self, chain: KeyChain) -> None:
        """The document's chain changed (an edit, an undo, a project): show it and solve
        the morph through it (two keys or more)."""
        self.result = None
        self._refresh()
        self.chainChanged.emit(chain)
        if len(chain) >= 2:
            self.solve()
        elif self._future is not None:
            self._future.cancel()

    def add_current(self) -> bool:
        """Append the document's target as a key (the source first when the chain is
        empty), with the matched landmarks as the pair's; the target becomes the source."""
        doc = self.doc
        if doc.target is None:
            return self._fail("there is no target curve to add as a key")
        if len(self.chain) and doc.target is self.chain.keys[-1]:
            return self._fail("the target is already the last key: draw or open the next "
                              "target first")
        pairs = [(p.s0, p.s1) for p in doc.landmarks if p.matched]
        chain = self.chain
        note = ""
        try:
            if not len(chain):
                if doc.source is None:
                    return self._fail("there is no source curve: the chain starts at it")
                chain = chain.added(doc.source)
            elif doc.source is not chain.keys[-1]:
                # the landmarks are between the source and the target, not the last key
                note = (" without landmarks (they tie the target to the source, which is "
                        "not the chain's last key)") if pairs else ""
                pairs = []
            chain = chain.added(doc.target, pairs or None)
        except InputError as exc:
            return self._fail(str(exc))
        # one undo step: the key, and the target as the next pair's source (its landmarks
        # are the new pair's now); the next target is drawn or opened
        self.set_chain(chain, f"Add key {len(chain) - 1}", source=doc.target, landmarks=())
        self.status.setText(f"key {len(chain) - 1} added{note}; draw or open the next "
                            "target (it pairs with this key)")
        return True

    def move_selected(self, step: int) -> None:
        k = self.list.currentRow()
        to = k + step
        if k < 0 or not 0 <= to < len(self.chain):
            return
        self.set_chain(self.chain.moved(k, to), f"Move key {k}")
        self.list.setCurrentRow(to)

    def remove_selected(self) -> None:
        k = self.list.currentRow()
        if k < 0:
            return
        self.set_chain(self.chain.removed(k), f"Remove key {k}")
        self.list.setCurrentRow(min(k, len(self.chain) - 1))

    # -- solving -----------------------------------------------------------------------------
    def solve(self) -> None:
        """Solve the morph through the chain on the worker thread."""
        if self._future is not None and not self._future.done():
            self._future.cancel()
        options = getattr(self.doc, "settings", None)
        self._future = self._pool.submit(self.chain.solve, options=options)
        self.status.setText(f"morphing through {len(self.chain)} keys …")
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
        except Exception as exc:  # noqa: BLE001 (shown to the user)
            self._fail(f"could not morph through the keys: {exc}")
            return
        self.result = result
        counts = self.chain.landmark_counts()
        self.status.setText(f"{len(self.chain)} keys, landmarks per pair "
                            f"{', '.join(map(str, counts))}; energy {result.energy:.4g}")
        self._draw_keys()
        self._draw_morph()
        self.solved.emit(result)

    def _fail(self, message: str) -> bool:
        self.status.setText(message)
        self.failed.emit(message)
        return False

    # -- drawing -----------------------------------------------------------------------------
    def _refresh(self) -> None:
        self.list.clear()
        counts = self.chain.landmark_counts()
        for k, curve in enumerate(self.chain.keys):
            text = f"key {k}" + (f"\n{counts[k]} lm →" if k < len(counts) else "")
            item = QListWidgetItem(QIcon(_thumbnail(curve)), text)
            item.setToolTip(f"key {k}: {len(curve)} points"
                            + (f"; {counts[k]} landmarks to key {k + 1}"
                               if k < len(counts) else ""))
            self.list.addItem(item)
        if not len(self.chain):
            self.status.setText("no keys: add the target as the first key (the source comes "
                                "too)")
        elif len(self.chain) == 1:
            self.status.setText("one key: add another to morph")
        self._update_buttons()
        item = self.plot.getPlotItem()
        for it in self._key_items:
            item.removeItem(it)
        self._key_items = []
        if self._morph_item is not None:
            item.removeItem(self._morph_item)
            self._morph_item = None

    def _update_buttons(self) -> None:
        k = self.list.currentRow()
        n = len(self.chain)
        self.left_button.setEnabled(k > 0)
        self.right_button.setEnabled(0 <= k < n - 1)
        self.remove_button.setEnabled(k >= 0)
        self.export_button.setEnabled(self.result is not None)

    def _draw_keys(self) -> None:
        item = self.plot.getPlotItem()
        for it in self._key_items:
            item.removeItem(it)
        self._key_items = []
        for curve in self.chain.keys:
            pts = _closed_polyline(curve.points, curve.closed)
            self._key_items.append(item.plot(pts[:, 0], pts[:, 1],
                                             pen=pen(_KEY_COLOUR, 1.0, dash=True)))
        self._update_buttons()

    def frame_at(self, t: float) -> np.ndarray:
        """The chain's frame at chain time ``t`` in [0, 1] (needs a result)."""
        return self.result.path_at([float(t)])[0]

    def _draw_morph(self) -> None:
        if self.result is None:
            return
        pts = self.frame_at(self.slider.value() / 1000.0)
        pts = _closed_polyline(pts, self.result.keys[0].closed)
        item = self.plot.getPlotItem()
        if self._morph_item is None:
            self._morph_item = item.plot(pts[:, 0], pts[:, 1], pen=pen(_MORPH_COLOUR, 2.4))
        else:
            self._morph_item.setData(pts[:, 0], pts[:, 1])

    # -- export ------------------------------------------------------------------------------
    def export(self, out, n_frames: int = 60, fps: float = 25.0, size=(640, 480),
               overwrite: bool = False) -> list:
        """Write the morph through every key: by the name's ending a ``.gif``, ``.mp4``,
        Lottie ``.json`` or animated ``.svg``; any other name a folder of PNG frames.
        Returns the files written."""
        from ...export import export_geodesic
        from ..render import render_frames

        if self.result is None:
            raise InputError("the chain is not morphed yet (it needs two keys)")
        name = str(out)
        suffix = name.lower().rsplit(".", 1)[-1] if "." in name else ""
        fmt = EXPORT_FORMATS.get(suffix, "png")
        times = np.linspace(0.0, 1.0, int(n_frames))
        return export_geodesic(self.result.path_at(times), out, fmt=fmt,
                               params=self.result.frame_params,
                               closed=self.result.keys[0].closed, fps=fps, size=size,
                               overwrite=overwrite, times=times, renderer=render_frames)

    def _ask_export(self) -> None:
        from ..common.dialogs import export_to_chosen_file

        export_to_chosen_file(
            self, "Export the chain", "chain.gif",
            "GIF (*.gif);;MP4 (*.mp4);;Lottie (*.json);;Animated SVG (*.svg);;PNG frames (*)",
            lambda name: self.export(name, overwrite=True), self.status)

    def shutdown(self) -> None:
        self._poll.stop()
        self._pool.shutdown(wait=False, cancel_futures=True)

    def closeEvent(self, event):  # noqa: N802 (Qt's name)
        self.shutdown()
        super().closeEvent(event)


def install_key_strip(win) -> KeyStrip:
    """A "Keys" dock of the Curves mode holding a :class:`KeyStrip` on ``win``'s document,
    added to ``win.docks`` (so the Curves mode shows and hides it with the others).
    Call before the window's state is set up."""
    strip = KeyStrip(win.doc, win.push)
    dock = QDockWidget("Keys", win)
    dock.setObjectName("dock_Keys")  # saveState finds docks by object name
    dock.setWidget(strip)
    win.addDockWidget(Qt.DockWidgetArea.BottomDockWidgetArea, dock)
    if "Landmarks" in win.docks:
        win.tabifyDockWidget(win.docks["Landmarks"], dock)
        win.docks["Landmarks"].raise_()
    win.docks["Keys"] = dock
    win.destroyed.connect(lambda *_: strip.shutdown())
    return strip


def _closed_polyline(points: np.ndarray, closed: bool) -> np.ndarray:
    return np.vstack([points, points[:1]]) if closed else points


def _thumbnail(curve) -> QPixmap:
    """The curve drawn small, y up, in a pixmap of ``_THUMB``'s size."""
    pix = QPixmap(_THUMB)
    pix.fill(QColor("white"))
    pts = np.asarray(curve.points[:, :2], dtype=float)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = float(max(np.max(hi - lo), 1e-12))
    margin = 4.0
    scale = min(_THUMB.width() - 2 * margin, _THUMB.height() - 2 * margin) / span
    centre = 0.5 * (lo + hi)
    xy = (pts - centre) * scale
    xy[:, 1] = -xy[:, 1]
    xy += [_THUMB.width() / 2, _THUMB.height() / 2]
    xy = _closed_polyline(xy, curve.closed)
    painter = QPainter(pix)
    painter.setRenderHint(QPainter.RenderHint.Antialiasing)
    painter.setPen(QPen(QColor(31, 119, 180), 1.6))
    painter.drawPolyline(QPolygonF([QPointF(float(x), float(y)) for x, y in xy]))
    painter.end()
    return pix
