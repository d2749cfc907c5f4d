"""A project with many landmarks in the app: the time to open it, and to edit one pair.

Run by hand (``python benchmarks/bench_landmarks.py [--pairs 1000] [--closed] [--profile]``).
Target (issue 33 item 7): 1 000 landmark pairs (the documented limit) open in under 3 s and
an edit takes under 100 ms of the UI thread.

Measures, with the window shown offscreen:

- *open*: ``MainWindow.open_project`` plus the event processing it queues (the canvas's
  markers and labels, the landmark list), until the event queue is empty;
- *edit*: one ``move_landmark`` pushed (as a drag's release or a typed number does) and the
  events it queues, until the queue is empty; the solve runs in the solver process;
- *longest block*: the largest gap between firings of a 1 ms timer from the edit until the
  solve's result is shown (the result's handling: predicted partners, list, labels).
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("MORPH_APP_NO_SETTINGS", "1")

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine


def make_project(path: Path, n_pairs: int, closed: bool) -> Path:
    """Save a project with ``n_pairs`` ordered landmark pairs on an example's curves."""
    from morph_app.examples import load_example
    from morph_app.io.project import Project, save_project

    p = load_example("hands-fingertips" if closed else "fig3-elastic")
    s0 = np.linspace(0.0, 1.0, n_pairs, endpoint=False) + 0.5 / n_pairs
    s1 = np.clip(s0 + 0.02 * np.sin(2 * np.pi * s0), 0.0, 1.0)
    lms = [(float(a), float(b)) for a, b in zip(s0, s1, strict=True)]
    return save_project(path, Project(source=p.source, target=p.target, landmarks=lms,
                                      settings=dict(p.settings or {}), name="many"))


def _drain(app, settle_s: float = 0.0) -> None:
    """Process events until none are pending (and for ``settle_s`` more)."""
    app.processEvents()
    end = time.perf_counter() + settle_s
    while time.perf_counter() < end:
        app.processEvents()
        time.sleep(0.001)


class BlockProbe:
    """A 1 ms QTimer; :meth:`stop` gives the largest gap (ms) between two firings."""

    def __init__(self):
        from PySide6.QtCore import QTimer

        self.gaps: list[float] = []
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=1000)
    ap.add_argument("--closed", action="store_true", help="closed curves (hands)")
    ap.add_argument("--edits", type=int, default=3)
    ap.add_argument("--profile", choices=("open", "edit"),
                    help="print the top of a profile of the opening or of the edits")
    args = ap.parse_args(argv)

    from morph_app.gui.app import make_app
    from morph_app.gui.main_window import MainWindow
    from morph_app.model import edits

    app = make_app()
    win = MainWindow()
    win.ask_unsaved = lambda: "discard"
    win.resize(1280, 800)
    win.show()
    _drain(app, 0.5)
    prof = cProfile.Profile() if args.profile else None
    prof_open = prof if args.profile == "open" else None
    prof_edit = prof if args.profile == "edit" else None
    with tempfile.TemporaryDirectory() as tmp:
        path = make_project(Path(tmp) / "many.morph.json", args.pairs, args.closed)
        if prof_open:
            prof_open.enable()
        t0 = time.perf_counter()
        assert win.open_project(str(path))
        _drain(app)
        t_open = time.perf_counter() - t0
        if prof_open:
            prof_open.disable()
        assert len(win.doc.landmarks) == args.pairs
        _wait_idle(app, win)
        edit_s, blocks = [], []
        probe = BlockProbe()
        for k in range(args.edits):
            i = (k * 397 + args.pairs // 2) % args.pairs
            p = win.doc.landmarks[i]
            lo = win.doc.landmarks[i - 1].s1 if i > 0 else 0.0
            hi = win.doc.landmarks[i + 1].s1 if i + 1 < args.pairs else 1.0
            s = lo + (hi - lo) * (0.3 if p.s1 > 0.5 * (lo + hi) else 0.7)
            if prof_edit:
                prof_edit.enable()
            probe.start()
            t0 = time.perf_counter()
            win.push(edits.move_landmark(win.doc, i, 1, s))
            _drain(app)
            edit_s.append(time.perf_counter() - t0)
            if prof_edit:
                prof_edit.disable()
            _wait_idle(app, win)
            _drain(app, 0.3)
            blocks.append(probe.stop())
        win.close()
    kind = "closed" if args.closed else "open"
    print(f"{args.pairs} landmark pairs, {kind} curves; {machine()}, load "
          f"{os.getloadavg()[0]:.1f}")
    print(f"open: {t_open:.2f} s")
    print("edit (UI thread): " + ", ".join(f"{1000 * t:.0f} ms" for t in edit_s))
    print("longest block, edit to result shown: "
          + ", ".join(f"{b:.0f} ms" for b in blocks))
    if prof:
        stats = pstats.Stats(prof)
        stats.sort_stats("cumulative").print_stats(30)
        stats.sort_stats("tottime").print_stats(25)
    return 0


def _wait_idle(app, win, timeout: float = 120.0) -> None:
    t0 = time.perf_counter()
    while not win.scheduler.idle and time.perf_counter() - t0 < timeout:
        app.processEvents()
        time.sleep(0.001)


if __name__ == "__main__":
    sys.exit(main())
