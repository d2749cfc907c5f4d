"""Running chunks of independent solves: in this process, on local processes, or on Dask.

One mechanism for every collection job (distance matrices, retrieval, means; re-exported as
:mod:`morph_app.collections.workers`). A *task* is a
module-level function ``task(shared, chunk, cancel) -> list`` returning one result per item
of ``chunk`` in order, or fewer when ``cancel.is_set()`` stopped it early; ``shared`` is sent
to each worker once (pool initializer, or ``Client.scatter``), chunks carry only small items.

* ``jobs=1``: serial, in this process (kernels may use their own threads).
* ``jobs=N``: a ``ProcessPoolExecutor`` on the **spawn** context (numba's threading layer and
  forked processes do not mix), numba limited to one thread in each worker, so N workers
  use N cores.
* ``client=``: a ``dask.distributed.Client``; the same chunks as Dask tasks (everything
  pickles, so it runs on ``LocalCluster(processes=True)`` and on real clusters).

Bounded: chunks are submitted as workers free up (``QUEUED_PER_WORKER`` waiting per worker),
so a job of millions of pairs holds a few futures, not millions; ``jobs`` is at most
``JOBS_PER_CORE`` per core (:func:`max_jobs`). Workers ignore SIGINT (Ctrl-C reaches the
whole process group; the parent cancels and ends them) and end themselves when their parent
is gone (``kill -9``), so no worker or resource tracker outlives a run.

Cancel: local workers share one :class:`~morph_app.runtime.cancel.CancelToken` for the
job (a byte of shared memory handed to each at its start), the byte their kernels poll; a
caller's ``CancelToken`` (the app's jobs) is linked to it while chunks run, so its ``set()``
reaches the kernels in one step; any other ``is_set()`` object is polled every
``POLL_SECONDS`` and then sets it. On Dask a ``distributed.Event`` tells the workers. Each
stops within one solve step (``match`` checks its ``cancel`` often) and hands in the items
it finished, which still go to ``on_chunk`` (so a cache keeps them); after
``DRAIN_SECONDS`` the local worker processes are ended and :class:`~morph_app.Cancelled` is
raised — well within a second of the cancel. Spawned workers import the main script, so a
script needs the usual ``if __name__ == "__main__":`` guard to use ``jobs > 1``; one without
it runs serially with a warning (``main_is_importable``) rather than recursing.
"""

from __future__ import annotations

import math
import os
import time
import uuid
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor
from concurrent.futures import wait as wait_futures
from concurrent.futures.process import BrokenProcessPool
from contextlib import nullcontext
from dataclasses import dataclass

from ..core.errors import Cancelled, InputError, InternalError
from ..core.options import check_int
from .cancel import CancelToken
from .spawn import (
    PARENT_CHECK_SECONDS,
    context,
    ignore_interrupts,
    main_is_importable,
    watch_parent,
)

__all__ = ["WorkerPool", "default_jobs", "check_jobs", "max_jobs", "chunked",
           "main_is_importable", "MAX_JOBS", "POLL_SECONDS", "DRAIN_SECONDS",
           "PARENT_CHECK_SECONDS"]

#: most local worker processes whatever the machine (a bound checked before any starts)
MAX_JOBS = 256
#: local worker processes per core at most (each holds its own interpreter, ~200 MB)
JOBS_PER_CORE = 2
#: chunks waiting in the executor per worker: chunks are submitted as workers free up, so a
#: job of millions of pairs holds a few futures, not millions
QUEUED_PER_WORKER = 2
#: how often the caller's cancel event and finished chunks are polled (seconds)
POLL_SECONDS = 0.05
#: chunks per worker (small chunks balance load and make progress smooth)
CHUNKS_PER_WORKER = 8
#: most items in one chunk
MAX_CHUNK = 16
#: after a cancel, how long running chunks may take to hand in what they finished (seconds);
#: then local workers are ended (their unfinished solves are lost, finished chunks kept)
DRAIN_SECONDS = 0.5
#: how often a Dask worker asks the scheduler whether the job was cancelled (seconds)
_DASK_CANCEL_EVERY = 0.2


def default_jobs() -> int:
    """The cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return max(1, os.cpu_count() or 1)


def check_jobs(jobs, client) -> int:
    """``jobs`` as a worker count (None: all cores); ``client`` and ``jobs`` exclude each other."""
    if client is not None:
        if jobs is not None:
            raise InputError("give either jobs (local processes) or client (a Dask cluster), "
                             "not both")
        if not (hasattr(client, "submit") and hasattr(client, "scatter")):
            raise InputError("client must be a dask.distributed.Client, got "
                             f"{type(client).__name__}")
        return 1
    if jobs is None:
        return default_jobs()
    return check_int("jobs", jobs, 1, max_jobs())


def max_jobs() -> int:
    """The most local worker processes: ``JOBS_PER_CORE`` per core, at most ``MAX_JOBS``."""
    return min(MAX_JOBS, max(2, JOBS_PER_CORE * default_jobs()))


def chunked(items: Sequence, workers: int) -> list[list]:
    """``items`` in consecutive chunks: about ``CHUNKS_PER_WORKER`` per worker."""
    items = list(items)
    if not items:
        return []
    size = min(MAX_CHUNK, max(1, math.ceil(len(items) / (max(workers, 1) * CHUNKS_PER_WORKER))))
    return [items[k:k + size] for k in range(0, len(items), size)]


# -- inside workers --------------------------------------------------------------------------
_SHARED = None
_CANCEL = None


def _single_threaded() -> None:
    # one worker per core: kernels must not spread over the cores again
    try:
        import numba

        numba.set_num_threads(1)
    except (ImportError, ValueError):  # pragma: no cover - numba is a dependency
        pass


def _init_local(shared, cancel: CancelToken, parent: int | None = None) -> None:
    global _SHARED, _CANCEL
    # Ctrl-C reaches the whole process group: the parent handles it (cancel, drain, end
    # the workers); a worker that died of it would break the pool instead. A worker whose
    # parent was killed (SIGKILL, a crash) has no one to report to: it ends itself, so no
    # orphan holds its memory (and the resource tracker then ends too)
    ignore_interrupts()
    if parent is not None:
        watch_parent(parent)
    os.environ["NUMBA_NUM_THREADS"] = "1"
    _single_threaded()
    _SHARED, _CANCEL = shared, cancel


def _run_local(task, chunk):
    return task(_SHARED, chunk, _CANCEL)


class _DaskCancel:
    """``is_set()`` of a named ``distributed.Event``, asked at most every 0.2 s."""

    def __init__(self, name: str):
        self.name = name
        self._event = None
        self._checked = 0.0
        self._set = False

    def is_set(self) -> bool:
        now = time.monotonic()
        if not self._set and now - self._checked >= _DASK_CANCEL_EVERY:
            from distributed import Event

            if self._event is None:
                self._event = Event(self.name)
            self._set = bool(self._event.is_set())
            self._checked = now
        return self._set


def _run_dask(task, shared, chunk, cancel_name):
    _single_threaded()
    return task(shared, chunk, _DaskCancel(cancel_name))


# -- the caller's side -----------------------------------------------------------------------
@dataclass
class _Pending:
    chunk: list
    future: object


class WorkerPool:
    """Workers for one collection job; use as a context manager, call :meth:`run`.

    Parameters
    ----------
    shared : picklable object
        Sent to each worker once.
    jobs : int
        Local worker processes (1: serial in this process). Ignored with ``client``.
    client : dask.distributed.Client, optional
    """

    def __init__(self, shared, *, jobs: int = 1, client=None):
        self.shared = shared
        self.jobs = int(jobs)
        self.client = client
        self._executor = None
        self._mp_cancel = None
        self._dask_shared = None
        self._cancel_name = None

    @property
    def workers(self) -> int:
        """How many chunks can run at once (for chunk sizing)."""
        if self.client is not None:
            try:
                info = self.client.scheduler_info()
                return max(1, sum(w.get("nthreads", 1) for w in info["workers"].values()))
            except (KeyError, AttributeError, OSError):
                return 1
        return self.jobs

    def __enter__(self) -> WorkerPool:
        if self.client is not None:
            from distributed import Event

            self._cancel_name = f"morph-app-cancel-{uuid.uuid4().hex}"
            Event(self._cancel_name, client=self.client).clear()
            self._dask_shared = self.client.scatter([self.shared], broadcast=True)[0]
        elif self.jobs > 1 and not main_is_importable():
            warnings.warn('the main script has no `if __name__ == "__main__":` guard, which '
                          "worker processes need: running serially (add the guard to use "
                          f"{self.jobs} processes)", RuntimeWarning, stacklevel=4)
            self.jobs = 1
        elif self.jobs > 1:
            ctx = context()
            self._mp_cancel = CancelToken.shared(ctx)  # the byte the workers' kernels poll
            self._executor = ProcessPoolExecutor(
                max_workers=self.jobs, mp_context=ctx, initializer=_init_local,
                initargs=(self.shared, self._mp_cancel, os.getpid()))
        return self

    def __exit__(self, *exc) -> None:
        if self._executor is not None:
            self._mp_cancel.set()  # whatever still runs stops at its next check
            self._stop_workers()
            self._executor.shutdown(wait=True, cancel_futures=True)
            self._executor = None
        if self._dask_shared is not None:
            self.client.cancel([self._dask_shared])
            self._dask_shared = None

    def _stop_workers(self) -> None:
        """End the worker processes now: idle after a finished job, or no longer wanted after
        a cancel or an error; waiting for each interpreter to tear down costs seconds."""
        # the executor's own dict and manager thread: shutdown(wait=False) drops the
        # executor's references, and a later shutdown(wait=True) then joins nothing
        table = getattr(self._executor, "_processes", None) or {}
        manager = getattr(self._executor, "_executor_manager_thread", None)
        processes = list(table.values())
        self._executor.shutdown(wait=False, cancel_futures=True)
        for proc in processes:
            if proc.is_alive():
                proc.terminate()
        if manager is not None:
            manager.join(timeout=5.0)
        for proc in {*processes, *table.values()}:  # none left unreaped behind us
            proc.join(timeout=5.0)

    def run(self, task: Callable, items: Sequence, *, on_chunk: Callable[[list, list], None],
            cancel=None) -> None:
        """Run ``task`` over ``items`` in chunks; ``on_chunk(chunk, results)`` as each ends.

        ``on_chunk`` runs in the calling thread, in completion order, also for the items a
        cancelled chunk finished. Raises :class:`Cancelled` once ``cancel`` is set.
        """
        chunks = chunked(items, self.workers)
        if self.client is not None:
            self._run_dask(task, chunks, on_chunk, cancel)
        elif self._executor is not None:
            self._run_local(task, chunks, on_chunk, cancel)
        else:
            for chunk in chunks:
                if cancel is not None and cancel.is_set():
                    raise Cancelled("the collection job was cancelled")
                results = task(self.shared, chunk, cancel)
                if results:
                    on_chunk(chunk[:len(results)], results)
                if len(results) < len(chunk):
                    raise Cancelled("the collection job was cancelled")

    # -- local processes ---------------------------------------------------------------------
    def _run_local(self, task, chunks, on_chunk, cancel) -> None:
        waiting = iter(chunks)
        pending: dict = {}

        def top_up() -> None:
            # submitted as workers free up: a few chunks queued per worker, never all
            while len(pending) < self.jobs * QUEUED_PER_WORKER:
                chunk = next(waiting, None)
                if chunk is None:
                    return
                pending[self._executor.submit(_run_local, task, chunk)] = chunk

        top_up()
        linked = isinstance(cancel, CancelToken)
        try:
            # a caller's token sets the workers' byte itself: one step to their kernels
            with cancel.linked(self._mp_cancel.flag) if linked else nullcontext():
                while pending:
                    if cancel is not None and cancel.is_set():
                        self._mp_cancel.set()
                        for fut in pending:
                            fut.cancel()
                        self._drain_local(pending, on_chunk)
                        raise Cancelled("the collection job was cancelled")
                    done, _ = wait_futures(list(pending), timeout=POLL_SECONDS,
                                           return_when=FIRST_COMPLETED)
                    short = False
                    for fut in done:
                        chunk = pending.pop(fut)
                        results = fut.result()
                        if results:
                            on_chunk(chunk[:len(results)], results)
                        short = short or len(results) < len(chunk)
                    if short:  # its workers saw the cancel before this loop did
                        self._mp_cancel.set()
                        for fut in pending:
                            fut.cancel()
                        self._drain_local(pending, on_chunk)
                        raise Cancelled("the collection job was cancelled")
                    top_up()
        except BrokenProcessPool as exc:
            raise InternalError(
                f"a collection worker process died ({exc}): a script that uses jobs > 1 "
                "needs the guard `if __name__ == \"__main__\":` around its work (workers "
                "import it), or the machine ran out of memory") from None
        except BaseException:
            self._mp_cancel.set()
            for fut in pending:
                fut.cancel()
            raise

    @staticmethod
    def _drain_local(pending, on_chunk) -> None:
        """Collect what running chunks finished before they saw the cancel."""
        wait_futures(list(pending), timeout=DRAIN_SECONDS)
        for fut, chunk in pending.items():
            if not fut.done() or fut.cancelled() or fut.exception() is not None:
                continue
            results = fut.result()
            if results:
                on_chunk(chunk[:len(results)], results)
        pending.clear()

    # -- Dask --------------------------------------------------------------------------------
    def _run_dask(self, task, chunks, on_chunk, cancel) -> None:
        from distributed import Event

        client = self.client
        waiting = iter(chunks)
        pending: list[_Pending] = []
        most = self.workers * QUEUED_PER_WORKER

        def top_up() -> None:
            while len(pending) < most:
                chunk = next(waiting, None)
                if chunk is None:
                    return
                pending.append(_Pending(chunk, client.submit(
                    _run_dask, task, self._dask_shared, chunk, self._cancel_name,
                    pure=False)))

        top_up()
        try:
            while pending:
                if cancel is not None and cancel.is_set():
                    Event(self._cancel_name, client=client).set()
                    waiting = [p for p in pending if p.future.status == "pending"]
                    client.cancel([p.future for p in waiting])
                    self._drain_dask(pending, on_chunk)
                    raise Cancelled("the collection job was cancelled")
                still = []
                for item in pending:
                    if item.future.done():
                        results = item.future.result()
                        if results:
                            on_chunk(item.chunk[:len(results)], results)
                    else:
                        still.append(item)
                if len(still) == len(pending):
                    time.sleep(POLL_SECONDS)
                pending[:] = still
                top_up()
        except BaseException:
            Event(self._cancel_name, client=client).set()
            client.cancel([p.future for p in pending])
            raise

    @staticmethod
    def _drain_dask(pending, on_chunk) -> None:
        deadline = time.monotonic() + DRAIN_SECONDS
        for item in pending:
            while not item.future.done() and time.monotonic() < deadline:
                time.sleep(POLL_SECONDS)
            if item.future.status == "finished":
                results = item.future.result()
                if results:
                    on_chunk(item.chunk[:len(results)], results)
        pending.clear()
