"""Driving the main window as a user would, for the GUI tests: real mouse events on the
canvas, pixel <-> data coordinates, and waiting for the solves an edit starts."""

import numpy as np
from PySide6.QtCore import QEvent, QPoint, QPointF, Qt
from PySide6.QtGui import QMouseEvent
from PySide6.QtWidgets import QApplication

from morph_app.model.curves import edits

__all__ = ["SOLVE_MS", "settle", "load_pair", "mouse", "click", "to_data", "to_pixel"]

# generous: the machine running the tests may be busy, and on an empty numba cache the app's
# solve and warm-up processes compile while the first solves wait (run alone on an empty
# cache, test_gui_flow.py had 2 tests past 30 s before the narrow fill, 4 with it)
SOLVE_MS = 60000


def settle(qtbot, win):
    """Wait until no solve is running or scheduled."""
    qtbot.waitUntil(lambda: win.scheduler.idle, timeout=SOLVE_MS)


def load_pair(qtbot, win, src, tgt, **settings):
    """Set ``settings`` (``n_samples`` 60 unless given), then both curves; wait for the solve."""
    settings.setdefault("n_samples", 60)
    win.push(edits.change_settings(win.doc, **settings))
    with qtbot.waitSignal(win.sigSolved, timeout=SOLVE_MS):
        win.push(edits.set_curve(win.doc, "source", src))
        win.push(edits.set_curve(win.doc, "target", tgt))
    settle(qtbot, win)
    win.canvas.fit_view()
    qtbot.wait(20)


def load_pair_with_ramp(qtbot, win, src, tgt, n_pairs):
    """:func:`load_pair`, then ``n_pairs`` landmark pairs in one edit, ``s1 = s0 ** 1.1``
    for ``s0`` evenly from 0.02 to 0.98 (many pairs: the label kernel's side of the views)."""
    from morph_app.model.curves.document import LandmarkPair

    load_pair(qtbot, win, src, tgt)
    s = np.linspace(0.02, 0.98, n_pairs)
    win.push(edits.Edit("add_landmark", "Set landmarks",
                        {"landmarks": tuple(LandmarkPair(float(a), float(a) ** 1.1)
                                            for a in s)}))


def mouse(widget, kind, pos, buttons):
    """Send one mouse event of ``kind`` at pixel ``pos`` of ``widget``."""
    button = (Qt.MouseButton.NoButton if kind == QEvent.Type.MouseMove
              else Qt.MouseButton.LeftButton)
    ev = QMouseEvent(kind, QPointF(pos), QPointF(widget.mapToGlobal(pos)), button, buttons,
                     Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(widget, ev)


def click(widget, pos):
    """A left press and release at pixel ``pos``."""
    mouse(widget, QEvent.Type.MouseButtonPress, pos, Qt.MouseButton.LeftButton)
    mouse(widget, QEvent.Type.MouseButtonRelease, pos, Qt.MouseButton.NoButton)


def to_data(canvas, pixel: QPoint) -> np.ndarray:
    """The canvas's data coordinates of a viewport pixel, ``(2,)``."""
    p = canvas.view_box.mapSceneToView(canvas.plot.mapToScene(pixel))
    return np.array([p.x(), p.y()])


def to_pixel(canvas, xy) -> QPoint:
    """The viewport pixel of data point ``xy``."""
    scene = canvas.view_box.mapViewToScene(QPointF(float(xy[0]), float(xy[1])))
    return canvas.plot.mapFromScene(scene)
