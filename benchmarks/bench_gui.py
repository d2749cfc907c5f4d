"""GUI responsiveness: results per second while dragging, event-loop blocking, cold start.

Run by hand (``python benchmarks/bench_gui.py``); it prints a table. Targets (issue 5):
≥ 30 results/s dragging a landmark on N = 200 open curves with auto re-solve, no
event-loop block over 50 ms during a solve, cold start to a shown window under 3 s.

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

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("MORPH_APP_NO_SETTINGS", "1")

import numpy as np  # noqa: E402


def _app():
    from morph_app.gui.app import make_app

    return make_app()


def _window(**settings):
    from morph_app.examples import load_example
    from morph_app.gui import edits
    from morph_app.gui.main_window import MainWindow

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


def drag_rate(duration_s=3.0, moves_per_s=120.0, preview_samples="app", **settings):
    """Results shown per second while a landmark's target marker is dragged.

    ``preview_samples``: the grid used during the drag ("app": the app's default, None:
    the full grid throughout).
    """
    from morph_app.model.mouse import MouseEvent

    app = _app()
    win, p = _window(**settings)
    if preview_samples != "app":
        win.controller.preview_samples = preview_samples
    tgt = p.target
    shown = []
    win.controller.sigResult.connect(lambda o: shown.append(time.perf_counter()))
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
    n = sum(1 for t in shown if t0 <= t <= t1)
    _wait_idle(win)
    win.close()
    return n / (t1 - t0)


def longest_block(example="hands-fingertips", repeats=3, **settings):
    """Largest gap (ms) between firings of a 1 ms QTimer while solves run."""
    from PySide6.QtCore import QTimer

    from morph_app.gui import edits
    from morph_app.gui.main_window import MainWindow

    app = _app()
    win = MainWindow()
    win.ask_unsaved = lambda: "discard"
    win.show()
    win.open_example(example)
    win.push(edits.change_settings(win.doc, auto_solve=False, **settings))
    _wait_idle(win)
    gaps = []
    last = [time.perf_counter()]

    def probe():
        now = time.perf_counter()
        gaps.append(now - last[0])
        last[0] = now

    timer = QTimer()
    timer.setInterval(1)
    timer.timeout.connect(probe)
    worst = 0.0
    for _ in range(repeats):
        gaps.clear()
        win.solve()
        last[0] = time.perf_counter()
        timer.start()
        while win.controller.busy:
            app.processEvents()
        timer.stop()
        if gaps:
            worst = max(worst, max(gaps))
    win.close()
    return 1000.0 * worst


_COLD = r"""
import os, sys, time
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("MORPH_APP_NO_SETTINGS", "1")
from morph_app.gui.app import make_app
app = make_app()
from morph_app.gui.main_window import MainWindow
w = MainWindow(); w.ask_unsaved = lambda: "discard"; w.show(); app.processEvents()
print("shown", flush=True)
w.close()
"""


def cold_start(repeats=3) -> float:
    """Seconds from launching a fresh Python to a shown main window (median)."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-c", _COLD], stdout=subprocess.PIPE,
                                stderr=subprocess.DEVNULL, text=True)
        for line in proc.stdout:
            if line.startswith("shown"):
                times.append(time.perf_counter() - t0)
                break
        proc.wait()
    return statistics.median(times)


def main() -> None:
    _app()
    rows = []
    from morph_app.gui.main_window import DRAG_PREVIEW_SAMPLES as prev

    r = drag_rate(n_samples=200)
    rows.append((f"drag: results/s, DP 200 samples (app: {prev}-sample preview while dragging)",
                 f"{r:.1f}", ">= 30"))
    r = drag_rate(n_samples=200, preview_samples=None)
    rows.append(("drag: results/s, DP 200 samples, full grid while dragging", f"{r:.1f}",
                 "(reference)"))
    b = longest_block(method="dp")
    rows.append(("longest UI block during a DP solve (hands) [ms]", f"{b:.1f}", "< 50"))
    b = longest_block(method="gradient", max_iter=300)
    rows.append(("longest UI block during gradient descent (hands) [ms]", f"{b:.1f}", "< 50"))
    b = longest_block(example="fig3-merge-last", method="dp")
    rows.append(("longest UI block during a DP solve (fig3, 200) [ms]", f"{b:.1f}", "< 50"))
    c = cold_start()
    rows.append(("cold start to a shown window [s]", f"{c:.2f}", "< 3"))
    w = max(len(a) for a, _, _ in rows)
    print(f"{'measure'.ljust(w)}  {'value':>8}  target")
    for a, v, t in rows:
        print(f"{a.ljust(w)}  {v:>8}  {t}")


if __name__ == "__main__":
    main()
