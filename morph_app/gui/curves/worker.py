"""The solver worker: solve requests on the app's one :class:`~morph_app.gui.common.jobs.JobRunner`.

:class:`SolveController` adds what is particular to solves: coarse previews while the user
drags (``submit(request, supersede=False)``), gradient-descent progress as
``(step, energy)`` pairs, and the landmark-free comparison cache. The latest-wins, cancel
and shutdown rules are the runner's (see :mod:`morph_app.gui.common.jobs`).
"""

from __future__ import annotations

import time
from collections.abc import Callable

from PySide6.QtCore import QObject, Signal

from ...model.curves.solve import (
    ComparisonCache,
    SolveRequest,
    compute_output,
    default_solve,
    describe_error,
    preview_request,
    solve_in_process,
)
from ..common import solver_pool
from ..common.jobs import JobContext, JobRunner, live_jobs

__all__ = ["SolveController", "live_jobs"]


class SolveController(QObject):
    """Runs solve requests one at a time, newest wins.

    Signals
    -------
    sigStarted(int) : a job for that request id started.
    sigProgress(int, int, float) : request id, step, energy: the latest (current job only).
    sigSteps(int, object) : request id, list of (step, energy) (current job only).
    sigResult(object) : a :class:`~morph_app.model.curves.solve.SolveOutput` to show.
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
        self.cache = ComparisonCache()
        self.runner = JobRunner("solve", parent=self, describe=describe_error)
        # drag requests (supersede=False) solve on at most this many samples, so results
        # keep up with the mouse; the request after the drag uses the full grid
        self.preview_samples: int | None = None
        self.previewing = False  # whether the newest request was a coarse preview
        r = self.runner
        r.sigStarted.connect(self.sigStarted)
        r.sigBusy.connect(self.sigBusy)
        r.sigProgress.connect(self._on_progress)
        r.sigResult.connect(lambda _rid, out: self.sigResult.emit(out))
        r.sigFailed.connect(self.sigFailed)
        r.sigCancelled.connect(self.sigCancelled)

    @property
    def busy(self) -> bool:
        return self.runner.busy

    @property
    def latest_id(self) -> int:
        return self.runner.latest_id

    def submit(self, request: SolveRequest, supersede: bool = True) -> int:
        """Queue ``request``; returns its request id."""
        if not supersede and self.preview_samples:
            request = preview_request(request, self.preview_samples)
        self.previewing = request.preview
        solve_fn, cache = self.solve_fn, self.cache

        def in_thread(ctx: JobContext):
            def callback(step, energy):
                ctx.progress((int(step), float(energy)))
                # gradient descent runs Python between its kernels and so holds the GIL; a
                # short sleep per step lets the UI thread's many short calls through
                time.sleep(0.001)

            return compute_output(ctx.job_id, request, solve_fn, callback=callback,
                                  cancel=ctx.cancel, cache=cache)

        if solve_fn is not default_solve:  # a replaced solver (tests) runs in the thread
            return self.runner.submit(in_thread, supersede=supersede)
        # the app's solver process: its Python never holds the window's GIL (the thread
        # above when processes are off or cannot start)
        remote = solver_pool.process_body(
            solver_pool.SOLVE, solve_in_process, (0, request),
            {"callback": solver_pool.PROGRESS, "cancel": solver_pool.CANCEL},
            progress=lambda ctx, item: ctx.progress((int(item[0]), float(item[1]))),
            local=in_thread)
        return self.runner.submit(lambda ctx: _numbered(remote(ctx), ctx.job_id),
                                  supersede=supersede)

    def cancel(self) -> None:
        """Stop the running solve (within the core's cancel latency) and drop the pending."""
        self.runner.cancel()

    def shutdown(self, timeout_s: float = 1.0) -> bool:
        """Cancel everything and join the solve thread for at most ``timeout_s`` (a solve
        in the solver process that overruns its cancel check is then stopped with it)."""
        if self.runner.shutdown(timeout_s):
            return True
        solver_pool.abort(solver_pool.SOLVE)
        return self.runner.wait(timeout_s)

    def _on_progress(self, rid: int, batch) -> None:
        self.sigSteps.emit(rid, batch)
        step, energy = batch[-1]
        self.sigProgress.emit(rid, step, energy)


def _numbered(out, job_id: int):
    """The output with the job's id (the process solved it before the id was known)."""
    out.request_id = job_id
    return out
