"""``morph-app FOLDER --screenshot FILE``: Collection mode, map and mean done, to an image."""

from __future__ import annotations

import sys
import time

__all__ = ["collection_screenshot", "wait_for_mean"]


def wait_for_mean(app, panel, timeout_s: float) -> str | None:
    """Run the event loop until the matrix and the mean are shown; the failure, or None."""
    from PySide6.QtCore import QEventLoop

    failed: list[str] = []
    panel.sigError.connect(failed.append)
    t0 = time.perf_counter()
    try:
        while time.perf_counter() - t0 < timeout_s:
            app.processEvents(QEventLoop.ProcessEventsFlag.AllEvents, 50)
            if failed:
                return failed[-1]
            if panel.model.result is not None and not panel.busy:
                return None
            time.sleep(0.005)
    finally:
        panel.sigError.disconnect(failed.append)
    return "the distances and the mean did not finish in time"


def collection_screenshot(app, win, path: str, timeout_s: float) -> int:
    """Wait for the map and the mean, pick the two farthest shapes, write the window."""
    import numpy as np

    panel = win.collection_panel
    msg = wait_for_mean(app, panel, timeout_s)
    if msg is not None:
        win.close()
        print(f"morph-app: collection failed: {msg}", file=sys.stderr)
        return 1
    # a picked pair shows what a click does: the two most different shapes
    i, j = np.unravel_index(np.argmax(panel.model.distances), panel.model.distances.shape)
    panel.pick(int(min(i, j)))
    panel.pick(int(max(i, j)))
    for _ in range(5):
        app.processEvents()
    image = win.grab()
    ok = not image.isNull() and image.save(path)  # the format follows the suffix
    win.close()
    if not ok:
        print(f"morph-app: could not write the screenshot to {path}", file=sys.stderr)
        return 1
    print(path)
    return 0
