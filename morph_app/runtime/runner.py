"""The one interface of every place work runs: ``submit`` and ``call``.

Four backends share it: :class:`InThread` (the calling thread),
:class:`~morph_app.runtime.worker.WarmWorker` (one long-lived spawned process),
:class:`~morph_app.runtime.pools.LocalPool` (spawned processes for independent calls) and
:class:`~morph_app.runtime.pools.DaskPool` (a ``dask.distributed`` client):

- ``submit(fn, args=(), kwargs=None, *, cancel=None, progress=None)`` starts
  ``fn(*args, **kwargs)`` and returns a :class:`concurrent.futures.Future` of its value
  (what ``fn`` raised is the future's exception: an ``InputError`` stays one);
- ``call(...)``, the same arguments, blocks until the value is there and delivers the
  progress items in the calling thread (a job thread, never the UI thread);
- ``stop(future)`` cancels one submitted call: a pending one never runs, a running one
  sees its cancel byte at its next check;
- ``close()`` ends the backend's processes (also as a context manager).

Keyword arguments given as :data:`CANCEL` or :data:`PROGRESS` become, where ``fn`` runs,
the call's cancel token (a :class:`~morph_app.runtime.cancel.CancelToken`: the byte its
kernels poll) and a callback whose arguments reach ``progress`` as one tuple.

Cancel: a caller's ``CancelToken`` is linked to the byte the call's kernels read, so its
``set()`` reaches them in one step (in a thread: the token's own byte; in a local process:
a byte of shared memory). Where nothing is shared (a Dask worker), and for any other
``is_set()`` object, ``call`` looks at the cancel while it waits (every :data:`POLL_S`)
and then stops the call; a caller of ``submit`` does so with :meth:`Runner.stop`.

The one "worker died" rule: a worker process that ends under a call (killed, out of
memory) makes that call raise :class:`WorkerStopped` (``Cancelled`` if it was cancelled or
closed meanwhile); the backend starts a new process for the next call.
:class:`WorkerUnavailable`: no process could be started (among others the one guard check,
:func:`~morph_app.runtime.spawn.require_guard`), the caller may run the work itself.
"""

from __future__ import annotations

import enum
import queue
from collections.abc import Callable
from concurrent.futures import CancelledError, Future
from concurrent.futures import TimeoutError as FutureTimeout
from typing import Any

from ..core.errors import Cancelled, InternalError

__all__ = ["Runner", "InThread", "WorkerStopped", "WorkerUnavailable", "CANCEL", "PROGRESS",
           "bind_placeholders", "POLL_S"]

#: how often a waiting `call` looks at its cancel (seconds)
POLL_S = 0.02


class _Placeholder(enum.Enum):
    CANCEL = "cancel"
    PROGRESS = "progress"


CANCEL = _Placeholder.CANCEL
PROGRESS = _Placeholder.PROGRESS


class WorkerStopped(InternalError):
    """The worker process ended under a call (killed, out of memory): not a bug to report
    but a fact to say; the next call starts a new process."""


class WorkerUnavailable(InternalError):
    """The worker process could not be started (the caller may run the work itself)."""


def bind_placeholders(kwargs: dict, cancel, progress: Callable) -> dict:
    """``kwargs`` with :data:`CANCEL` and :data:`PROGRESS` replaced by ``cancel`` and
    ``progress``."""
    return {name: cancel if value is CANCEL else progress if value is PROGRESS else value
            for name, value in kwargs.items()}


def reporter(progress: Callable[[tuple], Any] | None) -> Callable:
    """The callback ``fn`` gets for :data:`PROGRESS`: its arguments reach ``progress`` as
    one tuple (nothing happens without one)."""
    if progress is None:
        return lambda *_: None
    return lambda *item: progress(item)


class Runner:
    """The interface every backend has (module docstring); subclasses define
    :meth:`submit` and, where they can do more than future-cancelling, :meth:`stop`."""

    name = "runner"

    def submit(self, fn: Callable, args: tuple = (), kwargs: dict | None = None, *,
               cancel=None, progress: Callable[[tuple], Any] | None = None) -> Future:
        """Start ``fn(*args, **kwargs)``; a future of its value.

        Parameters
        ----------
        fn : callable
            A module-level function for a process backend (it is pickled by name).
        args : tuple
        kwargs : dict, optional
            Values :data:`CANCEL` and :data:`PROGRESS` are replaced where ``fn`` runs.
        cancel : CancelToken or object with ``is_set()``, optional
            A ``CancelToken`` is linked to the call's own byte; see the module docstring.
        progress : callable, optional
            ``progress(item)`` for each progress callback (in a thread of the backend).
        """
        raise NotImplementedError

    def stop(self, future: Future) -> None:
        """Cancel one submitted call: a pending one never runs, a running one is told."""
        token = getattr(future, "runtime_cancel", None)
        if token is not None:
            token.set()
        future.cancel()

    def call(self, fn: Callable, args: tuple = (), kwargs: dict | None = None,
             cancel=None, progress: Callable[[tuple], Any] | None = None):
        """Run ``fn(*args, **kwargs)`` and return its value (the arguments of
        :meth:`submit`); progress items reach ``progress`` in this thread.

        Raises
        ------
        Whatever ``fn`` raised; Cancelled once ``cancel`` is set (and ``fn`` noticed, or
        had not started); WorkerStopped / WorkerUnavailable (module docstring).
        """
        inbox: queue.SimpleQueue = queue.SimpleQueue()
        future = self.submit(fn, args, kwargs, cancel=cancel,
                             progress=None if progress is None else inbox.put)
        # a linked token reaches a local kernel by itself; a Dask task, or a cancel that is
        # no token, needs stop()
        polled = cancel is not None
        stopped = False
        try:
            while True:
                try:
                    value = future.result(timeout=POLL_S if polled or progress else None)
                except FutureTimeout:
                    if polled and not stopped and cancel.is_set():
                        self.stop(future)
                        stopped = True
                    _deliver(inbox, progress)
                    continue
                except CancelledError:
                    raise Cancelled(f"cancelled before the {self.name} ran it") from None
                _deliver(inbox, progress)
                return value
        except BaseException:
            if not future.done():
                self.stop(future)
            raise

    def close(self) -> None:
        """End the backend's processes (none start afterwards)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _deliver(inbox: queue.SimpleQueue, progress) -> None:
    while progress is not None:
        try:
            item = inbox.get_nowait()
        except queue.Empty:
            return
        progress(item)


class InThread(Runner):
    """Runs calls right there, in the calling thread (``submit`` returns a finished
    future). The caller's cancel goes to ``fn`` as it is: a ``CancelToken``'s byte is what
    the kernels poll; a plain ``threading.Event`` gets
    :class:`morph_app.core.dp.cancel.CancelFlag`'s watcher, the one place it remains."""

    name = "calling thread"

    def submit(self, fn: Callable, args: tuple = (), kwargs: dict | None = None, *,
               cancel=None, progress: Callable[[tuple], Any] | None = None) -> Future:
        future: Future = Future()
        future.set_running_or_notify_cancel()
        try:
            if cancel is not None and cancel.is_set():
                raise Cancelled("cancelled before it started")
            value = fn(*args, **bind_placeholders(kwargs or {}, cancel, reporter(progress)))
        except BaseException as exc:  # the future carries it to the caller
            if not isinstance(exc, Exception):
                raise
            future.set_exception(exc)
        else:
            future.set_result(value)
        return future

    def call(self, fn: Callable, args: tuple = (), kwargs: dict | None = None,
             cancel=None, progress: Callable[[tuple], Any] | None = None):
        return fn(*args, **bind_placeholders(kwargs or {}, cancel, reporter(progress)))
