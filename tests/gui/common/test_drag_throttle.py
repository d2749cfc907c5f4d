"""Side views during a drag: at a readable rate, and exact at its end."""

import time

import numpy as np
import pytest
from app_driver import load_pair, settle

from morph_app.gui.common.drag_throttle import DragThrottle
from morph_app.model.curves.mouse import MouseEvent


def test_without_a_drag_every_call_runs_at_once(qtbot):
    calls = []
    t = DragThrottle(calls.append, lambda: False, interval_ms=100)
    for k in range(5):
        t(k)
    assert calls == [0, 1, 2, 3, 4] and not t.pending


def test_during_a_drag_the_first_runs_then_the_newest_once_per_interval(qtbot):
    calls, dragging = [], [True]
    t = DragThrottle(calls.append, lambda: dragging[0], interval_ms=60)
    t(0)
    assert calls == [0]  # leading edge: no wait for the first change
    for k in range(1, 6):
        t(k)
    assert calls == [0] and t.pending  # within the interval: only the newest is kept
    qtbot.waitUntil(lambda: calls == [0, 5], timeout=1000)
    assert not t.pending
    t(6)
    t(7)
    t.flush()  # the drag ended: the newest shows now
    assert calls == [0, 5, 7] and not t.pending
    dragging[0] = False
    t(8)
    assert calls[-1] == 8


def test_the_throttle_spaces_calls_by_its_interval(qtbot):
    stamps = []
    t = DragThrottle(lambda: stamps.append(time.perf_counter()), lambda: True, interval_ms=50)
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < 0.4:
        t()
        qtbot.wait(2)
    t.flush()
    gaps = np.diff(stamps[:-1])  # the final flush may come at any time
    assert len(stamps) >= 2
    assert np.all(gaps >= 0.045)


def test_the_landmark_table_follows_a_drag_and_shows_its_end_at_once(window, qtbot, curves):
    src, tgt = curves
    load_pair(qtbot, window, src, tgt, lam=1000.0)
    from morph_app.model.curves import edits
    window.push(edits.add_landmark(window.doc, 0.5, 0.5))
    settle(qtbot, window)
    table = window.landmark_list.table

    def shown_s1():
        return float(table.item(0, 2).text())

    refreshes = []  # each change of the shown s1 cell
    table.model().dataChanged.connect(
        lambda a, b, *_: refreshes.append(1) if a.row() <= 0 <= b.row() and
        a.column() <= 2 <= b.column() else None)
    canvas, disp = window.canvas, window.canvas.dispatcher
    canvas.set_tool("edit")
    disp.press(MouseEvent("press", tuple(tgt.sample([0.5])[0])))
    moves = np.linspace(0.5, 0.75, 40)
    t0 = time.perf_counter()
    for s in moves:
        disp.move(MouseEvent("move", tuple(tgt.sample([s])[0])))
        qtbot.wait(2)
    spent = time.perf_counter() - t0
    during = len(refreshes)
    # forty document changes: the first shows at once, then one refresh per 100 ms at most
    assert 1 <= during <= 2 + spent / 0.1 and during < len(moves)
    disp.release(MouseEvent("release", tuple(tgt.sample([0.75])[0])))
    # the release shows the final value without waiting for the interval
    assert shown_s1() == pytest.approx(window.doc.landmarks[0].s1, abs=1e-4)
    assert window.doc.landmarks[0].s1 == pytest.approx(0.75, abs=0.01)
    settle(qtbot, window)
