"""A project with many landmarks in the app: the time to open it, and to edit one pair.

Run by hand (``python benchmarks/bench_landmarks.py [--pairs 1000] [--closed]
[--edits 3] [--kinds move,add,remove,undo,redo,select] [--profile open|edit]``;
``PYTHONPATH=.`` from a checkout, or the installed ``morph_app`` is measured).
Target (issue 33 item 7): 1 000 landmark pairs (the documented limit) open in under 3 s and
every edit takes under 100 ms of the UI thread; the last lines print each against it.

Measures, with the window shown offscreen:

- *open*: ``MainWindow.open_project`` plus the event processing it queues (the canvas's
  markers and labels, the landmark list), until the event queue is empty;
- *edit*: one edit pushed and the events it queues, until the queue is empty (the solve it
  starts runs in the solver process): ``move`` drags a target marker between its
  neighbours (a drag's release, or a typed number), ``add`` adds a pair with the landmark
  tool (unmatched, at the end), ``remove`` deletes a pair from the middle, ``undo`` and
  ``redo`` take the last of those back and redo it (Ctrl+Z, Ctrl+Shift+Z), ``select``
  selects a row of the landmark list (the canvas's selected pair). Each is given as
  wall-clock time and, in brackets, the CPU time of the UI thread (what the edit costs
  itself; on a loaded machine the wall-clock time also waits for a core);
- the edits start once the window has settled its heap after opening (it does 2 s after
  a result when nothing runs: :class:`morph_app.gui.heap.IdleHeap`), as when a user
  looks at the project before editing it; a collection due during an edit is counted;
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
    ap.add_argument("--kinds", default=",".join(EDIT_KINDS),
                    help=f"the edits to measure, of {', '.join(EDIT_KINDS)}")
    args = ap.parse_args(argv)

    from morph_app.gui.app import make_app
    from morph_app.gui.main_window import MainWindow
    from morph_app.model.curves import edits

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
        _drain(app, 0.3)
        _wait_settled(app, win)
        kinds = [k for k in args.kinds.split(",") if k]
        if not set(kinds) <= set(EDIT_KINDS):
            ap.error(f"--kinds: one of {', '.join(EDIT_KINDS)}")
        results = {kind: ([], [], []) for kind in kinds}  # wall, UI-thread CPU, block
        probe = BlockProbe()
        for k in range(args.edits):
            for kind in kinds:
                action = _action(win, kind, k, edits)
                if prof_edit:
                    prof_edit.enable()
                probe.start()
                t0, c0 = time.perf_counter(), time.thread_time()
                action()
                _drain(app)
                wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
                if prof_edit:
                    prof_edit.disable()
                _wait_idle(app, win)
                _drain(app, 0.3)
                for out, value in zip(results[kind], (wall, cpu, probe.stop() / 1000),
                                      strict=True):
                    out.append(value)
        win.close()
    kind = "closed" if args.closed else "open"
    print(f"{args.pairs} landmark pairs, {kind} curves; {machine()}, load "
          f"{os.getloadavg()[0]:.1f}")
    print(f"open: {t_open:.2f} s")
    print("edit, UI thread: wall (CPU of the UI thread) | longest block, edit to result "
          "shown")
    for kind, (walls, cpus, blocks) in results.items():
        print(f"  {kind:<7} " + ", ".join(f"{1000 * w:.0f} ({1000 * c:.0f})"
                                         for w, c in zip(walls, cpus, strict=True))
              + " ms | " + ", ".join(f"{1000 * b:.0f}" for b in blocks) + " ms")
    walls = [w for ws, _c, _b in results.values() for w in ws]
    cpus = [c for _w, cs, _b in results.values() for c in cs]
    print("target: open < 3 s, every edit < 100 ms (of the UI thread; wall-clock on an "
          "idle machine)")
    print(f"  open  {t_open:.2f} s: {'met' if t_open < OPEN_TARGET_S else 'MISSED'}")
    for what, values in (("edits, UI-thread CPU", cpus), ("edits, wall-clock", walls)):
        if values:
            slow = sum(v >= EDIT_TARGET_S for v in values)
            print(f"  {what} {1000 * min(values):.0f}-{1000 * max(values):.0f} ms: "
                  + ("met" if not slow else f"MISSED by {slow} of {len(values)}"))
    if walls:
        print(f"  (wall-clock waits for a core where the load, {os.getloadavg()[0]:.1f}, "
              f"exceeds the {os.cpu_count()} cores; per kind, take the smallest)")
    if prof:
        stats = pstats.Stats(prof)
        stats.sort_stats("cumulative").print_stats(30)
        stats.sort_stats("tottime").print_stats(25)
    return 0


OPEN_TARGET_S = 3.0  # issue 33 item 7
EDIT_TARGET_S = 0.1

#: the edits measured: a landmark dragged (its release), a pair added with the landmark
#: tool (unmatched, at the end), a pair deleted from the middle of the list, the last
#: edit undone and redone, a row of the landmark list selected
EDIT_KINDS = ("move", "add", "remove", "undo", "redo", "select")


def _action(win, kind: str, k: int, edits):
    """What the ``k``-th edit of ``kind`` does, as a function of no arguments."""
    if kind == "undo":
        return win.undo_stack.undo
    if kind == "redo":
        return win.undo_stack.redo
    if kind == "select":
        row = (k * 211 + 17) % len(win.doc.landmarks)
        return lambda: win.landmark_list.table.selectRow(row)
    edit = _edit(win, kind, k, edits)
    return lambda: win.push(edit)


def _edit(win, kind: str, k: int, edits):
    """The ``k``-th edit of ``kind`` on the window's document."""
    doc = win.doc
    n = len(doc.landmarks)
    i = (k * 397 + n // 2) % n
    if kind == "add":
        return edits.add_landmark(doc, (0.37 + 0.13 * k) % 1.0)
    if kind == "remove":
        return edits.remove_landmark(doc, i)
    p = doc.landmarks[i]
    lo = doc.landmarks[i - 1].s1 if i > 0 else 0.0
    hi = doc.landmarks[i + 1].s1 if i + 1 < n else 1.0
    lo = p.s1 if lo is None else lo
    hi = p.s1 if hi is None else hi
    s = lo + (hi - lo) * (0.3 if p.s1 > 0.5 * (lo + hi) else 0.7)
    return edits.move_landmark(doc, i, 1, s)


def _wait_settled(app, win, timeout: float = 120.0) -> None:
    """Until the window's :class:`~morph_app.gui.heap.IdleHeap` has settled once more."""
    settled = win.heap.settled
    t0 = time.perf_counter()
    while win.heap.settled == settled and time.perf_counter() - t0 < timeout:
        app.processEvents()
        time.sleep(0.005)


def _wait_idle(app, win, timeout: float = 120.0) -> None:
    t0 = time.perf_counter()
    while not win.scheduler.idle and time.perf_counter() - t0 < timeout:
        app.processEvents()
        time.sleep(0.001)


if __name__ == "__main__":
    sys.exit(main())
