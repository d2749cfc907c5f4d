"""One cancel token for every job: a byte that the numba kernels read themselves.

A kernel runs without the GIL and cannot call ``cancel.is_set()``; it polls ``flag[0]`` (a
(1,) uint8 array) once per tile row and returns early. A :class:`CancelToken` *is* that
byte: :meth:`~CancelToken.set` writes it, :meth:`~CancelToken.is_set` reads it, and
:class:`morph_app.core.dp.cancel.CancelFlag` hands ``token.flag`` to the kernels instead of
copying an event into an array of its own with a watcher thread. So a cancel reaches the
kernel in one step:

- in a thread of this process, the token's own array;
- in a warm worker process (:mod:`morph_app.runtime.worker`), the worker's *shared* token,
  one byte of ``multiprocessing`` shared memory handed to the process when it starts; while
  a call runs the caller's token is :meth:`~CancelToken.linked` to that byte, so the UI
  thread's ``set()`` writes the byte the child's kernel polls;
- in a local pool's workers (:class:`morph_app.runtime.pools.LocalPool`), one byte of the
  pool's shared memory per call, linked to the caller's token the same way;
- on a Dask cluster (:class:`morph_app.runtime.pools.DaskPool`), where no memory is shared,
  a :class:`~morph_app.runtime.pools.DaskCancelToken` of the task's own whose ``is_set()``
  asks a named ``distributed.Event`` (at most every 0.2 s) and writes its byte once it is
  set: the kernels still read the byte, no thread copies anything, and the cancel reaches a
  task at its next check (between kernels and solve steps).

The shared byte is a ``RawArray`` of the spawn context (an anonymous mapping passed at the
process's start; nothing to name, unlink or leak), viewed as a numpy array.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from concurrent.futures import Future
from contextlib import contextmanager

import numpy as np

__all__ = ["CancelToken", "POLL_S", "TaggedFuture"]

#: how often :meth:`CancelToken.wait` looks at a byte another process may have set (seconds)
POLL_S = 0.01


class CancelToken:
    """A cancel flag with ``threading.Event``'s ``set``/``is_set``/``clear``/``wait``.

    Parameters
    ----------
    flag : ndarray (1,) uint8, optional
        The byte holding the state (default: a new array of this process).

    Attributes
    ----------
    flag : ndarray (1,) uint8
        1 once set: what the kernels poll.

    Notes
    -----
    :meth:`shared` makes one whose byte lives in shared memory; it pickles only while a
    process is being started (``Process(args=…)``, a pool's ``initargs``), which is when
    the byte's mapping can be handed over. A token of this process stays here.
    """

    def __init__(self, flag: np.ndarray | None = None):
        self.flag = np.zeros(1, dtype=np.uint8) if flag is None else flag
        # a byte given to it (shared memory) may be set by someone else: wait() looks at it
        self._polled = flag is not None
        self._raw = None
        self._lock = threading.Lock()
        self._event = threading.Event()  # wakes this process's waiters at once
        self._links: list[np.ndarray] = []

    @classmethod
    def shared(cls, context) -> CancelToken:
        """A token whose byte is shared memory of ``context`` (a ``multiprocessing``
        context, normally :func:`morph_app.runtime.spawn.context`)."""
        raw = context.RawArray("B", 1)
        token = cls(np.frombuffer(raw, dtype=np.uint8))
        token._raw = raw
        return token

    def __reduce__(self):
        if self._raw is None:
            raise TypeError("only a CancelToken.shared() token crosses to another process")
        return _attach, (self._raw,)

    def set(self) -> None:
        with self._lock:
            self.flag[0] = 1
            for flag in self._links:
                flag[0] = 1
        self._event.set()

    def is_set(self) -> bool:
        return bool(self.flag[0])

    def clear(self) -> None:
        with self._lock:
            self.flag[0] = 0
        self._event.clear()

    def wait(self, timeout: float | None = None) -> bool:
        """Block until set (by this process at once, by another within :data:`POLL_S`) or
        ``timeout`` seconds passed; returns whether it is set."""
        if not self._polled:  # only set() writes its own byte: no polling
            return self._event.wait(timeout)
        end = None if timeout is None else time.monotonic() + timeout
        while not self.is_set():
            left = POLL_S if end is None else min(POLL_S, end - time.monotonic())
            if left <= 0:
                return False
            self._event.wait(left)
        return True

    def link(self, flag: np.ndarray) -> None:
        """From now on :meth:`set` also sets ``flag`` ((1,) uint8, e.g. a worker process's
        shared byte); set at once if this token is set already. See :meth:`unlink`."""
        with self._lock:
            self._links.append(flag)
            if self.flag[0]:
                flag[0] = 1

    def unlink(self, flag: np.ndarray) -> None:
        """Undo :meth:`link` (the byte keeps its value)."""
        with self._lock:
            self._links = [f for f in self._links if f is not flag]

    @contextmanager
    def linked(self, flag: np.ndarray) -> Iterator[None]:
        """While the block runs, :meth:`set` also sets ``flag`` (:meth:`link`)."""
        self.link(flag)
        try:
            yield
        finally:
            self.unlink(flag)


def _attach(raw) -> CancelToken:
    token = CancelToken(np.frombuffer(raw, dtype=np.uint8))
    token._raw = raw
    return token


class TaggedFuture(Future):
    """A :class:`~concurrent.futures.Future` that carries how to stop its call.

    Attributes
    ----------
    runtime_cancel : CancelToken or None
        The token ``stop()`` sets.
    runtime_cancel_name : str or None
        A Dask call's cancel event name.
    runtime_inner : Future or None
        The executor's own future the outer one follows.
    """

    runtime_cancel: CancelToken | None = None
    runtime_cancel_name: str | None = None
    runtime_inner: Future | None = None
