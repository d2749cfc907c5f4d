"""A cancel event made visible to numba kernels: a one-byte array a watcher thread sets.

A kernel runs without the GIL and cannot call ``cancel.is_set()``; it polls ``flag[0]``
instead (once per tile row, well under a millisecond apart) and returns early. While a
kernel runs, a daemon thread copies the event into the flag every ``period`` seconds, so a
solve stops within about ``period`` plus one tile row of a cancel.
"""

from __future__ import annotations

import threading

import numpy as np

from .errors import Cancelled

__all__ = ["CancelFlag"]


class CancelFlag:
    """Context manager holding ``array`` (1,) uint8, set to 1 once ``cancel.is_set()``.

    Parameters
    ----------
    cancel : object with ``is_set()``, optional
        The caller's event; ``None`` never cancels.
    watch : bool
        Start the watcher thread (worth it only for fills that run longer than ``period``;
        without it the event is checked on entry and by :meth:`check`).
    period : float
        Seconds between two looks at the event.
    """

    def __init__(self, cancel=None, *, watch: bool = True, period: float = 0.02):
        self.array = np.zeros(1, dtype=np.uint8)
        self._cancel = cancel
        self._watch = watch and cancel is not None
        self._period = float(period)
        self._done = threading.Event()
        self._thread: threading.Thread | None = None

    def __enter__(self) -> CancelFlag:
        self.check()
        if self._watch:
            self._thread = threading.Thread(target=self._run, name="dp-cancel", daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._done.set()
        if self._thread is not None:
            self._thread.join()

    def _run(self) -> None:
        while not self._done.wait(self._period):
            if self._cancel.is_set():
                self.array[0] = 1
                return

    def check(self) -> None:
        """Raise :class:`Cancelled` if the event is set (or the flag was raised)."""
        if self._cancel is not None and self._cancel.is_set():
            self.array[0] = 1
        if self.array[0]:
            raise Cancelled("the solve was cancelled")
