"""Preparing the solvers in the background while the window is already shown.

:class:`SolverWarmUp` starts the app's solve process (:mod:`morph_app.gui.common.solver_pool`)
and waits in a daemon thread until it has loaded the kernels of a first solve of the
document's kind of curves (:func:`morph_app.runtime.warmup_first.warm_first_solve`); the
scheduler holds the solve requests made meanwhile and runs the newest then. On an empty
numba cache (the first run after installing) the child compiles them, seconds of CPU
instead of the tens that every kernel takes, none of it holding the window's GIL; then the
background process compiles the rest (first what a first solve needs besides its DP: the
crossing check, the closed geodesic and the rotation search's path integrals; for closed
curves it starts at once, beside the solve process). Once it is ready, the window's process loads
every kernel from the cache it filled (under a second: exports and playback compute
frames here) and settles the heap (:func:`morph_app.gui.common.heap.settle_heap`). With solver
processes off it compiles in a throwaway child instead (a
:class:`~morph_app.runtime.worker.WarmWorker` of the runtime, spawned, closed once it is
done and killed at once when the window closes) and loads here, as before.
"""

from __future__ import annotations

import sys
import threading
import time
import traceback
from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QObject, QTimer, Signal
from PySide6.QtWidgets import QLabel, QStatusBar

from ...runtime.worker import WarmWorker
from .heap import settle_heap

__all__ = ["SolverWarmUp", "PREPARING_TEXT", "STARTING_TEXT", "REST_TEXT", "PreparingNote",
           "preparing_label"]

STARTING_TEXT = "starting the solvers…"
PREPARING_TEXT = "preparing solvers (first run only)…"
REST_TEXT = "preparing the audit and the other solvers (first run only)…"


class PreparingNote(QLabel):
    """The status bar's note while the solvers start (requests wait meanwhile): "starting
    the solvers…" (about a second), or "preparing solvers (first run only)…" once the
    numba cache is found empty (the kernels compile: tens of seconds)."""

    def set_preparing(self, on: bool) -> None:
        if on:
            self.setText(STARTING_TEXT)
        self.setVisible(bool(on))

    def set_compiling(self) -> None:
        self.setText(PREPARING_TEXT)

    def set_rest(self, on: bool) -> None:
        """After the first solve's kernels on an empty cache: the rest still compiles (the
        landmark audit and suggestions wait for it); off once every kernel is loaded."""
        if on:
            self.setText(REST_TEXT)
        self.setVisible(bool(on))


def preparing_label(status_bar: QStatusBar) -> PreparingNote:
    """The status bar's :class:`PreparingNote`, hidden until the solvers start."""
    label = PreparingNote(STARTING_TEXT)
    label.setVisible(False)
    status_bar.addPermanentWidget(label)
    return label


class _Bridge(QObject):
    done = Signal(float, bool)
    compiling = Signal()
    loaded = Signal()


class SolverWarmUp(QObject):
    """Loads (or first compiles) the numba kernels off the UI thread.

    Signals
    -------
    sigCompiling() : the numba cache is empty: the kernels compile now (before sigDone).
    sigDone(float, bool) : the first solve can run: seconds it took, whether the cache was
        empty (kernels compiled).
    sigLoaded() : every kernel is loaded, in the solver processes and here (after sigDone).
    """

    sigCompiling = Signal()
    sigDone = Signal(float, bool)
    sigLoaded = Signal()

    def __init__(self, parent: QObject | None = None, warm_up: Callable[[], Any] | None = None,
                 cache_is_cold: Callable[[], bool] | None = None,
                 first_kind: Callable[[], str] | None = None,
                 compile_child: Callable[[], Any] | None = None):
        """``warm_up`` and ``cache_is_cold`` replace the core's (tests); ``first_kind()``
        says which curves the first solve will have, "open" (the default) or "closed"
        (called in the warm-up thread, as the solve process starts). ``compile_child``, a
        module-level function, replaces what the throwaway compile child runs (tests; by
        default :func:`morph_app.runtime.warmup.warm_up`, and no child runs when ``warm_up``
        is replaced without it)."""
        super().__init__(parent)
        self._warm_fn = warm_up
        self._cold_fn = cache_is_cold
        self._child_fn = compile_child
        self._first_kind = first_kind or (lambda: "open")
        self._bridge = _Bridge()
        self._bridge.done.connect(self._on_done)
        self._bridge.compiling.connect(self._on_compiling)
        self._bridge.loaded.connect(self._on_loaded)
        self._thread: threading.Thread | None = None
        self._child: WarmWorker | None = None  # the compile child (solver processes off)
        self._child_lock = threading.Lock()
        self._stopped = threading.Event()
        self.done = False     # the first solve can run
        self.loaded = False   # every kernel is loaded (in the processes and here)
        self.cold: bool | None = None  # known once the thread has looked at the cache

    def start(self) -> None:
        """Begin in the background (once), at the next turn of the event loop: a document
        opened right after this call (``morph-app FILE``) decides which kernels go first."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="morph-app warm-up",
                                            daemon=True)
            QTimer.singleShot(0, self, self._begin)

    def _begin(self) -> None:
        if not self._stopped.is_set() and self._thread is not None:
            self._thread.start()

    def stop(self) -> None:
        """Window close: end the child compiler, if any, and forget the result (the daemon
        thread is not joined: a kernel load cannot be interrupted and holds nothing)."""
        with self._child_lock:
            self._stopped.set()
            child = self._child
        if child is not None:
            child.close()  # one still compiling is killed at once (and reaped: ms)

    def _run(self) -> None:
        started = time.perf_counter()
        try:
            rest = self._prepare()
        except Exception:  # the thread boundary: a bug, reported
            # the solves still run (compiling on their first call): never hold them forever
            traceback.print_exc(file=sys.stderr)
            rest = None
        if self._stopped.is_set():
            return
        if not self._emit(self._bridge.done, time.perf_counter() - started, bool(self.cold)):
            return
        try:
            if rest is not None:
                rest()
        except Exception:  # the thread boundary: a bug, reported
            traceback.print_exc(file=sys.stderr)
        if not self._stopped.is_set():
            self._emit(self._bridge.loaded)

    @staticmethod
    def _emit(signal, *args) -> bool:
        try:
            signal.emit(*args)
        except RuntimeError:
            return False  # the window (and the bridge's C++ object) is gone
        return True

    def _prepare(self) -> Callable[[], None] | None:
        """Make the first solve possible; returns what loads the rest (after sigDone)."""
        from ...core.errors import InternalError
        from ...runtime import warmup
        from . import solver_pool

        proc = None if self._warm_fn else solver_pool.solver_process(solver_pool.SOLVE)
        if proc is not None:
            kind = proc.warm = self._first_kind()
            background = solver_pool.solver_process(solver_pool.BACKGROUND)

            def compiling():
                self._bridge.compiling.emit()
                if kind == "closed":
                    # the closed geodesic and the rotation search's integrals compile
                    # beside the DP, on the other core: 23 s to a first result instead of
                    # 38 (an open solve needs little besides its DP: there the second
                    # compiler only competes for the cores, 24 s instead of 18)
                    self._start_quietly(background)

            try:
                info = proc.wait_warm(cancel=self._stopped, on_compiling=compiling)
            except InternalError:  # it could not start, or died: compile here instead
                solver_pool.disable()
            else:
                self.cold = bool(info and info.cold)
                return lambda: self._load_rest(background)
        self.cold = (self._cold_fn or warmup.cache_is_cold)()
        if self.cold:
            self._bridge.compiling.emit()
        if self.cold and (self._warm_fn is None or self._child_fn is not None):
            self._compile_in_child(self._child_fn or warmup.warm_up)
        if not self._stopped.is_set():
            (self._warm_fn or warmup.warm_up)()  # from the cache the child filled
        return None

    def _compile_in_child(self, fn: Callable[[], Any]) -> None:
        """Run ``fn`` (which fills the numba cache) in a spawned child of the runtime and
        wait for it; :meth:`stop` kills it at once. A child that cannot start or dies leaves
        the compiling to this process's warm-up."""
        with self._child_lock:
            if self._stopped.is_set():
                return
            child = self._child = WarmWorker("warm-up compiler")
        try:
            child.call(fn, cancel=self._stopped)
        except Exception:  # closed meanwhile, no child, or it failed (its
            pass           # traceback is on stderr): the warm-up here compiles instead
        finally:
            child.close()

    @staticmethod
    def _start_quietly(proc) -> None:
        if proc is None:
            return
        try:
            proc.start()
        except Exception:  # its first job reports it and runs in a thread
            pass

    def _load_rest(self, background) -> None:
        """After the first solve's kernels: the background process compiles (or loads)
        every kernel; then this process loads them from the cache it filled."""
        from ...core.errors import InternalError
        from ...runtime import warmup

        if background is not None and not self._stopped.is_set():
            try:
                background.wait_warm(cancel=self._stopped)
            except InternalError:
                pass  # its first job says so and runs in a thread
        if not self._stopped.is_set():
            warmup.warm_up()

    def _on_compiling(self) -> None:
        if not self._stopped.is_set() and not self.done:
            self.sigCompiling.emit()

    def _on_done(self, seconds: float, cold: bool) -> None:
        if self._stopped.is_set():
            return
        self.done = True
        self.sigDone.emit(seconds, cold)

    def _on_loaded(self) -> None:
        if self._stopped.is_set():
            return
        self.loaded = True
        settle_heap()
        self.sigLoaded.emit()
