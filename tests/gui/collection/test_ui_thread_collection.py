"""Python's cyclic collection runs on the UI thread only, never in a solver thread.

An automatic collection in a worker thread that frees Qt wrappers deadlocked the window
(the worker's Qt destructor waited for the GIL, the UI thread for the destructor's lock).
"""

import gc
import threading

from morph_app.gui.common.heap import collect_if_due, collect_on_ui_thread


class _Cycle:
    freed_in: list[str] = []

    def __init__(self):
        self.me = self

    def __del__(self):
        _Cycle.freed_in.append(threading.current_thread().name)


def test_a_window_switches_automatic_collection_to_the_ui_thread(window, qtbot):
    assert not gc.isenabled()
    assert collect_on_ui_thread() is collect_on_ui_thread()  # one collector
    _Cycle.freed_in.clear()

    kept = []

    def churn():
        for _ in range(50):
            _Cycle()  # garbage only a collection frees
        kept.extend([i] for i in range(20_000))  # far past the youngest threshold

    worker = threading.Thread(target=churn, name="solver-like")
    worker.start()
    worker.join()
    assert _Cycle.freed_in == []  # no collection ran in the worker
    qtbot.waitUntil(lambda: len(_Cycle.freed_in) == 50, timeout=3000)
    assert set(_Cycle.freed_in) == {threading.main_thread().name}


def test_collect_if_due_follows_the_thresholds(window):
    gc.collect()
    assert collect_if_due() == -1  # nothing new since: nothing collected
    keep = [[i] for i in range(gc.get_threshold()[0] + 10)]
    assert collect_if_due() >= 0
    assert len(keep) > 0


def test_no_collector_off_the_ui_thread(window):
    got = []
    t = threading.Thread(target=lambda: got.append(collect_on_ui_thread()))
    t.start()
    t.join()
    assert got == [None]
