"""Many independent calls at once: spawned local processes, or a Dask client.

Both are backends of the runtime's one interface (:mod:`morph_app.runtime.runner`:
``submit``, ``call``, ``stop``, ``close``):

- :class:`LocalPool`: a ``ProcessPoolExecutor`` on the spawn context. Its shared memory
  holds one cancel byte per call in flight (:data:`SLOTS` of them, handed to each worker
  at its start): a call's :data:`~morph_app.runtime.runner.CANCEL` is a
  :class:`~morph_app.runtime.cancel.CancelToken` on its byte, and the caller's token is
  linked to it, so a ``set()`` reaches the worker's kernel in one step. Progress items come
  back over one ``multiprocessing`` queue. A worker that dies breaks the executor: the
  calls then running raise :class:`~morph_app.runtime.runner.WorkerStopped` and the next
  ``submit`` starts a new executor (the one "worker died" rule).
- :class:`DaskPool`: ``client.submit``. A Dask worker shares no memory with the caller: a
  call's cancel is a named ``distributed.Event``, which :meth:`DaskPool.stop` sets, and
  the task's token is a :class:`DaskCancelToken` whose ``is_set()`` asks that event at
  most every :data:`DASK_CANCEL_EVERY` seconds and then writes its own byte, the one its
  kernels poll (no watcher thread: a cancel reaches the task at its next check, between
  kernels and solve steps). Progress items come back over a ``distributed.Queue``. A task
  whose worker died (``KilledWorker``, after Dask's own retries) raises ``WorkerStopped``.

Workers ignore SIGINT and end themselves when their parent is gone
(:mod:`morph_app.runtime.spawn`); local workers' numba kernels use one thread each, so N
workers use N cores.
"""

from __future__ import annotations

import enum
import itertools
import os
import threading
import time
import uuid
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

import numpy as np

from ..core.errors import Cancelled
from .cancel import CancelToken, TaggedFuture
from .runner import Runner, WorkerStopped, WorkerUnavailable, bind_placeholders
from .spawn import context, ignore_interrupts, require_guard, watch_parent

__all__ = ["LocalPool", "DaskPool", "DaskCancelToken", "FROM_INITIALIZER", "SLOTS",
           "DASK_CANCEL_EVERY"]

#: cancel bytes of a local pool: calls in flight at most (more wait for a free byte)
SLOTS = 1024
#: how often a Dask task asks the scheduler whether its call was cancelled (seconds)
DASK_CANCEL_EVERY = 0.2


class _Marker(enum.Enum):
    FROM_INITIALIZER = "from-initializer"


#: an argument a local pool's worker replaces with what its initializer returned (data sent
#: to each worker once, not with every call)
FROM_INITIALIZER = _Marker.FROM_INITIALIZER


def single_threaded(environment: bool = False) -> None:
    """In a worker: numba kernels run on one thread (one worker per core); with
    ``environment`` also for the processes it starts."""
    if environment:
        os.environ["NUMBA_NUM_THREADS"] = "1"
    try:
        import numba

        numba.set_num_threads(1)
    except (ImportError, ValueError):  # pragma: no cover - numba is a dependency
        pass


class _Progress:
    """Progress items of calls in flight, by call number, handed on in order; a call's
    future is settled once its value *and* every item it sent arrived."""

    def __init__(self):
        self._lock = threading.Lock()
        self._callbacks: dict[int, Callable] = {}
        self._seen: dict[int, int] = {}
        self._ending: dict[int, tuple[int, Callable[[], None]]] = {}

    def add(self, number: int, progress: Callable | None) -> None:
        with self._lock:
            if progress is not None:
                self._callbacks[number] = progress
            self._seen[number] = 0

    def item(self, number: int, item: tuple) -> None:
        with self._lock:
            callback = self._callbacks.get(number)
            self._seen[number] = self._seen.get(number, 0) + 1
            ending = self._ending.get(number)
            complete = ending is not None and self._seen[number] >= ending[0]
        if callback is not None:
            callback(item)
        if complete:
            self._finish(number)

    def end(self, number: int, sent: int, settle: Callable[[], None]) -> None:
        """``settle()`` once ``sent`` items of call ``number`` were handed on."""
        with self._lock:
            self._ending[number] = (sent, settle)
            complete = self._seen.get(number, 0) >= sent
        if complete:
            self._finish(number)

    def drop(self, number: int) -> None:
        with self._lock:
            self._callbacks.pop(number, None)
            self._seen.pop(number, None)
            self._ending.pop(number, None)

    def _finish(self, number: int) -> None:
        with self._lock:
            ending = self._ending.pop(number, None)
            self._callbacks.pop(number, None)
            self._seen.pop(number, None)
        if ending is not None:
            ending[1]()


# -- local processes: inside a worker -----------------------------------------------------------
_BYTES: np.ndarray | None = None
_QUEUE = None
_INIT_VALUE = None


def _init_local(raw, progress_queue, parent: int, one_thread: bool, initializer,
                initargs: tuple) -> None:
    global _BYTES, _QUEUE, _INIT_VALUE
    # Ctrl-C reaches the whole process group: the parent handles it (cancel, end the
    # workers); a worker whose parent was killed ends itself, so no orphan holds memory
    ignore_interrupts()
    watch_parent(parent)
    if one_thread:
        single_threaded(environment=True)
    _BYTES = np.frombuffer(raw, dtype=np.uint8)
    _QUEUE = progress_queue
    _INIT_VALUE = initializer(*initargs) if initializer is not None else None


def _local_call(fn, args: tuple, kwargs: dict, slot: int, number: int, report: bool):
    """Run one call in a pool worker; ``(value, progress items sent)``."""
    assert _BYTES is not None  # set by _init_local in every worker
    token = CancelToken(_BYTES[slot:slot + 1])
    sent = [0]

    def progress(*item):
        if report:
            _QUEUE.put((number, item))
            sent[0] += 1

    args = tuple(_INIT_VALUE if a is FROM_INITIALIZER else a for a in args)
    value = fn(*args, **bind_placeholders(kwargs, token, progress))
    return value, sent[0]


# -- local processes: the caller's side ---------------------------------------------------------
class LocalPool(Runner):
    """Spawned worker processes for independent calls (module docstring).

    Parameters
    ----------
    jobs : int
        Worker processes.
    name : str
        For messages.
    initializer : callable, optional
        A module-level ``initializer(*initargs)`` run once in each worker; its value
        replaces :data:`FROM_INITIALIZER` in a call's arguments there.
    initargs : tuple
    single_threaded : bool
        Limit each worker's numba kernels to one thread.

    Raises
    ------
    WorkerUnavailable
        The main script has no ``if __name__ == "__main__":`` guard
        (:func:`~morph_app.runtime.spawn.require_guard`).
    """

    def __init__(self, jobs: int, *, name: str = "pool worker",
                 initializer: Callable | None = None, initargs: tuple = (),
                 single_threaded: bool = True):
        require_guard(name)
        self.name = name
        self.jobs = int(jobs)
        ctx = context()
        self._raw = ctx.RawArray("B", SLOTS)
        self._bytes = np.frombuffer(self._raw, dtype=np.uint8)
        self._queue = ctx.SimpleQueue()
        self._initargs = (self._raw, self._queue, os.getpid(), bool(single_threaded),
                          initializer, tuple(initargs))
        self._lock = threading.Lock()
        self._slot_free = threading.Condition(self._lock)
        self._free = list(range(SLOTS - 1, -1, -1))
        self._numbers = itertools.count(1)
        self._progress = _Progress()
        self._executor: ProcessPoolExecutor | None = None
        self._closed = False
        self._reader: threading.Thread | None = None
        self.starts = 0  # executors started so far (a test reads it after a crash)

    @property
    def processes(self) -> list:
        """The worker processes running now."""
        table = getattr(self._executor, "_processes", None) or {}
        return list(table.values())

    def _executor_locked(self) -> ProcessPoolExecutor:
        broken = self._executor is not None and getattr(self._executor, "_broken", False)
        if self._executor is None or broken:
            if broken and self._executor is not None:
                # the one "worker died" rule: a new executor for the next call
                self._executor.shutdown(wait=False, cancel_futures=True)
            try:
                self._executor = ProcessPoolExecutor(
                    max_workers=self.jobs, mp_context=context(), initializer=_init_local,
                    initargs=self._initargs)
            except OSError as exc:
                raise WorkerUnavailable(f"cannot start the {self.name} processes: {exc}") \
                    from exc
            self.starts += 1
        return self._executor

    def _start_reader_locked(self) -> None:
        if self._reader is None:
            self._reader = threading.Thread(target=self._read_progress, daemon=True,
                                            name=f"morph-app {self.name} progress")
            self._reader.start()

    def _read_progress(self) -> None:
        # looks, never blocks on an empty queue: close() needs to write nothing (a worker
        # ended while writing may hold the queue's lock)
        while not self._closed:
            try:
                if self._queue.empty():
                    time.sleep(0.02)
                    continue
                message = self._queue.get()
            except (EOFError, OSError):
                return
            self._progress.item(*message)

    def submit(self, fn: Callable, args: tuple = (), kwargs: dict | None = None, *,
               cancel=None, progress: Callable[[tuple], Any] | None = None) -> Future:
        with self._lock:
            if self._closed:
                raise Cancelled(f"the {self.name} pool was closed")
            while not self._free:
                self._slot_free.wait()
            slot = self._free.pop()
            self._bytes[slot] = 0
            number = next(self._numbers)
            executor = self._executor_locked()
            if progress is not None:
                self._start_reader_locked()
        flag = self._bytes[slot:slot + 1]
        linked = isinstance(cancel, CancelToken)
        if linked:
            cancel.link(flag)  # its set() writes the worker's byte: one step
        elif cancel is not None and cancel.is_set():
            flag[0] = 1
        self._progress.add(number, progress)
        outer = TaggedFuture()
        outer.runtime_cancel = CancelToken(flag)  # what stop() sets
        outer.set_running_or_notify_cancel()

        def release():
            if linked:
                cancel.unlink(flag)
            with self._lock:
                self._free.append(slot)
                self._slot_free.notify()

        def settle(inner: Future) -> None:
            try:
                value, sent = inner.result()
            except BaseException as exc:  # handed to the caller
                self._progress.drop(number)
                error = self._translate(exc, flag)  # before the byte serves another call
                release()
                outer.set_exception(error)
                return

            def done():
                release()
                outer.set_result(value)

            self._progress.end(number, sent, done)

        try:
            inner = executor.submit(_local_call, fn, tuple(args), dict(kwargs or {}), slot,
                                    number, progress is not None)
        except BrokenProcessPool as exc:
            self._progress.drop(number)
            error = self._translate(exc, flag)
            release()
            outer.set_exception(error)
            return outer
        outer.runtime_inner = inner
        inner.add_done_callback(settle)
        return outer

    def _translate(self, exc: BaseException, flag) -> BaseException:
        from concurrent.futures import CancelledError

        if isinstance(exc, CancelledError):
            return Cancelled(f"cancelled before a {self.name} ran it")
        if isinstance(exc, BrokenProcessPool):
            if flag[0] or self._closed:
                return Cancelled(f"cancelled (the {self.name} processes were stopped)")
            return WorkerStopped(f"a {self.name} process died ({exc}); the next call starts "
                                 "new ones")
        return exc

    def stop(self, future: Future) -> None:
        token = getattr(future, "runtime_cancel", None)
        if token is not None:
            token.flag[0] = 1  # the running call's kernels stop at their next check
        inner = getattr(future, "runtime_inner", None)
        if inner is not None:
            inner.cancel()  # a pending one never runs

    def close(self) -> None:
        """End the worker processes now (a running call stops at once: idle after a
        finished job, no longer wanted after a cancel or an error; waiting for each
        interpreter to tear down would cost seconds)."""
        with self._lock:
            self._closed = True
            executor, self._executor = self._executor, None
            self._bytes[:] = 1  # whatever still runs stops at its next check
        if executor is not None:
            _end_executor(executor)
        if self._reader is not None:
            self._reader.join(timeout=5.0)
            self._reader = None


def _end_executor(executor: ProcessPoolExecutor) -> None:
    # the executor's own dict and manager thread: shutdown(wait=False) drops the executor's
    # references, and a later shutdown(wait=True) then joins nothing
    table = getattr(executor, "_processes", None) or {}
    manager = getattr(executor, "_executor_manager_thread", None)
    processes = list(table.values())
    executor.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        if proc.is_alive():
            proc.terminate()
    if manager is not None:
        manager.join(timeout=5.0)
    for proc in {*processes, *table.values()}:  # none left unreaped behind us
        proc.join(timeout=5.0)
    executor.shutdown(wait=True, cancel_futures=True)


# -- Dask --------------------------------------------------------------------------------------
class DaskCancelToken(CancelToken):
    """A Dask task's cancel: ``is_set()`` asks the named ``distributed.Event`` (at most
    every :data:`DASK_CANCEL_EVERY` seconds) and, once it is set, writes this token's own
    byte, the one its kernels poll (handed to them as it is: no watcher thread)."""

    def __init__(self, name: str):
        super().__init__()
        self.name = name
        self._dask_event: Any = None  # a distributed.Event once asked
        self._checked = -float("inf")

    def is_set(self) -> bool:
        if self.flag[0]:
            return True
        now = time.monotonic()
        if now - self._checked >= DASK_CANCEL_EVERY:
            self._checked = now
            from distributed import Event

            if self._dask_event is None:
                self._dask_event = Event(self.name)
            if self._dask_event.is_set():
                self.set()
        return bool(self.flag[0])

    def __reduce__(self):
        return DaskCancelToken, (self.name,)


def _dask_call(fn, args: tuple, kwargs: dict, cancel_name: str, queue_name: str | None,
               number: int, one_thread: bool):
    """Run one call on a Dask worker; ``(value, progress items sent)``."""
    if one_thread:
        single_threaded()
    token = DaskCancelToken(cancel_name)
    if token.is_set():
        raise Cancelled("cancelled before it started")
    sent = [0]
    queue = None
    if queue_name is not None:
        from distributed import Queue

        queue = Queue(queue_name)

    def progress(*item):
        if queue is not None:
            queue.put((number, item))
            sent[0] += 1

    value = fn(*args, **bind_placeholders(kwargs, token, progress))
    return value, sent[0]


class DaskPool(Runner):
    """Calls as tasks of a ``dask.distributed`` client (module docstring).

    Parameters
    ----------
    client : distributed.Client
    name : str
        For messages.
    single_threaded : bool
        Limit the numba kernels of each task to one thread (a Dask worker runs a task per
        thread it has).
    """

    def __init__(self, client, *, name: str = "Dask task", single_threaded: bool = True):
        self.client = client
        self.name = name
        self._one_thread = bool(single_threaded)
        self._key = uuid.uuid4().hex
        self._numbers = itertools.count(1)
        self._progress = _Progress()
        self._queue_name = f"morph-app-progress-{self._key}"
        self._reader: threading.Thread | None = None
        self._closed = threading.Event()
        self._lock = threading.Lock()
        self._names: dict[int, tuple[object, str]] = {}  # id(cancel) → (cancel, event)

    def _cancel_name(self, cancel) -> str:
        """One event per cancel object (every chunk of a job shares its token's)."""
        if cancel is None:
            return f"morph-app-cancel-{self._key}-{next(self._numbers)}"
        with self._lock:
            known = self._names.get(id(cancel))
            if known is None or known[0] is not cancel:
                known = self._names[id(cancel)] = (
                    cancel, f"morph-app-cancel-{self._key}-{next(self._numbers)}")
            return known[1]

    def submit(self, fn: Callable, args: tuple = (), kwargs: dict | None = None, *,
               cancel=None, progress: Callable[[tuple], Any] | None = None) -> Future:
        from distributed import Event

        if self._closed.is_set():
            raise Cancelled(f"the {self.name} pool was closed")
        name = self._cancel_name(cancel)
        number = next(self._numbers)
        if cancel is not None and cancel.is_set():
            Event(name, client=self.client).set()
        if progress is not None:
            self._start_reader()
        self._progress.add(number, progress)
        outer = TaggedFuture()
        outer.runtime_cancel_name = name
        outer.set_running_or_notify_cancel()
        inner = self.client.submit(
            _dask_call, fn, tuple(args), dict(kwargs or {}), name,
            self._queue_name if progress is not None else None, number, self._one_thread,
            pure=False)
        outer.runtime_inner = inner

        def settle(done) -> None:
            try:
                value, sent = done.result()
            except BaseException as exc:  # handed to the caller
                self._progress.drop(number)
                outer.set_exception(self._translate(exc))
                return
            self._progress.end(number, sent, lambda: outer.set_result(value))

        inner.add_done_callback(settle)
        return outer

    def _translate(self, exc: BaseException) -> BaseException:
        from concurrent.futures import CancelledError

        if isinstance(exc, CancelledError) or type(exc).__name__ == "FutureCancelledError":
            return Cancelled(f"cancelled before a {self.name} ran it")
        if type(exc).__name__ == "KilledWorker":
            return WorkerStopped(f"the worker of a {self.name} died ({exc})")
        return exc

    def _start_reader(self) -> None:
        with self._lock:
            if self._reader is not None:
                return
            self._reader = threading.Thread(target=self._read_progress, daemon=True,
                                            name=f"morph-app {self.name} progress")
            self._reader.start()

    def _read_progress(self) -> None:
        from distributed import Queue

        queue = Queue(self._queue_name, client=self.client)
        while not self._closed.wait(0.05):
            try:
                messages = queue.get(batch=True)  # what is there now (never waits)
            except Exception:  # the client went away: nothing to read
                if self.client.status != "running":
                    return
                continue
            for message in messages:
                self._progress.item(*message)

    def stop(self, future: Future) -> None:
        from distributed import Event

        # a running task sees it at its next check and hands in what it finished; one that
        # has not started raises Cancelled as it starts (a client-side cancel would drop
        # the running one's partial results: Dask calls a running task "pending" too)
        name = getattr(future, "runtime_cancel_name", None)
        if name is not None:
            Event(name, client=self.client).set()

    def close(self) -> None:
        self._closed.set()
        if self._reader is not None:
            self._reader.join(timeout=5.0)
            self._reader = None
