"""Preparing the solvers in the background while the window is already shown.

:class:`SolverWarmUp` starts the app's solver process (:mod:`morph_app.gui.solver_pool`)
and waits in a daemon thread until it has loaded every numba kernel; on an empty numba
cache (the first run after installing) the child compiles them, tens of seconds of CPU,
none of it holding the window's GIL. Then it loads the kernels in this process too, from
the cache the child filled (under a second: exports and playback compute frames here),
starts the background process, and settles the heap
(:func:`morph_app.gui.heap.settle_heap`). The scheduler
holds the solve requests made meanwhile and runs the newest then. With solver processes
off it compiles in a throwaway child instead and loads here, as before.
"""

from __future__ import annotations

import subprocess
import sys
import threading
import time
import traceback
from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QObject, Signal
from PySide6.QtWidgets import QLabel, QStatusBar

from .heap import settle_heap

__all__ = ["SolverWarmUp", "PREPARING_TEXT", "STARTING_TEXT", "PreparingNote",
           "preparing_label"]

STARTING_TEXT = "starting the solvers…"
PREPARING_TEXT = "preparing solvers (first run only)…"
_CHILD = "from morph_app.core.warmup import warm_up; warm_up()"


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


def preparing_label(status_bar: QStatusBar) -> PreparingNote:
    """The status bar's :class:`PreparingNote`, hidden until the solvers start."""
    label = PreparingNote(STARTING_TEXT)
    label.setVisible(False)
    status_bar.addPermanentWidget(label)
    return label


class _Bridge(QObject):
    done = Signal(float, bool)
    compiling = Signal()


class SolverWarmUp(QObject):
    """Loads (or first compiles) the numba kernels off the UI thread.

    Signals
    -------
    sigCompiling() : the numba cache is empty: the kernels compile now (before sigDone).
    sigDone(float, bool) : seconds it took, whether the cache was empty (kernels compiled).
    """

    sigCompiling = Signal()
    sigDone = Signal(float, bool)

    def __init__(self, parent: QObject | None = None, warm_up: Callable[[], Any] | None = None,
                 cache_is_cold: Callable[[], bool] | None = None):
        """``warm_up`` and ``cache_is_cold`` replace the core's (tests)."""
        super().__init__(parent)
        self._warm_fn = warm_up
        self._cold_fn = cache_is_cold
        self._bridge = _Bridge()
        self._bridge.done.connect(self._on_done)
        self._bridge.compiling.connect(self._on_compiling)
        self._thread: threading.Thread | None = None
        self._child: subprocess.Popen | None = None
        self._stopped = threading.Event()
        self.done = False
        self.cold: bool | None = None  # known once the thread has looked at the cache

    def start(self) -> None:
        """Begin in the background (once)."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="morph-app warm-up",
                                            daemon=True)
            self._thread.start()

    def stop(self) -> None:
        """Window close: end the child compiler, if any, and forget the result (the daemon
        thread is not joined: a kernel load cannot be interrupted and holds nothing)."""
        self._stopped.set()
        child = self._child
        if child is not None and child.poll() is None:
            child.kill()

    def _run(self) -> None:
        started = time.perf_counter()
        try:
            self._prepare()
        except Exception:  # noqa: BLE001 - the thread boundary: a bug, reported
            # the solves still run (compiling on their first call): never hold them forever
            traceback.print_exc(file=sys.stderr)
        if self._stopped.is_set():
            return
        try:
            self._bridge.done.emit(time.perf_counter() - started, bool(self.cold))
        except RuntimeError:
            pass  # the window (and the bridge's C++ object) is gone

    def _prepare(self) -> None:
        from ..core import warmup
        from ..core.errors import InternalError
        from . import solver_pool

        proc = None if self._warm_fn else solver_pool.solver_process(solver_pool.SOLVE)
        if proc is not None:
            try:
                info = proc.wait_ready(cancel=self._stopped,
                                       on_compiling=self._bridge.compiling.emit)
            except InternalError:  # it could not start, or died: compile here instead
                solver_pool.disable()
            else:
                self.cold = bool(info and info.cold)
                if not self._stopped.is_set():
                    warmup.warm_up()  # from the cache the child filled
                    background = solver_pool.solver_process(solver_pool.BACKGROUND)
                    if background is not None:
                        background.start()
                return
        self.cold = (self._cold_fn or warmup.cache_is_cold)()
        if self.cold:
            self._bridge.compiling.emit()
        if self.cold and self._warm_fn is None and not self._stopped.is_set():
            try:
                self._child = subprocess.Popen([sys.executable, "-c", _CHILD],
                                               stdout=subprocess.DEVNULL,
                                               stderr=subprocess.DEVNULL)
                if self._stopped.is_set():  # closed while it started
                    self._child.kill()
                self._child.wait()
            except OSError:
                pass  # no child process: the warm-up below compiles here instead
        if not self._stopped.is_set():
            (self._warm_fn or warmup.warm_up)()  # from the cache the child filled

    def _on_compiling(self) -> None:
        if not self._stopped.is_set() and not self.done:
            self.sigCompiling.emit()

    def _on_done(self, seconds: float, cold: bool) -> None:
        if self._stopped.is_set():
            return
        self.done = True
        settle_heap()
        self.sigDone.emit(seconds, cold)
