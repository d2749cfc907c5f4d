"""GUI responsiveness: results per second while dragging, event-loop blocking, cold start.

Run by hand (``python benchmarks/bench_gui.py``); it prints a table. Targets (issues 5,
15): ≥ 30 results/s dragging a landmark on N = 200 open curves with auto re-solve, no
event-loop block over 50 ms during a solve (DP, gradient descent, closed curves), a shown
window under 3 s from launch, with the numba cache as it is and with an empty one (then
the solvers compile in the background behind a "preparing solvers" note).

The in-process measures start after the solvers are prepared, as the app's background
warm-up leaves them (:class:`morph_app.gui.common.solver_warmup.SolverWarmUp`: the solver
processes started and warm, the heap settled).

The drag is simulated at 120 mouse moves per second through the canvas's interaction
generators (the same path a real drag takes after pyqtgraph's event handling); the
block probe is a 1 ms ``QTimer`` whose largest gap between firings is the longest time
the UI thread could not react.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("MORPH_APP_NO_SETTINGS", "1")

import numpy as np

_WARM = []


def _app():
    from morph_app.gui.app import make_app

    app = make_app()
    if not _WARM:  # what the app's background warm-up does before the first solve
        from morph_app.gui.common.solver_warmup import SolverWarmUp

        warm = SolverWarmUp()
        warm.start()
        while not warm.done:
            app.processEvents()
            time.sleep(0.005)
        from morph_app.gui.common import solver_pool

        background = solver_pool.solver_process(solver_pool.BACKGROUND)
        if background is not None:
            background.wait_warm()
        _WARM.append(warm)
    return app


def _window(**settings):
    from morph_app.examples import load_example
    from morph_app.gui.main_window import MainWindow
    from morph_app.model.curves import edits

    win = MainWindow()
    win.ask_unsaved = lambda: "discard"
    win.show()
    p = load_example("fig3-elastic")  # 200-point open curves
    win.push(edits.change_settings(win.doc, **settings))
    win.push(edits.set_curve(win.doc, "source", p.source))
    win.push(edits.set_curve(win.doc, "target", p.target))
    win.push(edits.add_landmark(win.doc, 0.5, 0.5))
    _wait_idle(win)
    win.canvas.fit_view()
    return win, p


def _wait_idle(win, timeout=60.0):
    app = _app()
    t0 = time.perf_counter()
    while (not win.scheduler.idle) and \
            time.perf_counter() - t0 < timeout:
        app.processEvents()
        time.sleep(0.001)


@dataclass(frozen=True)
class DragFigures:
    """A simulated drag: results shown per second, and seconds from the release to the
    final (full-grid) result on screen."""

    rate: float
    release_to_final_s: float


def drag_rate(duration_s=3.0, moves_per_s=120.0, preview_samples="app",
              **settings) -> DragFigures:
    """Results shown per second while a landmark's target marker is dragged.

    ``preview_samples``: the grid used during the drag ("app": the app's default, None:
    the full grid throughout).
    """
    from morph_app.model.curves.mouse import MouseEvent

    app = _app()
    win, p = _window(**settings)
    if preview_samples != "app":
        win.controller.preview_samples = preview_samples
    tgt = p.target
    shown = []
    win.controller.sigResult.connect(
        lambda o: shown.append((time.perf_counter(), o.request.preview)))
    disp = win.canvas.dispatcher
    win.canvas.set_tool("edit")
    disp.press(MouseEvent("press", tuple(tgt.sample([0.5])[0])))
    t0 = time.perf_counter()
    k = 0
    while time.perf_counter() - t0 < duration_s:
        k += 1
        s = 0.5 + 0.25 * np.sin(2 * np.pi * k / (moves_per_s * 1.5))
        disp.move(MouseEvent("move", tuple(tgt.sample([s])[0])))
        t_next = t0 + k / moves_per_s
        while time.perf_counter() < t_next:
            app.processEvents()
            time.sleep(0.0005)
    t1 = time.perf_counter()
    disp.release(MouseEvent("release", tuple(tgt.sample([s])[0])))
    n = sum(1 for t, _prev in shown if t0 <= t <= t1)
    _wait_idle(win)
    final = [t for t, prev in shown if t > t1 and not prev]
    win.close()
    return DragFigures(n / (t1 - t0), (final[-1] - t1) if final else float("nan"))


def _settle(seconds):
    """Process events for ``seconds``."""
    app = _app()
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        app.processEvents()
        time.sleep(0.001)


def longest_block(example="hands-fingertips", repeats=3, after_s=0.5, **settings):
    """Largest gap (ms) between firings of a 1 ms QTimer from Solve until ``after_s`` past
    the result: the solve, the result's handling and painting, and the landmark audit that
    starts after it. Each repeat starts from a settled window (no audit running)."""
    from morph_app.gui.main_window import MainWindow
    from morph_app.model.curves import edits

    app = _app()
    win = MainWindow()
    win.ask_unsaved = lambda: "discard"
    win.show()
    win.open_example(example)
    win.push(edits.change_settings(win.doc, auto_solve=False, **settings))
    _wait_idle(win)
    probe = _BlockProbe()
    worst = 0.0
    for _ in range(repeats):
        _wait_idle(win)
        while win.audit.runner.busy:
            app.processEvents()
        _settle(0.1)
        win.solve()
        probe.start()
        while win.controller.busy:
            app.processEvents()
        _settle(after_s)
        worst = max(worst, probe.stop())
    win.close()
    return worst


class _BlockProbe:
    """A 1 ms QTimer; ``worst_ms`` is the largest gap between two of its firings."""

    def __init__(self):
        from PySide6.QtCore import QTimer

        self.gaps = []
        self._last = time.perf_counter()
        self._timer = QTimer()
        self._timer.setInterval(1)
        self._timer.timeout.connect(self._fire)

    def _fire(self):
        now = time.perf_counter()
        self.gaps.append(now - self._last)
        self._last = now

    def start(self):
        self.gaps.clear()
        self._last = time.perf_counter()
        self._timer.start()

    def stop(self) -> float:
        self._timer.stop()
        return 1000.0 * max(self.gaps, default=0.0)


def longest_block_export(fmt="gif", n_frames=60, repeats=2):
    """Largest UI-thread gap (ms) while the export job renders and encodes the geodesic of
    the hands example (the export dialog's job, on its own runner)."""
    import tempfile

    from morph_app.gui.common.jobs import JobRunner
    from morph_app.gui.curves.export_dialog import ExportOptions, export_job
    from morph_app.gui.main_window import MainWindow

    app = _app()
    win = MainWindow()
    win.ask_unsaved = lambda: "discard"
    win.show()
    win.open_example("hands-fingertips")
    _wait_idle(win)
    out = win.doc.output
    runner = JobRunner("export")
    probe = _BlockProbe()
    worst = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats):
            opts = ExportOptions(os.path.join(tmp, f"morph{k}.{fmt}"), fmt, n_frames, 24,
                                 (640, 480), False, False, 0.0)
            _settle(0.2)
            probe.start()
            runner.submit(export_job(out, [p.s0 for p in win.doc.landmarks], opts, True))
            while runner.busy:
                app.processEvents()
            _settle(0.2)
            worst = max(worst, probe.stop())
    runner.shutdown()
    win.close()
    return worst


def longest_block_motion(repeats=3):
    """Largest UI-thread gap (ms) while the Motion panel aligns and blends the Fig. 5 pair
    (elastic method, a new blend factor each repeat)."""
    from morph_app.gui.motion.panel import MotionPanel

    app = _app()
    panel = MotionPanel()
    panel.resize(1200, 720)
    panel.show()
    done = []
    panel.sigBlendReady.connect(lambda *a: done.append(1))
    panel.open_bundled("Fig. 5: walk_a + walk_b_delayed")
    while not (panel.wait_idle() and panel.result is not None):
        app.processEvents()
    panel.set_playing(False)
    probe = _BlockProbe()
    worst = 0.0
    for k in range(repeats):
        _settle(0.2)
        probe.start()
        panel.set_t(0.3 + 0.2 * k)
        panel.request_blend()
        while not panel.wait_idle():
            app.processEvents()
        _settle(0.3)
        worst = max(worst, probe.stop())
    panel.close()
    return worst


_COLD = r"""
import os, sys, time
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("MORPH_APP_NO_SETTINGS", "1")
from morph_app.gui.app import make_app
app = make_app()
from morph_app.gui.main_window import MainWindow
w = MainWindow(); w.ask_unsaved = lambda: "discard"; w.show()
w.scheduler.start_warm_up()  # as run_app does
if "--first" in sys.argv:  # as `morph-app --example NAME` does
    solved = []
    w.sigSolved.connect(solved.append)
    w.open_example(sys.argv[sys.argv.index("--first") + 1])
app.processEvents()
print("shown", flush=True)
if "--first" in sys.argv:
    while not solved:
        app.processEvents()
        time.sleep(0.005)
    print("result", flush=True)
if "--ready" in sys.argv:
    while not w.scheduler.loaded:
        app.processEvents()
        time.sleep(0.005)
    print("ready", flush=True)
w.close()
"""


@dataclass(frozen=True)
class ColdStart:
    """Seconds from launching a fresh Python (medians): to a shown main window, to the
    first result of the example opened (None: none opened), to every solver loaded
    (None: not waited for)."""

    shown: float
    first_result: float | None
    ready: float | None


def cold_start(repeats=3, empty_cache=False, example=None) -> ColdStart:
    """Launch the app ``repeats`` times, opening ``example`` if given (as
    ``morph-app --example NAME`` does). With ``empty_cache`` numba compiles everything
    (NUMBA_CACHE_DIR points at an empty folder) and the run also waits for every solver to
    be loaded."""
    import tempfile

    shown, first, ready = [], [], []
    for _ in range(repeats):
        env = dict(os.environ)
        args = [sys.executable, "-c", _COLD]
        if example:
            args += ["--first", example]
        with tempfile.TemporaryDirectory() as cache:
            if empty_cache:
                env["NUMBA_CACHE_DIR"] = cache
                args.append("--ready")
            t0 = time.perf_counter()
            proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                    text=True, env=env)
            for line in proc.stdout:
                if line.startswith("shown"):
                    shown.append(time.perf_counter() - t0)
                elif line.startswith("result"):
                    first.append(time.perf_counter() - t0)
                elif line.startswith("ready"):
                    ready.append(time.perf_counter() - t0)
            proc.wait()

    def median(values):
        return statistics.median(values) if values else None

    return ColdStart(median(shown), median(first), median(ready))


_EXIT = r"""
import os, sys, time
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("MORPH_APP_NO_SETTINGS", "1")
from PySide6.QtCore import QTimer
from morph_app.gui.main_window import MainWindow
init = MainWindow.__init__
def closing_init(self, *args, **kwargs):  # close 1 s after the first result
    init(self, *args, **kwargs)
    def close():
        print("close", flush=True)
        self.close()
    self.sigSolved.connect(lambda _out: QTimer.singleShot(1000, self, close))
MainWindow.__init__ = closing_init
from morph_app.cli import main
sys.exit(main(["--example", sys.argv[1]]))
"""


def exit_after_close(repeats=3, example="hands-fingertips") -> float:
    """Seconds from closing the window (1 s after the first result of ``example``, as
    ``morph-app --example NAME`` opens it) until the process has ended (median)."""
    times = []
    for _ in range(repeats):
        proc = subprocess.Popen([sys.executable, "-c", _EXIT, example], stdout=subprocess.PIPE,
                                stderr=subprocess.DEVNULL, text=True)
        closed = None
        for line in proc.stdout:
            if line.startswith("close"):
                closed = time.perf_counter()
        proc.wait()
        if closed is not None:
            times.append(time.perf_counter() - closed)
    return statistics.median(times)


# the Quick start's example (closed curves: the rotation search's DP)
COLD_EXAMPLE = "hands-fingertips"


def _print(rows) -> None:
    w = max(len(a) for a, _, _ in rows)
    print(f"{'measure'.ljust(w)}  {'value':>8}  target")
    for a, v, t in rows:
        print(f"{a.ljust(w)}  {v:>8}  {t}")


def cold_rows(example: str = COLD_EXAMPLE) -> list[tuple[str, str, str]]:
    """The empty-cache cold start (``--cold [EXAMPLE]``: these rows only; an open-curve
    example such as fig3-merge-last compiles the open DP's kernels first instead)."""
    c = cold_start(repeats=1, empty_cache=True, example=example)
    return [("cold start, empty numba cache, to a shown window [s]", f"{c.shown:.2f}", "< 3"),
            ("cold start, empty numba cache, to the first result [s]",
             f"{c.first_result:.1f}", "< 15"),
            ("cold start, empty numba cache, to solvers ready [s]", f"{c.ready:.1f}",
             "(reference)")]


def main() -> None:
    if "--cold" in sys.argv:
        rest = sys.argv[sys.argv.index("--cold") + 1:]
        _print(cold_rows(rest[0] if rest else COLD_EXAMPLE))
        return
    if "--exit" in sys.argv:
        _print([("closing the window to the process's end [s]",
                 f"{exit_after_close():.2f}", "< 1")])
        return
    _app()
    rows = []
    from morph_app.gui.main_window import DRAG_PREVIEW_SAMPLES as prev
    from morph_app.model.curves.solve import PREVIEW_FRAMES as frames

    d = drag_rate(n_samples=200)
    rows.append((f"drag: results/s, DP 200 samples (app: {prev}-sample, {frames}-frame preview)",
                 f"{d.rate:.1f}", ">= 30"))
    rows.append(("drag: release to the final 200-sample result [s]",
                 f"{d.release_to_final_s:.2f}", "< 1"))
    d = drag_rate(n_samples=200, preview_samples=None)
    rows.append(("drag: results/s, DP 200 samples, full grid while dragging", f"{d.rate:.1f}",
                 "(reference)"))
    b = longest_block(method="dp")
    rows.append(("longest UI block, DP solve + audit (hands, closed) [ms]", f"{b:.1f}", "< 50"))
    b = longest_block(method="gradient", max_iter=300)
    rows.append(("longest UI block, gradient descent + audit (hands, closed) [ms]", f"{b:.1f}",
                 "< 50"))
    b = longest_block(example="fig3-merge-last", method="dp")
    rows.append(("longest UI block, DP solve + audit (fig3, open, 200) [ms]", f"{b:.1f}", "< 50"))
    b = longest_block_export()
    rows.append(("longest UI block, GIF export of 60 frames (hands) [ms]", f"{b:.1f}", "< 50"))
    b = longest_block_motion()
    rows.append(("longest UI block, motion align + blend (Fig. 5 pair) [ms]", f"{b:.1f}",
                 "< 50"))
    c = cold_start()
    rows.append(("cold start to a shown window [s]", f"{c.shown:.2f}", "< 3"))
    rows.append(("closing the window to the process's end [s]", f"{exit_after_close():.2f}",
                 "< 1"))
    rows += cold_rows()
    _print(rows)


if __name__ == "__main__":
    main()
