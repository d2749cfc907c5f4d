"""Responsiveness behaviour (issue 15): requests during warm-up wait then run, the job
thread hands itself the pending job, drag previews say what they are, the crossing check
runs in the worker. Speed itself is measured by benchmarks/bench_gui.py, never here."""

import threading

import numpy as np

import morph_app as ma
from morph_app.gui.common.jobs import JobRunner, live_jobs
from morph_app.gui.common.solver_warmup import PREPARING_TEXT, STARTING_TEXT, SolverWarmUp
from morph_app.gui.curves.scheduler import describe_result
from morph_app.model.curves import edits
from morph_app.model.curves.document import Document, LandmarkPair
from morph_app.model.curves.frame_overlays import crossing_report
from morph_app.model.curves.solve import PREVIEW_FRAMES, compute_output, preview_request

SOLVE_MS = 20000


def _pair():
    x = np.linspace(0, 1, 80)
    a = ma.Curve(np.c_[x, 0.3 * np.sin(3 * np.pi * x)])
    b = ma.Curve(np.c_[1.3 * x, 0.3 * np.sin(3 * np.pi * x ** 1.4)])
    return a, b


def test_requests_during_the_warm_up_wait_then_the_newest_runs(window, qtbot):
    gate, calls = threading.Event(), []
    warm = SolverWarmUp(window.scheduler, warm_up=lambda: gate.wait(10) and calls.append(1),
                        cache_is_cold=lambda: False)
    shown = []
    window.scheduler.sigPreparing.connect(shown.append)
    window.scheduler.start_warm_up(warm)
    assert shown == [True] and not window.scheduler.ready
    # a warm numba cache: no "first run" words for the second the solvers take to start
    assert window.preparing_label.text() == STARTING_TEXT
    assert not window.preparing_label.isHidden()
    a, b = _pair()
    solved = []
    window.sigSolved.connect(solved.append)
    window.push(edits.change_settings(window.doc, n_samples=40))
    window.push(edits.set_curve(window.doc, "source", a))
    window.push(edits.set_curve(window.doc, "target", b))
    window.push(edits.add_landmark(window.doc, 0.5, 0.55))
    qtbot.wait(150)  # the auto-solve throttle fired: the request waits
    assert not window.controller.busy and window.controller.latest_id == 0
    assert not window.scheduler.idle and solved == []
    gate.set()
    qtbot.waitUntil(lambda: bool(solved) and window.scheduler.idle, timeout=SOLVE_MS)
    assert calls == [1] and shown == [True, False] and window.preparing_label.isHidden()
    # one solve, of the document as it was when the solvers were ready
    assert len(solved) == 1 and solved[0].request.landmarks == ((0.5, 0.55),)
    assert not solved[0].request.preview


def test_an_empty_numba_cache_says_first_run_until_the_kernels_are_ready(window, qtbot):
    gate = threading.Event()
    warm = SolverWarmUp(window.scheduler, warm_up=lambda: gate.wait(10),
                        cache_is_cold=lambda: True)
    window.scheduler.start_warm_up(warm)
    qtbot.waitUntil(lambda: window.preparing_label.text() == PREPARING_TEXT, timeout=5000)
    assert not window.preparing_label.isHidden() and not window.scheduler.ready
    gate.set()
    qtbot.waitUntil(lambda: window.scheduler.ready, timeout=5000)
    assert window.preparing_label.isHidden() and warm.cold is True


def test_an_explicit_solve_during_the_warm_up_runs_after_it(window, qtbot):
    gate = threading.Event()
    warm = SolverWarmUp(window.scheduler, warm_up=lambda: gate.wait(10),
                        cache_is_cold=lambda: False)
    a, b = _pair()
    window.push(edits.change_settings(window.doc, n_samples=40, auto_solve=False))
    window.scheduler.start_warm_up(warm)
    window.push(edits.set_curve(window.doc, "source", a))
    window.push(edits.set_curve(window.doc, "target", b))
    assert window.solve() is None  # held
    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        gate.set()
    qtbot.waitUntil(lambda: window.scheduler.idle, timeout=SOLVE_MS)


def test_closing_during_the_warm_up_runs_nothing(window, qtbot):
    gate = threading.Event()
    warm = SolverWarmUp(window.scheduler, warm_up=lambda: gate.wait(10),
                        cache_is_cold=lambda: False)
    window.scheduler.start_warm_up(warm)
    a, b = _pair()
    window.push(edits.change_settings(window.doc, n_samples=40))
    window.push(edits.set_curve(window.doc, "source", a))
    window.push(edits.set_curve(window.doc, "target", b))
    qtbot.wait(50)
    window.scheduler.stop()
    gate.set()
    qtbot.wait(100)
    assert window.controller.latest_id == 0 and window.doc.output is None


def test_the_job_thread_hands_itself_the_newest_pending_job(qtbot):
    runner = JobRunner("test")
    busy, started, results = [], [], []
    runner.sigBusy.connect(busy.append)
    runner.sigStarted.connect(started.append)
    runner.sigResult.connect(lambda rid, v: results.append((rid, v)))
    gate = threading.Event()
    threads = []

    def body(value):
        def fn(ctx):
            threads.append(threading.current_thread())
            return value
        return fn

    r1 = runner.submit(lambda ctx: (threads.append(threading.current_thread()),
                                    gate.wait(5))[1] and "first")
    runner.submit(body("replaced"), supersede=False)
    r3 = runner.submit(body("last"), supersede=False)
    gate.set()
    qtbot.waitUntil(lambda: runner.idle and len(results) == 2, timeout=5000)
    assert results == [(r1, "first"), (r3, "last")]
    assert started == [r1, r3]
    assert busy == [True, False]  # one busy spell: the chained job needs no new thread
    assert len(threads) == 2 and threads[0] is threads[1]
    runner.shutdown(5.0)
    qtbot.waitUntil(lambda: not live_jobs(), timeout=5000)


def test_a_superseded_job_that_ignores_its_cancel_is_never_shown(qtbot):
    runner = JobRunner("test")
    results = []
    runner.sigResult.connect(lambda rid, v: results.append((rid, v)))
    gate = threading.Event()
    runner.submit(lambda ctx: gate.wait(5) and "old")  # ignores its cancel flag
    r2 = runner.submit(lambda ctx: "new")
    gate.set()
    qtbot.waitUntil(lambda: runner.idle and bool(results), timeout=5000)
    qtbot.wait(20)
    assert results == [(r2, "new")]
    runner.shutdown(5.0)


def test_a_preview_is_coarser_and_says_so():
    doc = Document()
    a, b = _pair()
    doc.apply({"source": a, "target": b, "landmarks": (LandmarkPair(0.5, 0.6),),
               "settings": doc.settings.replace(lam=5.0, n_samples=200)})
    req = doc.solve_request()
    prev = preview_request(req, 80)
    assert prev.preview and prev.settings.n_samples == 80 and not prev.with_baseline
    assert prev.n_frames == PREVIEW_FRAMES < req.n_frames and prev.full_samples == 200
    out = compute_output(1, prev)
    assert out.frames.shape[0] == PREVIEW_FRAMES
    text = describe_result(out)
    assert "preview while dragging: 80 samples" in text and "200-sample solve" in text
    assert "preview" not in describe_result(compute_output(2, req))


def test_the_crossing_check_of_a_result_is_the_frames_own():
    doc = Document()
    th = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    a = ma.Curve(np.c_[np.cos(th), np.sin(th)], closed=True)
    b = ma.Curve(np.c_[np.cos(th), np.sin(2 * th) * 0.4 + 0.1 * np.sin(th)], closed=True)
    doc.apply({"source": a, "target": b, "settings": doc.settings.replace(n_samples=60)})
    out = compute_output(1, doc.solve_request())
    again = crossing_report(out.frames, True)
    assert out.crossings.keys_cross == again.keys_cross
    assert sorted(out.crossings.frames) == sorted(again.frames)


def test_a_failing_warm_up_still_lets_the_solves_run(window, qtbot, capsys):
    def broken():
        raise RuntimeError("no such kernel module")

    warm = SolverWarmUp(window.scheduler, warm_up=broken, cache_is_cold=lambda: False)
    window.scheduler.start_warm_up(warm)
    a, b = _pair()
    window.push(edits.change_settings(window.doc, n_samples=40))
    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        window.push(edits.set_curve(window.doc, "source", a))
        window.push(edits.set_curve(window.doc, "target", b))
    qtbot.waitUntil(lambda: window.scheduler.idle, timeout=SOLVE_MS)
    assert window.scheduler.ready and window.preparing_label.isHidden()
    assert "no such kernel module" in capsys.readouterr().err


def _solve_pair(window, qtbot, n_samples=60):
    a, b = _pair()
    solved = []
    window.sigSolved.connect(solved.append)
    window.push(edits.change_settings(window.doc, n_samples=n_samples))
    window.push(edits.set_curve(window.doc, "source", a))
    window.push(edits.set_curve(window.doc, "target", b))
    window.push(edits.add_landmark(window.doc, 0.5, 0.55))
    qtbot.waitUntil(lambda: bool(solved) and window.scheduler.idle, timeout=SOLVE_MS)
    return solved[-1]


def test_the_window_solves_in_the_solver_process(window, qtbot):
    from morph_app.gui.common import solver_pool

    proc = solver_pool.solver_process(solver_pool.SOLVE)
    out = _solve_pair(window, qtbot)
    assert proc is not None and proc.starts >= 1 and proc.ready_info is not None
    # the process's answer is the solve, and it refers to the window's own request
    here = compute_output(out.request_id, out.request)
    assert out.result.energy == here.result.energy
    np.testing.assert_array_equal(out.frames, here.frames)
    assert out.result.source is out.request.source is window.doc.source


def test_a_solver_process_that_died_is_replaced_by_the_next_solve(window, qtbot):
    import os
    import signal

    from morph_app.gui.common import solver_pool

    _solve_pair(window, qtbot)
    proc = solver_pool.solver_process(solver_pool.SOLVE)
    starts = proc.starts
    os.kill(proc.pid, signal.SIGKILL)  # as the OOM killer would
    qtbot.waitUntil(lambda: not proc.alive, timeout=5000)
    out = _solve_pair(window, qtbot, n_samples=50)
    assert out.request.settings.n_samples == 50 and proc.starts == starts + 1


def test_with_solver_processes_off_the_window_solves_in_a_thread(window, qtbot, monkeypatch):
    from morph_app.gui.common import solver_pool

    monkeypatch.setenv("MORPH_APP_SOLVER_PROCESS", "0")
    assert solver_pool.solver_process(solver_pool.SOLVE) is None
    out = _solve_pair(window, qtbot)
    assert out.result.energy == compute_output(1, out.request).result.energy


def test_closing_during_a_long_process_solve_stops_it(bare_window, qtbot):
    from morph_app.gui.common import solver_pool

    win = bare_window
    a, b = _pair()
    win.push(edits.change_settings(win.doc, n_samples=3000, auto_solve=False))
    win.push(edits.set_curve(win.doc, "source", a))
    win.push(edits.set_curve(win.doc, "target", b))
    win.solve()
    proc = solver_pool.solver_process(solver_pool.SOLVE)
    qtbot.waitUntil(lambda: proc.busy, timeout=SOLVE_MS)
    win.close()
    qtbot.waitUntil(lambda: not live_jobs() and not proc.busy, timeout=5000)


def test_the_heap_is_settled_only_once_the_window_is_idle(qtbot):
    import gc
    import weakref

    from morph_app.gui.common.heap import IdleHeap

    class Node:
        pass

    busy = [True]
    heap = IdleHeap(lambda: not busy[0], delay_ms=20)
    heap.poke()
    qtbot.wait(120)
    assert heap.settled == 0  # a job runs: it waits
    garbage = Node()
    garbage.me = garbage  # a reference cycle: only a collection frees it
    gone = weakref.ref(garbage)
    del garbage
    alive = [[] for _ in range(500)]  # made since the last freeze, and kept
    was_enabled = gc.isenabled()  # off already where a window made the UI collector
    gc.disable()  # no automatic collection meanwhile: the settling must free it
    try:
        frozen_before = gc.get_freeze_count()
        busy[0] = False
        qtbot.waitUntil(lambda: heap.settled == 1, timeout=2000)
        assert gone() is None  # collected first,
        # then what lives is frozen, these lists among it
        assert gc.get_freeze_count() >= frozen_before + len(alive)
    finally:
        if was_enabled:
            gc.enable()
    qtbot.wait(100)
    assert heap.settled == 1  # once per poke, not periodically


def test_a_change_after_a_quiet_spell_solves_at_once_and_a_burst_is_one_solve(window, qtbot,
                                                                               monkeypatch):
    from PySide6.QtWidgets import QApplication

    from morph_app.gui.curves import scheduler

    monkeypatch.setattr(scheduler, "_THROTTLE_MS", 400)
    a, b = _pair()
    window.push(edits.change_settings(window.doc, n_samples=40))
    window.push(edits.set_curve(window.doc, "source", a))
    window.push(edits.set_curve(window.doc, "target", b))
    qtbot.waitUntil(lambda: window.scheduler.idle, timeout=SOLVE_MS)
    qtbot.wait(450)  # a quiet spell longer than the throttle
    asked = []
    submit = window.controller.submit
    window.controller.submit = lambda req, supersede=True: (asked.append(req),
                                                            submit(req, supersede))[1]
    for s in (0.3, 0.5, 0.7):  # three changes in one turn of the event loop
        window.push(edits.add_landmark(window.doc, s, s))
    QApplication.processEvents()  # the next turn: one solve, of all three
    assert len(asked) == 1 and len(asked[0].landmarks) == 3
    window.push(edits.add_landmark(window.doc, 0.9, 0.9))
    QApplication.processEvents()
    assert len(asked) == 1  # within the throttle of the last: it waits
    qtbot.waitUntil(lambda: len(asked) == 2, timeout=5000)
    assert len(asked[1].landmarks) == 4
    qtbot.waitUntil(lambda: window.scheduler.idle, timeout=SOLVE_MS)


def test_the_solver_panel_and_the_morph_view_say_what_the_status_bar_says_while_preparing(
        window, qtbot):
    gate = threading.Event()
    warm = SolverWarmUp(window.scheduler, warm_up=lambda: gate.wait(10),
                        cache_is_cold=lambda: True)
    a, b = _pair()
    window.push(edits.change_settings(window.doc, n_samples=40))
    window.scheduler.start_warm_up(warm)
    window.push(edits.set_curve(window.doc, "source", a))
    window.push(edits.set_curve(window.doc, "target", b))
    qtbot.waitUntil(lambda: window.preparing_label.text() == PREPARING_TEXT, timeout=5000)
    qtbot.wait(50)  # the auto-solve throttle fired: the request waits
    panel, view = window.solver_panel.progress, window.morph_view._empty
    assert panel.text() == PREPARING_TEXT and view.toPlainText() == PREPARING_TEXT
    assert view.isVisible()
    solved = []
    window.sigSolved.connect(solved.append)
    gate.set()
    qtbot.waitUntil(lambda: bool(solved) and window.scheduler.idle, timeout=SOLVE_MS)
    qtbot.waitUntil(lambda: panel.text() == "done", timeout=5000)
    assert not view.isVisible() and window.preparing_label.isHidden()


def test_the_first_solve_of_the_documents_kind_goes_first(window, qtbot):
    loop = ma.Curve(np.c_[np.cos(np.linspace(0, 6, 30)), np.sin(np.linspace(0, 6, 30))],
                    closed=True)
    window.push(edits.set_curve(window.doc, "source", loop))
    assert window.scheduler._first_kind() == "closed"
    window.push(edits.set_curve(window.doc, "source", _pair()[0]))
    assert window.scheduler._first_kind() == "open"


def test_on_an_empty_cache_the_status_bar_says_the_rest_compiles_after_the_first_solve(
        window, qtbot):
    from morph_app.gui.common.solver_warmup import REST_TEXT

    gate = threading.Event()
    warm = SolverWarmUp(window.scheduler, warm_up=lambda: gate.wait(10),
                        cache_is_cold=lambda: True)
    loaded = threading.Event()
    # the rest: as the solver-process path does after the first solve's kernels
    warm._prepare = lambda: (warm._warm_fn(), setattr(warm, "cold", True),
                             lambda: loaded.wait(10))[-1]
    window.scheduler.start_warm_up(warm)
    gate.set()
    qtbot.waitUntil(lambda: window.scheduler.ready, timeout=5000)
    assert window.preparing_label.text() == REST_TEXT and window.preparing_label.isVisible()
    loaded.set()
    qtbot.waitUntil(lambda: window.scheduler.loaded, timeout=5000)
    assert window.preparing_label.isHidden()
