"""The app's solver processes: one for solves, one for the jobs that follow them.

Solves, landmark audits, suggestions and motion blends run in pre-warmed child processes
(:mod:`morph_app.model.solver_process`, :class:`~morph_app.runtime.worker.WarmWorker`s), so
their Python never holds the window's GIL; a job thread of the
:class:`~morph_app.gui.common.jobs.JobRunner` only waits for the answer. A job body calls the
runtime's one interface, ``call(fn, args, kwargs, cancel=, progress=)``, on the process or,
when processes are off, on :class:`~morph_app.runtime.runner.InThread`; a process that died
under a job fails that job (``WorkerStopped``: "the solver stopped") and the next job starts
a new one: the runtime's one rule.
Two processes, so that an audit after a solve never delays the next drag preview.

``MORPH_APP_SOLVER_PROCESS=0`` runs the jobs in threads of the window's process instead
(as when a child cannot be started: then the first job says so on stderr and falls back).
"""

from __future__ import annotations

import atexit
import os
import sys
import threading
import time
from collections.abc import Callable
from typing import TypeVar

from ...model.solver_process import CANCEL, PROGRESS, ProcessUnavailable, SolverProcess
from ...runtime.runner import InThread
from .jobs import JobContext

__all__ = ["SOLVE", "BACKGROUND", "enabled", "solver_process", "process_body", "abort", "disable",
           "shutdown_all",
           "CANCEL", "PROGRESS"]

SOLVE = "solve"            # the solves the views show (drag previews included)
BACKGROUND = "background"  # audits, suggestions, motion blends
_ENV = "MORPH_APP_SOLVER_PROCESS"

_lock = threading.Lock()
_processes: dict[str, SolverProcess] = {}
_unavailable = False


_T = TypeVar("_T")

def enabled() -> bool:
    """Whether jobs run in solver processes (not switched off, and they can start)."""
    return not _unavailable and os.environ.get(_ENV, "1") != "0"


def disable() -> None:
    """Run jobs in threads from now on (a process could not start or died warming up)."""
    global _unavailable
    _unavailable = True


def solver_process(name: str) -> SolverProcess | None:
    """The named process (started by its first call), or None when processes are off."""
    if not enabled():
        return None
    with _lock:
        proc = _processes.get(name)
        if proc is None:
            proc = _processes[name] = SolverProcess(name)
        return proc


def process_body(name: str, fn: Callable[..., _T], args: tuple = (),
                 kwargs: dict | None = None,
                 progress: Callable[[JobContext, tuple], None] | None = None,
                 local: Callable[[JobContext], _T] | None = None
                 ) -> Callable[[JobContext], _T]:
    """A job body that runs ``fn(*args, **kwargs)`` in the named process.

    ``kwargs`` may hold :data:`CANCEL` and :data:`PROGRESS`; ``progress(ctx, item)``
    receives each progress item. If processes are off or cannot start, the body runs
    ``local(ctx)`` instead, by default ``fn`` in the job thread with the job's cancel flag
    and progress.
    """
    def run_on(runner, ctx: JobContext):
        # the runtime's one interface, whichever backend it is
        return runner.call(fn, args, kwargs, cancel=ctx.cancel,
                           progress=(lambda item: progress(ctx, item)) if progress else None)

    def in_thread(ctx: JobContext):
        return local(ctx) if local is not None else run_on(InThread(), ctx)

    def body(ctx: JobContext) -> _T:
        proc = solver_process(name)
        if proc is None:
            return in_thread(ctx)
        try:
            return run_on(proc, ctx)
        except ProcessUnavailable as exc:
            disable()
            print(f"morph-app: {exc}; solving in the window's process instead",
                  file=sys.stderr)
            return in_thread(ctx)

    return body


def abort(name: str) -> bool:
    """Kill the named process if it is running a job (see :meth:`SolverProcess.abort`)."""
    with _lock:
        proc = _processes.get(name)
    return proc.abort() if proc is not None else False


def shutdown_all(timeout_s: float = 1.0) -> None:
    """Stop every solver process, for good (at exit): all are asked at once, then each is
    waited for (and killed after ``timeout_s``)."""
    with _lock:
        procs = list(_processes.values())
    for proc in procs:
        proc.request_stop()
    deadline = time.monotonic() + timeout_s  # one wait for all of them, not one each
    for proc in procs:
        proc.close(max(deadline - time.monotonic(), 0.0))


atexit.register(shutdown_all, 0.5)
