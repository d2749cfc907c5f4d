"""Keeping Python's garbage collector out of the UI thread's way.

The window, Qt wrappers, numpy, scipy and numba leave a few hundred thousand long-lived
objects; a full collection walks them all and stalled the UI thread for 100-140 ms at a
time (``bench_gui.py``'s 1 ms probe), and one over the objects made since still took
30 ms. :func:`settle_heap` collects once and freezes what is alive, so later collections
walk only newer objects; :class:`IdleHeap` does it again when the window has been idle for
a while after a result, so the young generation stays small. Frozen objects are still
freed by reference counting; only a reference cycle that was alive at a freeze and dies
later waits for the process to end.

:func:`collect_on_ui_thread` keeps every collection on the UI thread. An automatic
collection runs in whichever thread allocates when a threshold is crossed; in a solver
thread it may free a cycle holding Qt wrappers, whose C++ destructor then takes a Qt lock
and waits for the GIL while the UI thread, holding the GIL, waits for that lock (the
window froze for good that way, in a screenshot run and in the test suite). pyqtgraph's
``GarbageCollector`` answers the same deadlock the same way.
"""

from __future__ import annotations

import gc
from collections.abc import Callable

from PySide6.QtCore import QCoreApplication, QObject, QThread, QTimer

__all__ = ["settle_heap", "IdleHeap", "IDLE_MS", "collect_on_ui_thread", "collect_if_due"]

IDLE_MS = 2000  # quiet time after a result before the heap is settled again
COLLECT_MS = 200  # how often the UI thread looks whether a collection is due

_collector: UiThreadCollector | None = None


class UiThreadCollector(QObject):
    """Python's automatic collection switched off; its thresholds checked on a UI timer."""

    def __init__(self, parent: QObject | None = None):
        super().__init__(parent)
        self.thresholds = gc.get_threshold()
        gc.disable()
        self._timer = QTimer(self)
        self._timer.setInterval(COLLECT_MS)
        self._timer.timeout.connect(self.collect_if_due)
        self._timer.start()

    def collect_if_due(self) -> int:
        """Collect the generations whose counts passed their thresholds, as the automatic
        collection would; returns the oldest generation collected (-1: none)."""
        counts = gc.get_count()
        oldest = -1
        for generation in range(3):
            if counts[generation] <= self.thresholds[generation]:
                break
            oldest = generation
        if oldest >= 0:
            gc.collect(oldest)
        return oldest


def collect_on_ui_thread() -> UiThreadCollector | None:
    """From now on, collect only on the UI thread (idempotent; call it on that thread).

    Returns the collector, or None without a QApplication or off the UI thread.
    """
    global _collector
    app = QCoreApplication.instance()
    if app is None or QThread.currentThread() is not app.thread():
        return None
    if _collector is None:
        _collector = UiThreadCollector(app)
    return _collector


def collect_if_due() -> int:
    """What the UI timer does, for callers that run no event loop (the test suite)."""
    return -1 if _collector is None else _collector.collect_if_due()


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
