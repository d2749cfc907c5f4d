"""The solver worker: solves in a ``QThread`` so the window never waits.

Each request gets an id. :class:`SolveController` runs one job at a time:

- ``submit(request, supersede=True)`` (Solve button, settings change, new curve): a
  running job is cancelled and its result dropped; the new request runs next.
- ``submit(request, supersede=False)`` (while dragging a landmark): the running job is
  left to finish and its result is shown; the request waits as the single pending one,
  replacing any older pending request. So during a drag results keep coming, each for
  the newest state at the time it started, and the last one is the final state.

A result is shown only if it is newer than the last shown one and was not superseded.
Gradient descent reports ``(step, energy)`` through ``match(..., callback=...)`` and
stops at ``match(..., cancel=event)`` (raising :class:`morph_app.Cancelled`).
:meth:`SolveController.shutdown` cancels everything and waits for the threads (window
close).
"""

from __future__ import annotations

import threading
import time
import weakref
from collections.abc import Callable
from dataclasses import replace

import numpy as np
from PySide6.QtCore import QObject, QThread, Signal

from ..core.errors import Cancelled, InputError
from .document import SolveOutput, SolveRequest

__all__ = ["SolveJob", "SolveController", "compute_output", "default_solve", "live_jobs"]

_LIVE: weakref.WeakSet = weakref.WeakSet()
# the last landmark-free comparison solve (curves are immutable: identity is a sound key;
# the curves themselves are kept so an id is never reused for another curve meanwhile)
_BASELINE: dict = {}
_BASELINE_LOCK = threading.Lock()


def live_jobs() -> list[SolveJob]:
    """Solve threads that are still running (tests check none is left behind)."""
    return [j for j in list(_LIVE) if j.isRunning()]


def default_solve(*args, **kwargs):
    """``morph_app.match``, looked up at call time (so tests may swap it)."""
    import morph_app

    return morph_app.match(*args, **kwargs)


def linear_blend(request: SolveRequest, params: np.ndarray, n_frames: int) -> np.ndarray:
    """The naive blend: point k of the source to the target point at the same parameter."""
    a = request.source.sample(params)
    b = request.target.sample(params)
    t = np.linspace(0.0, 1.0, n_frames)[:, None, None]
    return (1.0 - t) * a[None] + t * b[None]


def compute_output(request_id: int, request: SolveRequest, solve_fn: Callable = default_solve,
                   callback: Callable | None = None,
                   cancel: threading.Event | None = None) -> SolveOutput:
    """Solve ``request`` and build everything the views draw (runs in the worker thread)."""
    closed = request.source.closed
    kwargs = request.settings.match_kwargs(closed)
    res = solve_fn(request.source, request.target, landmarks=list(request.landmarks),
                   callback=callback, cancel=cancel, **kwargs)
    frames = np.asarray(res.path(request.n_frames), dtype=float)
    params = np.asarray(res.frame_params, dtype=float)
    out = SolveOutput(request_id=request_id, request=request, result=res, frames=frames,
                      frame_params=params,
                      linear_frames=linear_blend(request, params, request.n_frames))
    if request.with_baseline and request.landmarks:
        if cancel is not None and cancel.is_set():
            raise Cancelled("the solve was cancelled")
        # the comparison without landmarks: a DP solve (fast) on the same grid
        base_kw = dict(kwargs, lam=0.0, landmark_mode="soft")
        if base_kw["method"] != "dp":
            base_kw["method"] = "dp"
        key = (id(request.source), id(request.target), solve_fn, request.n_frames,
               tuple(sorted(base_kw.items())), params.tobytes())
        with _BASELINE_LOCK:
            cached = _BASELINE.get("key") == key and _BASELINE.get("curves") == (
                request.source, request.target)
            if cached:
                out.baseline_result, out.baseline_frames = _BASELINE["value"]
        if not cached:
            # it does not depend on the landmarks: while one is dragged it is solved once
            base = solve_fn(request.source, request.target, landmarks=[], cancel=cancel,
                            **base_kw)
            frames = _frames_at(base, params, request.n_frames)
            out.baseline_result, out.baseline_frames = base, frames
            with _BASELINE_LOCK:
                _BASELINE.update(key=key, curves=(request.source, request.target),
                                 value=(base, frames))
    return out


def _frames_at(res, params: np.ndarray, n_frames: int) -> np.ndarray:
    """``res.path`` resampled at ``params`` if its grid differs (both are source params)."""
    frames = np.asarray(res.path(n_frames), dtype=float)
    own = np.asarray(res.frame_params, dtype=float)
    if own.shape == params.shape and np.allclose(own, params):
        return frames
    out = np.empty((n_frames, len(params), frames.shape[2]))
    for k in range(frames.shape[2]):
        for f in range(n_frames):
            out[f, :, k] = np.interp(params, own, frames[f, :, k])
    return out


def describe_error(exc: BaseException) -> str:
    """A message for the status bar / dialog: the user's mistake in words, else the type."""
    if isinstance(exc, InputError):
        return str(exc)
    if isinstance(exc, NotImplementedError):
        return f"not available yet: {exc}" if str(exc) else "not available yet"
    if isinstance(exc, ImportError):
        return f"this solver is not installed yet ({exc})"
    return f"the solver failed: {type(exc).__name__}: {exc}"


class SolveJob(QThread):
    """One solve in its own thread.

    Signals
    -------
    sigProgress(int, object) : request id, list of (step, energy) since the last report.
    sigDone(int, object) : request id, :class:`SolveOutput`.
    sigFailed(int, str, bool) : request id, message, whether it was cancelled.
    """

    sigProgress = Signal(int, object)
    sigDone = Signal(int, object)
    sigFailed = Signal(int, str, bool)

    def __init__(self, request_id: int, request: SolveRequest, solve_fn: Callable,
                 parent: QObject | None = None):
        super().__init__(parent)
        self.request_id = request_id
        self.request = request
        self.solve_fn = solve_fn
        self.cancel_event = threading.Event()
        self.superseded = False
        self._last_emit = 0.0
        self._steps: list[tuple[int, float]] = []
        _LIVE.add(self)

    def _callback(self, step, energy) -> None:
        # every step is kept, but sent in batches ~10 times a second: one queued signal
        # per gradient step (each a plot repaint) would flood the UI thread
        self._steps.append((int(step), float(energy)))
        # gradient descent runs Python between its kernels and so holds the GIL; a short
        # sleep per step lets the UI thread's many short Python calls (painting) through
        time.sleep(0.001)
        now = time.perf_counter()
        if now - self._last_emit >= 0.1:
            self._flush()
            self._last_emit = now

    def _flush(self) -> None:
        if self._steps:
            batch, self._steps = self._steps, []
            self.sigProgress.emit(self.request_id, batch)

    def run(self) -> None:
        try:
            out = compute_output(self.request_id, self.request, self.solve_fn,
                                 callback=self._callback, cancel=self.cancel_event)
        except Cancelled:
            self._flush()
            self.sigFailed.emit(self.request_id, "solve cancelled", True)
        except Exception as exc:  # reported to the user, never raised in the UI thread
            self.sigFailed.emit(self.request_id, describe_error(exc), False)
        else:
            self._flush()
            self.sigDone.emit(self.request_id, out)


class SolveController(QObject):
    """Runs solve requests one at a time, newest wins (see the module docstring).

    Signals
    -------
    sigStarted(int) : a job for that request id started.
    sigProgress(int, int, float) : request id, step, energy: the latest (current job only).
    sigSteps(int, object) : request id, list of (step, energy) (current job only).
    sigResult(object) : a :class:`SolveOutput` to show.
    sigFailed(int, str) : request id and message (errors of the newest request only).
    sigCancelled(int) : the newest request was cancelled by the user.
    sigBusy(bool) : whether a job is running.
    """

    sigStarted = Signal(int)
    sigProgress = Signal(int, int, float)
    sigSteps = Signal(int, object)
    sigResult = Signal(object)
    sigFailed = Signal(int, str)
    sigCancelled = Signal(int)
    sigBusy = Signal(bool)

    def __init__(self, solve_fn: Callable = default_solve, parent: QObject | None = None):
        super().__init__(parent)
        self.solve_fn = solve_fn
        self._next_id = 1
        self._job: SolveJob | None = None
        self._pending: tuple[int, SolveRequest] | None = None
        self._finished_jobs: list[SolveJob] = []
        self.last_shown_id = 0
        self.latest_id = 0
        # drag requests (supersede=False) solve on at most this many samples, so results
        # keep up with the mouse; the request after the drag uses the full grid
        self.preview_samples: int | None = None
        self.previewing = False  # whether the newest request was a coarse preview

    @property
    def busy(self) -> bool:
        return self._job is not None

    def submit(self, request: SolveRequest, supersede: bool = True) -> int:
        """Queue ``request``; returns its id."""
        rid = self._next_id
        self._next_id += 1
        self.latest_id = rid
        self.previewing = False
        if not supersede and self.preview_samples:
            s = request.settings
            if s.n_samples > self.preview_samples:
                request = replace(request, settings=replace(s, n_samples=self.preview_samples),
                                  with_baseline=False)
                self.previewing = True
        if self._job is None:
            self._start(rid, request)
            return rid
        if supersede:
            self._job.superseded = True
            self._job.cancel_event.set()
        self._pending = (rid, request)
        return rid

    def cancel(self) -> None:
        """Stop the running job (gradient descent stops at its next step) and drop pending."""
        self._pending = None
        if self._job is not None:
            self._job.cancel_event.set()

    def shutdown(self, timeout_ms: int = 30000) -> bool:
        """Cancel everything and wait for the threads; True if all stopped in time."""
        self.cancel()
        ok = True
        for job in [self._job, *self._finished_jobs]:
            if job is not None and not job.wait(timeout_ms):
                ok = False
        self._finished_jobs = [j for j in self._finished_jobs if j.isRunning()]
        return ok

    # -- internals --------------------------------------------------------------------
    def _start(self, rid: int, request: SolveRequest) -> None:
        job = SolveJob(rid, request, self.solve_fn, parent=None)
        job.sigProgress.connect(self._on_progress)
        job.sigDone.connect(self._on_done)
        job.sigFailed.connect(self._on_failed)
        job.finished.connect(lambda j=job: self._on_finished(j))
        self._job = job
        self.sigBusy.emit(True)
        self.sigStarted.emit(rid)
        job.start()

    def _wanted(self, rid: int) -> bool:
        job = self._job
        if job is not None and job.request_id == rid and job.superseded:
            return False
        return rid > self.last_shown_id

    def _on_progress(self, rid: int, batch) -> None:
        if self._job is not None and self._job.request_id == rid and not self._job.superseded:
            self.sigSteps.emit(rid, batch)
            step, energy = batch[-1]
            self.sigProgress.emit(rid, step, energy)

    def _on_done(self, rid: int, output) -> None:
        if self._wanted(rid):
            self.last_shown_id = rid
            self.sigResult.emit(output)

    def _on_failed(self, rid: int, message: str, cancelled: bool) -> None:
        if not self._wanted(rid):
            return
        if cancelled:
            self.sigCancelled.emit(rid)
        else:
            self.sigFailed.emit(rid, message)

    def _on_finished(self, job: SolveJob) -> None:
        job.wait()  # run() has returned; make sure the OS thread is gone before dropping it
        if self._job is job:
            self._job = None
        job.deleteLater()
        if self._pending is not None:
            rid, req = self._pending
            self._pending = None
            self._start(rid, req)
        else:
            self.sigBusy.emit(False)
