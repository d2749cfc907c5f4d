"""``morph-app A.bvh B.bvh --screenshot FILE``: Motion mode, blended, to an image file.

The window is grabbed as a whole, and the 3-D view's own rendering painted over its place
(``QWidget.grab`` of a GL view loses what it drew, labels included).
"""

from __future__ import annotations

import sys
import time

__all__ = ["motion_screenshot", "wait_for_blend", "window_image"]


def wait_for_blend(app, panel, timeout_s: float) -> str | None:
    """Run the event loop until the panel's blend is shown; the failure message, or None."""
    from PySide6.QtCore import QEventLoop

    failed: list[str] = []
    panel.sigError.connect(failed.append)
    t0 = time.perf_counter()
    try:
        while time.perf_counter() - t0 < timeout_s:
            app.processEvents(QEventLoop.ProcessEventsFlag.AllEvents, 50)
            if failed:
                return failed[-1]
            if panel.result is not None and panel.wait_idle():
                return None
            time.sleep(0.005)
    finally:
        panel.sigError.disconnect(failed.append)
    return "the blend did not finish in time"


def window_image(widget, view):
    """``widget`` as a QImage with the 3-D ``view``'s frame painted in where it shows (a
    side view is grabbed with the widget)."""
    from PySide6.QtCore import QPoint
    from PySide6.QtGui import QPainter

    from .skeleton_view3d import SkeletonView3D

    image = widget.grab().toImage()
    if isinstance(view, SkeletonView3D) and view.isVisible():
        painter = QPainter(image)
        painter.drawImage(view.view.mapTo(widget, QPoint(0, 0)), view.grab_frame())
        painter.end()
    return image


def motion_screenshot(app, win, path: str, timeout_s: float) -> int:
    """Wait for the blend, show it at mid-time, write the window to ``path``; exit code."""
    panel = win.motion_panel
    if not panel.model.ready:
        win.close()
        print("morph-app: error: a Motion screenshot needs two BVH clips", file=sys.stderr)
        return 2
    msg = wait_for_blend(app, panel, timeout_s)
    if msg is not None:
        win.close()
        print(f"morph-app: blend failed: {msg}", file=sys.stderr)
        return 1
    panel.playhead.seek(0.5 * panel.playhead.duration)
    for _ in range(5):
        app.processEvents()
    image = window_image(win, panel.skeleton_view)
    ok = not image.isNull() and image.save(path)  # the format follows the suffix
    win.close()
    if not ok:
        print(f"morph-app: could not write the screenshot to {path}", file=sys.stderr)
        return 1
    print(path)
    return 0
