"""Side views that follow a drag at a readable rate, not at every mouse move.

A landmark drag changes the document a hundred times a second. The marker and the morph
follow each change, but the landmark table's numbers and the status bar's summary cannot be
read at that rate, and each of their repaints costs the UI thread (under X, a flush to the
server too). :class:`DragThrottle` calls its function at once when no drag is under way,
and during one at most every ``interval_ms``, always ending with the newest call.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from PySide6.QtCore import QObject, QTimer

__all__ = ["DragThrottle", "SIDE_VIEW_MS"]

SIDE_VIEW_MS = 100  # side views during a drag: ten updates a second


class DragThrottle(QObject):
    """``throttle(*args)`` calls ``fn(*args)`` now, or, while ``dragging()``, at most
    every ``interval_ms`` (leading edge, then the newest arguments when the interval is up).

    Parameters
    ----------
    fn : callable
    dragging : callable
        ``dragging()`` is True while a drag is under way.
    interval_ms : int
    """

    def __init__(self, fn: Callable, dragging: Callable[[], bool],
                 interval_ms: int = SIDE_VIEW_MS, parent: QObject | None = None):
        super().__init__(parent)
        self._fn = fn
        self._dragging = dragging
        self._interval_s = interval_ms / 1000.0
        self._args: tuple | None = None  # the newest call not made yet
        self._last = -1e9
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.timeout.connect(self.flush)

    @property
    def pending(self) -> bool:
        """A call waits for the end of the interval."""
        return self._args is not None

    def __call__(self, *args) -> None:
        now = time.perf_counter()
        wait_s = self._last + self._interval_s - now
        if not self._dragging() or wait_s <= 0.0:
            self._timer.stop()
            self._args = None
            self._run(args, now)
            return
        self._args = args
        if not self._timer.isActive():
            self._timer.start(max(1, round(wait_s * 1000.0)))

    def flush(self) -> None:
        """Make the waiting call now (if any)."""
        self._timer.stop()
        args, self._args = self._args, None
        if args is not None:
            self._run(args, time.perf_counter())

    def _run(self, args: tuple, now: float) -> None:
        self._last = now
        self._fn(*args)
