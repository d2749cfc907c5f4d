"""``morph-app … --screenshot FILE``: wait for the mode's result, pose it, grab the window.

One helper serves the three modes: :func:`take_screenshot` waits until the mode's work is
shown (the event loop keeps running), poses it (the morph halfway with the strobe on, the
blend at mid-time, the two most different shapes of a collection picked) and writes the
window. The 3-D skeleton view's own rendering is painted over its place, as
``QWidget.grab`` of a GL view loses what it drew.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

__all__ = ["SCREENSHOT_SIZE", "take_screenshot", "wait_until", "window_image"]

#: the window size of every screenshot (``morph-app --screenshot``), in pixels
SCREENSHOT_SIZE = (1280, 800)

def wait_until(app, done: Callable[[], bool], error_signal, timeout_s: float,
               late: str) -> str | None:
    """Run the event loop until ``done()``; the failure message, or None.

    Parameters
    ----------
    app : QApplication
    done : callable returning True once the result is shown.
    error_signal : a ``Signal(str)`` that reports a failure.
    timeout_s : the longest wait.
    late : the message when the wait runs out.
    """
    from PySide6.QtCore import QEventLoop

    failed: list[str] = []
    error_signal.connect(failed.append)
    t0 = time.perf_counter()
    try:
        while time.perf_counter() - t0 < timeout_s:
            app.processEvents(QEventLoop.ProcessEventsFlag.AllEvents, 50)
            if failed:
                return failed[-1]
            if done():
                return None
            time.sleep(0.005)
    finally:
        error_signal.disconnect(failed.append)
    return late


def hide_stale_tab_bars(window) -> int:
    """Hide dock tab bars that no dock uses any more; returns how many it hid.

    Offscreen, ``QMainWindow`` leaves the tab bar of an earlier layout pass visible beside
    the one it uses for the same tabified docks (a real window hides it). The one in use
    sits against its current dock; the others are left over.
    """
    from PySide6.QtWidgets import QDockWidget, QTabBar

    docks = {d.windowTitle(): d for d in window.findChildren(QDockWidget)}
    groups: dict[tuple, list] = {}
    for bar in window.findChildren(QTabBar):
        if bar.parent() is window and bar.isVisible():
            groups.setdefault(tuple(bar.tabText(i) for i in range(bar.count())), []).append(bar)
    hidden = 0
    for bars in groups.values():
        if len(bars) < 2:
            continue
        current = docks.get(bars[0].tabText(bars[0].currentIndex()))
        if current is None:
            continue
        g = current.geometry()

        def gap(bar, g=g):  # distance from the dock's bottom (or top) edge to the bar
            b = bar.geometry()
            return min(abs(b.top() - g.bottom()), abs(b.bottom() - g.top()))

        keep = min(bars, key=gap)
        for bar in bars:
            if bar is not keep:
                bar.hide()
                hidden += 1
    return hidden


def window_image(widget, view=None):
    """``widget`` as a QImage with the 3-D ``view``'s frame painted in where it shows (a
    side view, or no view, is grabbed with the widget)."""
    from PySide6.QtCore import QPoint
    from PySide6.QtGui import QPainter

    from .motion.skeleton_view3d import SkeletonView3D

    hide_stale_tab_bars(widget)
    image = widget.grab().toImage()
    if isinstance(view, SkeletonView3D) and view.isVisible():
        painter = QPainter(image)
        painter.drawImage(view.view_widget.mapTo(widget, QPoint(0, 0)), view.grab_frame())
        painter.end()
    return image


def _pose_curves(app, win, timeout_s: float) -> tuple[int, str] | None:
    """Solve to completion, then show the morph halfway, strobe on; a failure, or None."""
    from PySide6.QtCore import QEventLoop

    win.resize(*SCREENSHOT_SIZE)
    if win.doc.problem() is not None:
        return 2, f"error: cannot solve: {win.doc.problem()}"
    done: dict[str, object] = {"out": None, "err": None}
    win.sigSolved.connect(lambda o: done.__setitem__("out", o))
    win.sigSolveFailed.connect(lambda m: done.__setitem__("err", m))
    win.solve()
    t0 = time.perf_counter()
    msg = wait_until(app, lambda: done["out"] is not None or done["err"] is not None,
                     win.sigSolveFailed, timeout_s, "the solve did not finish in time")
    # let a re-solve triggered by loading settle
    while win.controller.busy and time.perf_counter() - t0 < timeout_s:
        app.processEvents(QEventLoop.ProcessEventsFlag.AllEvents, 50)
    if done["out"] is None and win.doc.output is None:
        return 1, f"solve failed: {done['err'] or msg}"
    # the picture shows the window at rest: the landmark audit's cost bars in, the solver
    # panel saying "done" (it waits a moment after a solve, in case another follows)
    def at_rest() -> bool:
        return (not win.audit.runner.busy and not win.controller.busy
                and not win.solver_panel.cancel_btn.isEnabled())

    while not at_rest() and time.perf_counter() - t0 < timeout_s:
        app.processEvents(QEventLoop.ProcessEventsFlag.AllEvents, 50)
    win.morph_view.strobe.setChecked(True)
    win.morph_view.set_time(0.5)
    win.morph_view.fit_view()
    win.canvas.fit_view()
    return None


def _pose_motion(app, win, timeout_s: float) -> tuple[int, str] | None:
    """Wait for the blend, show it at mid-time; a failure, or None."""
    panel = win.motion_panel
    if not panel.model.ready:
        return 2, "error: a Motion screenshot needs two BVH clips"
    msg = wait_until(app, lambda: panel.result is not None and panel.wait_idle(),
                     panel.sigError, timeout_s, "the blend did not finish in time")
    if msg is not None:
        return 1, f"blend failed: {msg}"
    panel.playhead.seek(0.5 * panel.playhead.duration)
    return None


def _pose_collection(app, win, timeout_s: float) -> tuple[int, str] | None:
    """Wait for the map and the mean, pick the two farthest shapes; a failure, or None."""
    import numpy as np

    panel = win.collection_panel
    msg = wait_until(app, lambda: panel.model.result is not None and not panel.busy,
                     panel.sigError, timeout_s,
                     "the distances and the mean did not finish in time")
    if msg is not None:
        return 1, f"collection failed: {msg}"
    # a picked pair shows what a click does: the two most different shapes
    i, j = np.unravel_index(np.argmax(panel.model.distances), panel.model.distances.shape)
    panel.pick(int(min(i, j)))
    panel.pick(int(max(i, j)))
    return None


def take_screenshot(app, win, path: str, timeout_s: float) -> int:
    """Pose the window's current mode, write it to ``path`` and close it; the exit code.

    0 on success (the path is printed), 2 for a user mistake, 1 otherwise; a failure is
    one line on stderr.
    """
    if win.in_motion_mode:
        failure, view = _pose_motion(app, win, timeout_s), win.motion_panel.skeleton_view
    elif win.in_collection_mode:
        failure, view = _pose_collection(app, win, timeout_s), None
    else:
        failure, view = _pose_curves(app, win, timeout_s), None
    if failure is not None:
        win.close()
        code, message = failure
        print(f"morph-app: {message}", file=sys.stderr)
        return code
    for _ in range(5):
        app.processEvents()
    image = window_image(win, view)
    ok = not image.isNull() and image.save(path)  # the format follows the suffix
    win.close()
    if not ok:
        print(f"morph-app: could not write the screenshot to {path}", file=sys.stderr)
        return 1
    print(path)
    return 0
