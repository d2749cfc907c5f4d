"""Running chunks of independent solves: in this process, on local processes, or on Dask.

One mechanism for every collection job (distance matrices, retrieval, means). A *task* is a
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

The chunks run on one backend of the runtime's one interface
(:mod:`morph_app.runtime.runner`): ``InThread`` (``jobs=1``), ``LocalPool`` (``jobs=N``)
or ``DaskPool`` (``client=``), each chunk one ``submit(_run_chunk, …, cancel=cancel)``; the
loop below is the same for all three.

Cancel: a local worker's chunk reads a byte of the pool's shared memory, the byte its
kernels poll; a caller's ``CancelToken`` (the app's jobs) is linked to it, so its ``set()``
reaches the kernels in one step; any other ``is_set()`` object is looked at every
``POLL_SECONDS`` and then sets the chunks' bytes (``stop``). On Dask a named
``distributed.Event`` is set, which each task's token asks at its checks. Each chunk stops
within one solve step (``match`` checks its ``cancel`` often) and hands in the items it
finished, which still go to ``on_chunk`` (so a cache keeps them); after ``DRAIN_SECONDS``
the local worker processes are ended and :class:`~morph_app.Cancelled` is raised — well
within a second of the cancel. Spawned workers import the main script, so a script needs the
usual ``if __name__ == "__main__":`` guard to use ``jobs > 1``; one without it (the one guard
check, :func:`~morph_app.runtime.spawn.require_guard`) runs serially with a warning rather
than recursing.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future
from concurrent.futures import wait as wait_futures

from ..core.errors import Cancelled, InputError, InternalError
from ..core.options import check_int
from .cancel import CancelToken
from .pools import FROM_INITIALIZER, DaskPool, LocalPool
from .runner import CANCEL, InThread, Runner, WorkerStopped, WorkerUnavailable
from .spawn import PARENT_CHECK_SECONDS, main_is_importable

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
def _keep(shared):
    """A local pool worker's initializer: ``shared`` arrives once, with the process."""
    return shared


def _run_chunk(task, shared, chunk, cancel):
    return task(shared, chunk, cancel)


# -- the caller's side -----------------------------------------------------------------------
class WorkerPool:
    """Workers for one collection job; use as a context manager, call :meth:`run`.

    Parameters
    ----------
    shared : picklable object
        Sent to each worker once.
    jobs : int
        Local worker processes (1: serial in this process). Ignored with ``client``.
    client : dask.distributed.Client, optional

    Attributes
    ----------
    runner : Runner
        The backend the chunks run on (:mod:`morph_app.runtime.runner`): ``InThread``,
        ``LocalPool`` or ``DaskPool``, set by ``__enter__``.
    """

    def __init__(self, shared, *, jobs: int = 1, client=None):
        self.shared = shared
        self.jobs = int(jobs)
        self.client = client
        self.runner: Runner | None = None
        self._shared_arg = shared
        self._dask_shared = None

    @property
    def _executor(self) -> LocalPool | None:
        """The local processes' backend (None when serial or on Dask)."""
        return self.runner if isinstance(self.runner, LocalPool) else None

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
            self.runner = DaskPool(self.client, name="collection task")
            self._dask_shared = self.client.scatter([self.shared], broadcast=True)[0]
            self._shared_arg = self._dask_shared
            return self
        if self.jobs > 1:
            try:
                self.runner = LocalPool(self.jobs, name="collection worker",
                                        initializer=_keep, initargs=(self.shared,))
                self._shared_arg = FROM_INITIALIZER
                return self
            except WorkerUnavailable:  # the one guard check said no
                warnings.warn('the main script has no `if __name__ == "__main__":` guard, '
                              "which worker processes need: running serially (add the guard "
                              f"to use {self.jobs} processes)", RuntimeWarning, stacklevel=4)
                self.jobs = 1
        self.runner = InThread()
        self._shared_arg = self.shared
        return self

    def __exit__(self, *exc) -> None:
        if self.runner is not None:
            self.runner.close()
        if self._dask_shared is not None:
            self.client.cancel([self._dask_shared])
            self._dask_shared = None

    def run(self, task: Callable, items: Sequence, *, on_chunk: Callable[[list, list], None],
            cancel=None) -> None:
        """Run ``task`` over ``items`` in chunks; ``on_chunk(chunk, results)`` as each ends.

        ``on_chunk`` runs in the calling thread, in completion order, also for the items a
        cancelled chunk finished. Raises :class:`Cancelled` once ``cancel`` is set.
        """
        runner = self.runner
        if runner is None:
            raise InternalError("WorkerPool.run outside its `with` block")
        chunks = chunked(items, self.workers)
        if cancel is None and not isinstance(runner, InThread):
            cancel = CancelToken()  # one for the job: its chunks share one Dask event
        waiting = iter(chunks)
        pending: dict[Future, list] = {}
        # serial: one chunk at a time, the cancel looked at before each
        most = 1 if isinstance(runner, InThread) else self.workers * QUEUED_PER_WORKER

        def top_up() -> None:
            # submitted as workers free up: a few chunks queued per worker, never all
            while len(pending) < most:
                chunk = next(waiting, None)
                if chunk is None:
                    return
                pending[runner.submit(_run_chunk, (task, self._shared_arg, chunk),
                                      {"cancel": CANCEL}, cancel=cancel)] = chunk

        def stop_all() -> None:
            for fut in pending:
                runner.stop(fut)

        try:
            top_up()
            while pending:
                if cancel is not None and cancel.is_set():
                    stop_all()
                    self._drain(pending, on_chunk)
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
                    stop_all()
                    self._drain(pending, on_chunk)
                    raise Cancelled("the collection job was cancelled")
                top_up()
        except WorkerStopped as exc:
            stop_all()
            raise WorkerStopped(
                f"{exc}: a script that uses jobs > 1 needs the guard "
                "`if __name__ == \"__main__\":` around its work (workers import it), or the "
                "machine ran out of memory") from None
        except BaseException:
            stop_all()
            raise

    @staticmethod
    def _drain(pending: dict, on_chunk) -> None:
        """Collect what running chunks finished before they saw the cancel."""
        wait_futures(list(pending), timeout=DRAIN_SECONDS)
        for fut, chunk in pending.items():
            if not fut.done() or fut.cancelled() or fut.exception() is not None:
                continue
            results = fut.result()
            if results:
                on_chunk(chunk[:len(results)], results)
        pending.clear()
