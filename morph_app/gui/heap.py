"""Keeping Python's garbage collector out of the UI thread's way.

The window, Qt wrappers, numpy, scipy and numba leave a few hundred thousand long-lived
objects; a full collection walks them all and stalled the UI thread for 100-140 ms at a
time (``bench_gui.py``'s 1 ms probe), and one over the objects made since still took
30 ms. :func:`settle_heap` collects once and freezes what is alive, so later collections
walk only newer objects; :class:`IdleHeap` does it again when the window has been idle for
a while after a result, so the young generation stays small. Frozen objects are still
freed by reference counting; only a reference cycle that was alive at a freeze and dies
later waits for the process to end.
"""

from __future__ import annotations

import gc
from collections.abc import Callable

from PySide6.QtCore import QObject, QTimer

__all__ = ["settle_heap", "IdleHeap", "IDLE_MS"]

IDLE_MS = 2000  # quiet time after a result before the heap is settled again


def settle_heap() -> None:
    """Collect once, then exempt every object alive now from later collections."""
    gc.collect()
    gc.freeze()


class IdleHeap(QObject):
    """Settles the heap ``IDLE_MS`` after the last :meth:`poke`, once ``idle()`` holds.

    Parameters
    ----------
    idle : callable
        Whether nothing runs that a collection could delay (no solve, no audit).
    """

    def __init__(self, idle: Callable[[], bool], delay_ms: int = IDLE_MS,
                 parent: QObject | None = None):
        super().__init__(parent)
        self._idle = idle
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(delay_ms)
        self._timer.timeout.connect(self._fire)
        self.settled = 0  # how often it settled (a test reads it)

    def poke(self, *_args) -> None:
        """Something happened: wait for quiet again."""
        self._timer.start()

    def _fire(self) -> None:
        if not self._idle():
            self._timer.start()
            return
        settle_heap()
        self.settled += 1
