"""The app's solver processes: warm workers that load every numba kernel once.

A solve runs Python between its numba kernels (wrappers, geodesic frames, gradient steps).
In a thread that Python holds the window's GIL, and on two cores the operating system may
also preempt the solver thread while it holds it: ``bench_gui.py``'s 1 ms probe measured
UI-thread stalls of 70-190 ms in which the UI thread ran for a quarter of the time
(docs/design.md §5). A :class:`SolverProcess` is a
:class:`~morph_app.runtime.worker.WarmWorker` (a spawned child over a ``multiprocessing``
pipe, cancelled through a shared byte its kernels read) whose initializer loads, or on an
empty cache compiles, the kernels before it says it is ready; see :mod:`morph_app.runtime`
for calls, cancel, progress and the "worker died" rule.

Nothing here imports Qt: the GUI owns the processes' lifetime
(:mod:`morph_app.gui.common.solver_pool`).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..runtime.worker import (
    CANCEL,
    PROGRESS,
    WarmWorker,
    WorkerStopped,
    WorkerUnavailable,
    bind_placeholders,
)

__all__ = ["SolverProcess", "ReadyInfo", "ProcessUnavailable", "SolverStopped", "CANCEL",
           "PROGRESS", "bind_placeholders"]

#: the child process could not be started (the caller may run the work itself)
ProcessUnavailable = WorkerUnavailable


class SolverStopped(WorkerStopped):
    """The solver's child process ended under a call (killed, out of memory): not a bug to
    report but a fact to say; the next call starts a new child."""


@dataclass(frozen=True)
class ReadyInfo:
    """The child's first message: how long loading the kernels took, and whether the numba
    cache was empty (then they were compiled, tens of seconds of CPU)."""

    seconds: float
    cold: bool


def _check_warm(warm: bool | str) -> None:
    if warm is True or warm is False:
        return
    from ..runtime.warmup_first import FIRST_SOLVE_KINDS

    if warm not in FIRST_SOLVE_KINDS:
        raise ValueError(f"warm must be True, False or one of {FIRST_SOLVE_KINDS}, "
                         f"got {warm!r}")


def warm_child(notify: Callable[[str, Any], None], warm: bool | str) -> ReadyInfo:
    """The solver process's initializer: load (or compile) the kernels ``warm`` names.

    ``warm``: False (none), True (every kernel) or "open"/"closed" (only those of a first
    solve of that kind: :func:`morph_app.runtime.warmup_first.warm_first_solve`). Says
    ``notify("compiling")`` first when the numba cache is empty.
    """
    started = time.perf_counter()
    cold = False
    if warm:
        from ..runtime import warmup

        cold = warmup.cache_is_cold()
        if cold:  # the window says so while the kernels compile (tens of seconds)
            notify("compiling", None)
        from ..runtime import warmup_first

        if warm is True:
            # what a first solve needs besides its own DP (the solve process compiles that
            # meanwhile), in the order it needs them (a closed solve's geodesic, then the
            # frames' crossing check), then the rest
            warmup_first.warm_closed_extras()
            warmup_first.warm_crossings()
            warmup.warm_up()
        else:
            if cold:  # the buffered DP fill until the background has the fused one cached
                from ..core.dp import kernel_tier

                kernel_tier.enter_quick()
            warmup_first.warm_first_solve(warm)
    return ReadyInfo(time.perf_counter() - started, cold)


class SolverProcess(WarmWorker):
    """One child process that has the solvers' kernels loaded (see the module docstring).

    Parameters
    ----------
    name : str
        For messages.
    warm : bool or {"open", "closed"}
        Load (or compile) every numba kernel before the first call (True), none (False),
        or only those of a first solve of curves of that kind (the others load, or
        compile, on their first call; the app's solve process, see
        :mod:`morph_app.gui.common.solver_warmup`). May be changed before :meth:`start`.
    """

    def __init__(self, name: str = "solver", warm: bool | str = True):
        super().__init__(name, initializer=warm_child)
        self.warm = warm
        self.compiling = False  # the child said its numba cache was empty (it compiles)

    def _prepare_start(self) -> None:
        _check_warm(self.warm)
        self.initargs = (self.warm,)
        self.compiling = False  # this child has not said so yet

    def _on_notice(self, kind: str, payload) -> None:
        if kind == "compiling":
            self.compiling = True

    @property
    def ready_info(self) -> ReadyInfo | None:
        """Set once the child has loaded its kernels."""
        return self.ready_value

    def wait_warm(self, timeout: float | None = None,
                  cancel: threading.Event | None = None,
                  on_compiling: Callable[[], Any] | None = None) -> ReadyInfo | None:
        """Start the child if needed and wait until it has loaded its kernels (the runtime's
        ``wait_ready``, with the child's :class:`ReadyInfo` and its "compiling" notice).

        Returns its :class:`ReadyInfo`, or None if ``timeout`` passed, ``cancel`` was set
        or the process was closed meanwhile. ``on_compiling()`` is called (in this
        thread) as soon as the child finds its numba cache empty, before it compiles.

        Raises
        ------
        InternalError
            The child died while warming up (ProcessUnavailable: it could not start).
        """
        def notice(kind, _payload):
            if kind == "compiling" and on_compiling is not None:
                on_compiling()

        if not super().wait_ready(timeout, cancel, notice):
            return None
        return self.ready_value

    def _stopped_error(self, exitcode: int | None) -> SolverStopped:
        return SolverStopped(f"the solver stopped (restarted; the {self.name} process "
                             f"ended with exit code {exitcode}, the next solve starts a "
                             "new one)")
