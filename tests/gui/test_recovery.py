"""Crash recovery of saved projects (issue 10, item 3) and closing during a solve (item 4).

A real app process is killed with SIGKILL after its autosave; a new window opening the
project (command line, File ▸ Open, File ▸ Recent all go through ``open_paths``) gets the
offer, answered through ``offer_recovery_choice`` so no modal dialog runs.
"""

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from morph_app import Curve
from morph_app.io import Project, load_project, recovery_path, save_project
from morph_app.model.recovery import RecoveryChoice

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="needs SIGKILL")

_CHILD = textwrap.dedent("""
    import sys
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QApplication

    app = QApplication([])
    from morph_app.gui.main_window import MainWindow
    from morph_app.model.curves import edits

    win = MainWindow()
    win.show()
    win.files.autosave_timer.setInterval(50)  # the real timer, sooner
    assert win.open_paths([sys.argv[1]])
    win.push(edits.add_landmark(win.doc, 0.3, 0.6))  # unsaved work
    rec = win.files.recovery_target()

    def check():
        if rec.is_file():
            print("autosaved", flush=True)

    t = QTimer()
    t.timeout.connect(check)
    t.start(20)
    app.exec()
""")


def _project(path: Path) -> Path:
    x = np.linspace(0, 1, 40)
    save_project(path, Project(source=Curve(np.c_[x, np.sin(3 * x)]), landmarks=[],
                               settings={"lam": 1.0}))
    return path


def _crash_after_autosave(project: Path, env) -> None:
    """Run the app on ``project``, edit, wait for the autosave, then ``kill -9`` it."""
    proc = subprocess.Popen([sys.executable, "-c", _CHILD, str(project)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()  # blocks until the child saw its autosave
        assert line.strip() == "autosaved", proc.stderr.read()
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(60)
    assert proc.returncode == -signal.SIGKILL


@pytest.fixture
def child_env(tmp_path):
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", MORPH_APP_NO_SETTINGS="1",
               MORPH_APP_RECOVERY_DIR=str(tmp_path / "recovery"))
    return env


def test_a_killed_apps_autosave_is_offered_when_the_project_is_opened(window, tmp_path,
                                                                     child_env):
    project = _project(tmp_path / "x.morph.json")
    saved_mtime = project.stat().st_mtime
    _crash_after_autosave(project, child_env)
    rec = recovery_path(project)
    assert rec.is_file() and load_project(rec).landmarks == [(0.3, 0.6)]

    offers = []
    window.offer_recovery_choice = lambda offer: offers.append(offer) or RecoveryChoice.RECOVER
    assert window.open_paths([str(project)])
    assert len(offers) == 1
    offer = offers[0]
    assert offer.project == project and offer.autosave == rec
    assert offer.project_time == pytest.approx(saved_mtime)
    assert offer.autosave_time >= offer.project_time
    assert "Saved version:" in offer.question and "Autosave:" in offer.question
    # the recovered state, unsaved, under the project's name; the autosave stays until a save
    assert [(p.s0, p.s1) for p in window.doc.landmarks] == [(0.3, 0.6)]
    assert window.doc.file_path == str(project) and window.modified
    assert rec.is_file()
    assert window.save()
    assert not rec.exists() and load_project(project).landmarks == [(0.3, 0.6)]


def test_open_saved_discards_the_autosave_and_cancel_keeps_everything(window, tmp_path,
                                                                     child_env):
    project = _project(tmp_path / "y.morph.json")
    _crash_after_autosave(project, child_env)
    rec = recovery_path(project)
    window.offer_recovery_choice = lambda offer: RecoveryChoice.CANCEL
    assert not window.open_paths([str(project)])
    assert rec.is_file() and window.doc.source is None
    # File ▸ Recent goes the same way: the recent entry opens it, and asks again
    window.files.add_recent(project)
    asked = []
    window.offer_recovery_choice = lambda offer: asked.append(offer) or RecoveryChoice.SAVED
    recent = [a for a in window.recent_menu.actions() if a.text() == str(project.resolve())]
    recent[0].trigger()
    assert asked and window.doc.landmarks == () and not window.modified
    assert not rec.exists()  # offered and declined: discarded


def test_an_autosave_that_was_never_offered_survives_a_clean_quit(qtbot, tmp_path,
                                                                 monkeypatch):
    """Untitled work from a crash is not deleted by a session that never offered it."""
    monkeypatch.setenv("MORPH_APP_RECOVERY_DIR", str(tmp_path / "recovery"))
    untitled = recovery_path(None)
    x = np.linspace(0, 1, 30)
    save_project(untitled, Project(source=Curve(np.c_[x, x * x])))
    from morph_app.gui.main_window import MainWindow

    win = MainWindow()
    qtbot.addWidget(win)
    win.ask_unsaved = lambda: "discard"
    project = _project(tmp_path / "z.morph.json")
    assert win.open_paths([str(project)])  # started with a file: untitled is not offered
    win.close()
    assert untitled.is_file()


_CLOSE_CHILD = textwrap.dedent("""
    import sys, time
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QApplication
    import numpy as np

    app = QApplication([])
    from morph_app import Curve
    from morph_app.gui.common.jobs import live_jobs
    from morph_app.gui.main_window import MainWindow
    from morph_app.model.curves import edits

    win = MainWindow()
    win.ask_unsaved = lambda: "discard"
    win.show()
    x = np.linspace(0, 1, 400)
    win.push(edits.change_settings(win.doc, auto_solve=False, n_samples=int(sys.argv[1]),
                                   neighborhood=int(sys.argv[2])))
    win.push(edits.set_curve(win.doc, "source", Curve(np.c_[x, np.sin(9 * x)])))
    win.push(edits.set_curve(win.doc, "target", Curve(np.c_[x, np.sin(7 * x ** 2)])))
    win.solve()

    def close():
        assert win.controller.busy, "the solve finished before the close"
        t0 = time.perf_counter()
        win.close()
        print(f"closed in {time.perf_counter() - t0:.3f} s, "
              f"threads left {len(live_jobs())}", flush=True)
        app.quit()

    QTimer.singleShot(500, close)
    sys.exit(app.exec())
""")


@pytest.mark.slow
def test_closing_during_a_large_solve_exits_cleanly(tmp_path, child_env):
    """The issue's case: 6000 samples, neighbourhood 30, closed half a second in."""
    out = subprocess.run([sys.executable, "-c", _CLOSE_CHILD, "6000", "30"], env=child_env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert "QThread: Destroyed" not in out.stderr and "closed in" in out.stdout
    print(out.stdout.strip())  # the close time, for the record (not asserted)


def test_close_cancels_and_joins_the_solve_thread(qtbot, curves, bare_window):
    """No solve thread outlives the window (the core stops within its cancel latency)."""
    from morph_app.gui.common.jobs import live_jobs
    from morph_app.model.curves import edits

    win = bare_window
    src, tgt = curves
    started = []

    def slow_match(*args, cancel=None, **kw):
        started.append(1)
        cancel.wait()  # a kernel that only stops when asked
        from morph_app import Cancelled

        raise Cancelled("cancelled")

    win.scheduler.controller.solve_fn = slow_match
    win.push(edits.change_settings(win.doc, auto_solve=False))
    win.push(edits.set_curve(win.doc, "source", src))
    win.push(edits.set_curve(win.doc, "target", tgt))
    win.solve()
    qtbot.waitUntil(lambda: bool(started), timeout=10000)
    win.close()
    assert not live_jobs()
    assert win.controller.submit(win.doc.solve_request()) == 0  # closed: nothing new runs
