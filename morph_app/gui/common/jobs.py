"""The app's job mechanism: newest-wins over the runtime, its outcomes as Qt signals.

Where a job's work runs is :mod:`morph_app.runtime`'s business (a solver process, the job
thread itself; one cancel token, one "worker died" rule): a job body calls the runtime's
``call(fn, args, kwargs, cancel=ctx.cancel, progress=…)`` (see
:func:`morph_app.gui.common.solver_pool.process_body`). This module only orders the jobs and turns
their values, progress and failures into signals delivered in the UI thread.

A :class:`JobRunner` runs one job at a time in a background thread; every job gets an id:

- ``submit(fn, supersede=True)`` (Solve, a settings change, a new curve): a running job is
  cancelled and its result dropped; the new job runs next.
- ``submit(fn, supersede=False)`` (while dragging): the running job finishes and its
  result is shown; the new job waits as the single pending one, replacing an older
  pending job. So results keep coming during a drag, and the last is the final state.

A result is shown only if it is newer than the last shown one and was not superseded.
The job body is a plain function ``fn(ctx)`` of a :class:`JobContext`: it reads
``ctx.cancel`` (a :class:`~morph_app.runtime.CancelToken`, ``threading.Event``'s methods
on the byte the kernels poll, handed to ``match(..., cancel=)`` or to a solver process's
call, where its ``set()`` writes the child's shared byte: one step) and reports
``ctx.progress(item)``, sent to the UI thread in batches about ten times a second.
:meth:`JobRunner.shutdown` (window close) cancels everything and joins the running job for
at most a second. The threads are daemon threads and no ``QThread`` is involved, so a
kernel that overruns its cancel check can delay nothing at exit and cannot abort the app.

A runner's thread waits ``LINGER_S`` for the next job before it ends: a drag submits a job
every few tens of milliseconds, and starting a thread blocks the UI thread until the new
thread runs (about 2 ms, up to 6, on two busy cores).
"""

from __future__ import annotations

import sys
import threading
import time
import traceback
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from PySide6.QtCore import QObject, Signal

from ...core.errors import Cancelled, InputError
from ...runtime.cancel import CancelToken

__all__ = ["JobRunner", "JobContext", "describe_failure", "live_jobs", "LINGER_S"]

LINGER_S = 2.0  # an idle job thread waits this long for the next job, then ends

_LIVE: weakref.WeakSet = weakref.WeakSet()
_LIVE_LOCK = threading.Lock()  # job threads add while a test lists them


def _track(job: _Job) -> None:
    with _LIVE_LOCK:
        _LIVE.add(job)


def live_jobs() -> list[_Job]:
    """Jobs that started and have not finished (tests check none is left behind)."""
    with _LIVE_LOCK:
        jobs = list(_LIVE)
    return [j for j in jobs if j.running]


class JobContext:
    """What a job body gets: the cancel flag and a progress reporter.

    Parameters
    ----------
    job_id : int
    cancel : CancelToken
    report : callable
        ``report(batch)`` sends a list of progress items to the UI thread.
    interval : float
        Seconds between two reports (one queued signal per solver step, each a repaint,
        would flood the UI thread).
    """

    def __init__(self, job_id: int, cancel: CancelToken, report: Callable[[list], None],
                 interval: float = 0.1):
        self.job_id = job_id
        self.cancel = cancel
        self._report = report
        self._interval = interval
        self._batch: list = []
        self._last = 0.0

    @property
    def cancelled(self) -> bool:
        return self.cancel.is_set()

    def check(self) -> None:
        """Raise :class:`Cancelled` once the job was cancelled."""
        if self.cancel.is_set():
            raise Cancelled("cancelled")

    def progress(self, item) -> None:
        self._batch.append(item)
        now = time.perf_counter()
        if now - self._last >= self._interval:
            self.flush()
            self._last = now

    def flush(self) -> None:
        if self._batch:
            batch, self._batch = self._batch, []
            self._report(batch)


@dataclass(eq=False)
class _Job:
    id: int
    fn: Callable[[JobContext], Any]
    cancel: CancelToken = field(default_factory=CancelToken)
    started: bool = False  # handed to the job thread
    finished: threading.Event = field(default_factory=threading.Event)
    announced: bool = False  # the UI thread said it started (else the job thread does)

    @property
    def running(self) -> bool:
        return self.started and not self.finished.is_set()

    def join(self, timeout: float | None = None) -> bool:
        """Wait until the job's body returned; True if it did."""
        return not self.started or self.finished.wait(timeout)


class _Bridge(QObject):
    """Signals emitted from the job thread, delivered queued in the UI thread."""

    started = Signal(int)
    progress = Signal(int, object)
    done = Signal(int, object)
    failed = Signal(int, str, bool)
    idle = Signal(int)  # the id of the job that just finished


class JobRunner(QObject):
    """Runs jobs one at a time, newest wins (see the module docstring).

    The job thread hands itself the pending job as soon as one finishes, so the next solve
    runs while the UI thread draws the last result (a drag's results follow each other at
    the solver's pace, not at solver + drawing).

    Signals
    -------
    sigStarted(int) : a job started.
    sigProgress(int, object) : job id, list of progress items (current job only).
    sigResult(int, object) : job id, what ``fn`` returned (newest shown job only).
    sigFailed(int, str) : job id, message (the newest job only).
    sigCancelled(int) : the newest job was cancelled by :meth:`cancel`.
    sigBusy(bool) : whether a job is running.
    """

    sigStarted = Signal(int)
    sigProgress = Signal(int, object)
    sigResult = Signal(int, object)
    sigFailed = Signal(int, str)
    sigCancelled = Signal(int)
    sigBusy = Signal(bool)

    def __init__(self, name: str = "job", parent: QObject | None = None,
                 progress_interval: float = 0.1,
                 describe: Callable[[BaseException], str] | None = None):
        super().__init__(parent)
        self.name = name
        self.describe = describe or describe_failure
        self.progress_interval = progress_interval
        self._bridge = _Bridge(self)  # dies with the runner, in the UI thread
        self._bridge.started.connect(self._on_started)
        self._bridge.progress.connect(self._on_progress)
        self._bridge.done.connect(self._on_done)
        self._bridge.failed.connect(self._on_failed)
        self._bridge.idle.connect(self._on_idle)
        self._next_id = 1
        # _job, _pending and _thread are shared with the job thread: used under the lock
        self._lock = threading.Lock()
        self._wake = threading.Condition(self._lock)  # a job for the lingering thread
        self._job: _Job | None = None
        self._pending: _Job | None = None
        self._thread: threading.Thread | None = None
        self._closed = False
        self._busy = False        # as the UI thread knows it: until the last outcome arrived
        self._drop_below = 0      # outcomes of older jobs were superseded
        self._started_id = 0      # the job the UI thread last heard start
        self.last_shown_id = 0
        self.latest_id = 0

    @property
    def busy(self) -> bool:
        """A job runs, or its outcome has not reached the UI thread yet."""
        return self._busy

    @property
    def idle(self) -> bool:
        with self._lock:
            return not self._busy and self._pending is None

    def submit(self, fn: Callable[[JobContext], Any], supersede: bool = True) -> int:
        """Queue ``fn``; returns its id (0 after :meth:`shutdown`: nothing runs)."""
        if self._closed:
            return 0
        job = _Job(self._next_id, fn)
        self._next_id += 1
        self.latest_id = job.id
        if supersede:
            self._drop_below = job.id
        with self._lock:
            running = self._job
            start = False
            if running is None:
                self._job = job
                job.started = job.announced = True
                _track(job)
                start = self._thread is None
                if not start:
                    self._wake.notify()  # the idle thread takes it
            else:
                if supersede:
                    running.cancel.set()
                self._pending = job  # replaces an older pending job, which never runs
        if running is None:
            self._announce(job, start)
        return job.id

    def cancel(self) -> None:
        """Stop the running job (at its next cancel check) and drop the pending one."""
        with self._lock:
            self._pending = None
            if self._job is not None:
                self._job.cancel.set()

    def wait(self, timeout_s: float | None = None) -> bool:
        """Join the running job's thread; True if none is left running."""
        with self._lock:
            job = self._job
        return job is None or job.join(timeout_s)

    def shutdown(self, timeout_s: float = 1.0) -> bool:
        """Cancel everything, accept no more jobs, join for at most ``timeout_s``.

        Returns whether the running job stopped in time (a daemon thread left running
        cannot hold the process at exit).
        """
        self._closed = True
        self.cancel()
        with self._lock:
            self._wake.notify_all()  # an idle thread ends now
        return self.wait(timeout_s)

    # -- the job thread ---------------------------------------------------------------
    def _announce(self, job: _Job, start_thread: bool) -> None:
        """In the UI thread: ``job`` is the one the job thread runs now."""
        if not self._busy:
            self._busy = True
            self.sigBusy.emit(True)
        self._on_started(job.id)
        if start_thread:
            # the thread holds the runner weakly while it waits: a runner dropped meanwhile
            # is destroyed in the UI thread, where its QObjects live
            thread = threading.Thread(target=_job_thread, args=(weakref.ref(self),),
                                      name=f"morph-app {self.name}", daemon=True)
            with self._lock:
                self._thread = thread
            thread.start()

    def _take_pending(self) -> _Job | None:
        """In the job thread, after a job: the pending one becomes current (or none)."""
        with self._lock:
            job = None if self._closed else self._pending
            self._pending = None
            self._job = job
            if job is not None:
                job.started = True
                _track(job)
            return job

    # -- outcomes (UI thread) ---------------------------------------------------------
    def _on_started(self, rid: int) -> None:
        self._started_id = rid
        self.sigStarted.emit(rid)

    def _current(self, rid: int) -> bool:
        return rid == self._started_id and rid >= self._drop_below

    def _wanted(self, rid: int) -> bool:
        return not self._closed and rid >= self._drop_below and rid > self.last_shown_id

    def _on_progress(self, rid: int, batch) -> None:
        if self._current(rid) and not self._closed:
            self.sigProgress.emit(rid, batch)

    def _on_done(self, rid: int, value) -> None:
        if self._wanted(rid):
            self.last_shown_id = rid
            self.sigResult.emit(rid, value)

    def _on_failed(self, rid: int, message: str, cancelled: bool) -> None:
        if not self._wanted(rid):
            return
        if cancelled:
            self.sigCancelled.emit(rid)
        else:
            self.sigFailed.emit(rid, message)

    def _on_idle(self, rid: int) -> None:
        with self._lock:
            running = self._job is not None
        if running or not self._busy or rid != self._started_id:
            # a job submitted since runs (or ran: its outcome is still on its way) and
            # reports its own end
            return
        self._busy = False
        self.sigBusy.emit(False)


def _job_thread(ref: weakref.ReferenceType) -> None:
    """A runner's job thread: run its jobs, then wait ``LINGER_S`` for the next one."""
    runner = ref()
    if runner is None:
        return
    lock, wake = runner._lock, runner._wake
    with lock:
        job = runner._job
    try:
        while job is not None:
            bridge = runner._bridge
            if not job.announced:
                bridge.started.emit(job.id)
            ctx = JobContext(job.id, job.cancel, _reporter(bridge, job.id),
                             runner.progress_interval)
            try:
                _run(job, ctx, bridge, runner.describe)
            finally:
                job.finished.set()
            done_id = job.id
            job = runner._take_pending()
            if job is not None:
                continue
            bridge.idle.emit(done_id)
            del bridge, ctx
            with lock:
                if runner._job is None and not runner._closed:
                    del runner  # an idle thread keeps no runner alive
                    wake.wait(LINGER_S)
                    runner = ref()
                    if runner is None:
                        return
                # a job submitted before a shutdown still runs (cancelled): it must finish
                job = runner._job
                if job is None:
                    runner._thread = None  # the next submit starts a new one
    except RuntimeError:
        # the window (and the bridge's C++ object) is gone: nobody is listening
        if job is not None:
            job.finished.set()  # it never counts as running for ever
        with lock:
            if runner is not None:  # bound and alive wherever a signal can raise
                runner._job = runner._pending = None
                runner._thread = None


def _reporter(bridge, job_id: int) -> Callable[[list], None]:
    """A job's ``report(batch)``: its progress items to the UI thread, with its id."""
    def report(batch: list) -> None:
        bridge.progress.emit(job_id, batch)
    return report


def describe_failure(exc: BaseException) -> str:
    """A job's failure in words: the user's mistake or the file system's, else the type."""
    if isinstance(exc, InputError):
        return str(exc)
    if isinstance(exc, OSError):
        where = f"{exc.filename}: " if exc.filename else ""
        return f"{where}{exc.strerror or exc}"
    return f"internal error: {type(exc).__name__}: {exc}"


def _run(job: _Job, ctx: JobContext, bridge: _Bridge,
         describe: Callable[[BaseException], str]) -> None:
    """Run one job body and report exactly one outcome."""
    try:
        value = job.fn(ctx)
    except Cancelled:
        ctx.flush()
        bridge.failed.emit(job.id, "cancelled", True)
    except (InputError, OSError) as exc:  # what a user's input or disk can cause
        bridge.failed.emit(job.id, describe(exc), False)
    except Exception as exc:  # the thread boundary: a bug, reported
        traceback.print_exc(file=sys.stderr)
        bridge.failed.emit(job.id, describe(exc), False)
    else:
        ctx.flush()
        bridge.done.emit(job.id, value)
