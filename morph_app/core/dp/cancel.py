"""A cancel made visible to numba kernels: the one-byte array they poll.

A kernel runs without the GIL and cannot call ``cancel.is_set()``; it polls ``flag[0]``
instead (once per tile row, well under a millisecond apart) and returns early.

- A cancel that carries its own byte (``cancel.flag``, a (1,) uint8 array set with it: the
  app's and the workers' :class:`morph_app.runtime.cancel.CancelToken`, in a thread or in a
  worker process where the byte is shared memory) is handed to the kernel as it is: the
  cancel reaches it in one step, no thread involved.
- Any other ``is_set()`` object (a ``threading.Event`` of a library caller) is copied into
  an array of this flag's own by a daemon watcher thread every ``period`` seconds while the
  kernel runs, so the solve stops within about ``period`` plus one tile row.

The watcher remains for that one case, a library caller's own event in its own thread
(``match(a, b, cancel=threading.Event())`` in a thread, or ``jobs=1`` collections): the
public API accepts any ``is_set()`` object, and a numba kernel can read only a byte. No
process path needs it: every backend of :mod:`morph_app.runtime` hands the function it runs
a token with its own byte (a warm worker's or a local pool's shared byte, a Dask task's
:class:`~morph_app.runtime.pools.DaskCancelToken`), whatever the caller's cancel was.
"""

from __future__ import annotations

import threading

import numpy as np

from ..errors import Cancelled

__all__ = ["CancelFlag", "kernel_flag"]


def kernel_flag(cancel) -> np.ndarray | None:
    """``cancel``'s own byte ((1,) uint8, C-contiguous), or None if it has none."""
    flag = getattr(cancel, "flag", None)
    if (isinstance(flag, np.ndarray) and flag.dtype == np.uint8 and flag.shape == (1,)
            and flag.flags.c_contiguous):
        return flag
    return None


class CancelFlag:
    """Context manager holding ``array`` (1,) uint8, set to 1 once ``cancel.is_set()``.

    Parameters
    ----------
    cancel : object with ``is_set()``, optional
        The caller's cancel; ``None`` never cancels. With a ``flag`` of its own
        (:func:`kernel_flag`) that byte is ``array``.
    watch : bool
        Start the watcher thread for a cancel without its own byte (worth it only for fills
        that run longer than ``period``; without it the event is checked on entry and by
        :meth:`check`).
    period : float
        Seconds between two looks at the event.
    """

    def __init__(self, cancel=None, *, watch: bool = True, period: float = 0.02):
        own = kernel_flag(cancel)
        self.array = np.zeros(1, dtype=np.uint8) if own is None else own
        self._cancel = cancel
        self._watch = watch and cancel is not None and own is None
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
        """Raise :class:`Cancelled` if the cancel is set (or the flag was raised)."""
        if self._cancel is not None and self._cancel.is_set():
            self.array[0] = 1
        if self.array[0]:
            raise Cancelled("the solve was cancelled")
