"""GUI test fixtures: a main window with no real settings, and a check that no solve
thread outlives its test (napari's habit: a leaked QThread fails the test)."""

import time

import numpy as np
import pytest

from morph_app import Curve


@pytest.fixture(autouse=True)
def _no_thread_left(request):
    yield
    if "qtbot" not in request.fixturenames and "window" not in request.fixturenames:
        return
    from PySide6.QtCore import QThreadPool
    from PySide6.QtWidgets import QApplication

    from morph_app.gui.common.jobs import live_jobs

    app = QApplication.instance()
    if app is not None:
        app.processEvents()
    left = live_jobs()
    for job in left:  # stop them so one leak does not cascade into later tests
        job.cancel.set()
        job.join(30)
    assert not left, f"{len(left)} worker thread(s) still running after the test"
    assert QThreadPool.globalInstance().activeThreadCount() == 0


@pytest.fixture
def window(qtbot, tmp_path, monkeypatch):
    """The main window, shown, never asking questions (answers: yes / discard)."""
    monkeypatch.setenv("MORPH_APP_RECOVERY_DIR", str(tmp_path / "recovery"))
    from morph_app.gui.main_window import MainWindow

    win = MainWindow()
    win.ask = lambda question: True
    win.ask_unsaved = lambda: "discard"
    qtbot.addWidget(win)
    win.resize(1280, 800)
    win.show()
    qtbot.waitExposed(win)
    yield win
    win.ask_unsaved = lambda: "discard"
    win.close()
    t0 = time.perf_counter()
    while win.controller.busy and time.perf_counter() - t0 < 30:
        qtbot.wait(10)


@pytest.fixture
def bare_window(qtbot, tmp_path, monkeypatch):
    """A shown main window that the test closes itself (close-during-a-solve tests)."""
    monkeypatch.setenv("MORPH_APP_RECOVERY_DIR", str(tmp_path))
    from morph_app.gui.main_window import MainWindow

    win = MainWindow()
    qtbot.addWidget(win)
    win.ask_unsaved = lambda: "discard"
    win.show()
    return win


def _wave(n=100, k=2.0, amp=0.3):
    x = np.linspace(0.0, 1.0, n)
    return Curve(np.stack([x, amp * np.sin(k * np.pi * x)], axis=1))


@pytest.fixture
def curves():
    """An open pair like the paper's Fig. 3: three extrema against two (100 points)."""
    return _wave(100, 3.0), _wave(100, 2.0)
