"""The solver process: values, errors, progress and cancel cross it as in a thread."""

import operator
import os
import threading
import time

import numpy as np
import pytest

from morph_app import Cancelled, InputError
from morph_app.core.errors import InternalError
from morph_app.examples import load_example
from morph_app.model.curves.document import Document
from morph_app.model.curves.solve import compute_output, solve_in_process
from morph_app.model.solver_process import CANCEL, PROGRESS, SolverProcess


@pytest.fixture(scope="module")
def proc():
    p = SolverProcess("test", warm=False)
    yield p
    p.close()


def _request(example="hands-fingertips", **settings):
    doc = Document()
    doc.apply(doc.project_changes(load_example(example)))
    if settings:
        doc.apply({"settings": doc.settings.replace(**settings)})
    return doc.solve_request(with_baseline=True)


def test_a_solve_in_the_process_equals_the_one_here_and_keeps_identities(proc):
    req = _request()
    remote = proc.call(solve_in_process, (7, req), {"cancel": CANCEL})
    local = compute_output(7, req)
    assert remote.result.energy == local.result.energy
    np.testing.assert_array_equal(remote.frames, local.frames)
    np.testing.assert_array_equal(remote.baseline_frames, local.baseline_frames)
    # what referred to the request and its curves there refers to ours here
    assert remote.request is req
    assert remote.result.source is req.source and remote.result.target is req.target


def test_errors_arrive_as_what_was_raised(proc):
    with pytest.raises(InputError, match="n_samples"):
        proc.call(solve_in_process, (1, _request(n_samples=10**9)))
    with pytest.raises(ZeroDivisionError):
        proc.call(operator.truediv, (1, 0))
    assert proc.call(operator.add, (2, 3)) == 5  # and the process goes on


def test_progress_items_arrive_in_order(proc):
    req = _request("fig3-merge-last", method="gradient", max_iter=40)
    items = []
    out = proc.call(solve_in_process, (1, req), {"callback": PROGRESS, "cancel": CANCEL},
                    progress=items.append)
    local = []
    compute_output(1, req, callback=lambda step, energy: local.append((step, energy)))
    assert len(items) == 40 and items == local  # every step, in order, as here
    assert items[-1][1] == pytest.approx(out.result.history[-1], rel=1e-12)


def test_cancel_stops_a_long_solve_and_the_next_call_is_not_cancelled(proc):
    req = _request("fig3-merge-last", n_samples=4000)
    cancel = threading.Event()
    threading.Timer(0.3, cancel.set).start()
    t0 = time.perf_counter()
    with pytest.raises(Cancelled):
        proc.call(solve_in_process, (1, req), {"cancel": CANCEL}, cancel=cancel)
    assert time.perf_counter() - t0 < 20.0  # not the whole 4000-sample solve
    # a cancel request of the old call does not reach the new one
    assert proc.call(operator.mul, (6, 7), cancel=threading.Event()) == 42


def test_a_dead_process_is_an_error_and_the_next_call_starts_a_new_one():
    p = SolverProcess("crash", warm=False)
    try:
        assert p.call(operator.add, (1, 1)) == 2
        with pytest.raises(InternalError, match="exit code 3"):
            p.call(os._exit, (3,))
        assert p.call(operator.add, (2, 2)) == 4
        assert p.starts == 2
    finally:
        p.close()


def test_abort_kills_a_call_that_ignores_cancel():
    p = SolverProcess("abort", warm=False)
    cancel = threading.Event()
    outcome = []

    def run():
        try:
            p.call(time.sleep, (60,), cancel=cancel)
        except Cancelled as exc:
            outcome.append(exc)

    try:
        p.wait_warm()
        th = threading.Thread(target=run)
        th.start()
        time.sleep(0.3)
        cancel.set()  # time.sleep never looks at it
        time.sleep(0.1)
        assert p.abort()
        th.join(10)
        assert not th.is_alive() and len(outcome) == 1
        assert p.call(operator.add, (1, 2)) == 3
    finally:
        p.close()


def test_close_ends_the_child():
    p = SolverProcess("close", warm=False)
    p.wait_warm()
    assert p.alive
    p.close()
    assert not p.alive


def test_a_call_given_up_before_its_answer_never_answers_the_next(proc):
    req = _request("fig3-merge-last", method="gradient", max_iter=40)

    def broken(_item):
        raise RuntimeError("a callback that fails")

    with pytest.raises(RuntimeError, match="fails"):
        proc.call(solve_in_process, (1, req), {"callback": PROGRESS}, progress=broken)
    # the next calls get their own answers, not the abandoned solve's
    assert proc.call(operator.add, (20, 22)) == 42
    assert proc.call(operator.mul, (3, 5)) == 15


def test_a_call_waiting_for_its_turn_can_be_cancelled():
    p = SolverProcess("queue", warm=False)
    try:
        p.wait_warm()
        th = threading.Thread(target=p.call, args=(time.sleep, (3,)))
        th.start()
        time.sleep(0.3)
        cancel = threading.Event()
        cancel.set()
        t0 = time.perf_counter()
        with pytest.raises(Cancelled):
            p.call(operator.add, (1, 1), cancel=cancel)
        assert time.perf_counter() - t0 < 1.0  # not after the other call's 3 s
        th.join(10)
    finally:
        p.close()


def test_no_child_starts_after_close():
    p = SolverProcess("closed", warm=False)
    p.wait_warm()
    p.close()
    assert p.wait_warm(timeout=1.0) is None
    with pytest.raises(Cancelled):
        p.call(operator.add, (1, 1))
    assert not p.alive and p.starts == 1


@pytest.mark.slow
def test_a_child_on_an_empty_numba_cache_says_it_compiles_before_it_is_ready(tmp_path,
                                                                           monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))  # nothing cached: all compile
    p = SolverProcess("cold", warm=True)
    said = []
    try:
        info = p.wait_warm(on_compiling=lambda: said.append(p.ready_info))
        assert said == [None]  # told before the child was ready
        assert info.cold and p.compiling
        assert any(tmp_path.rglob("*.nbi"))  # it filled the cache it was given
    finally:
        p.close()
    # the cache it filled is complete: the next start does not say "first run" again
    again = SolverProcess("warm again", warm=True)
    said = []
    try:
        info = again.wait_warm(on_compiling=lambda: said.append(1))
        assert said == [] and not info.cold
    finally:
        again.close()


def test_a_child_on_a_warm_cache_never_says_it_compiles():
    from morph_app.runtime.warmup import warm_up

    warm_up()  # the cache is warm (on a fresh checkout this compiles, once)
    p = SolverProcess("warm", warm=True)
    said = []
    try:
        info = p.wait_warm(on_compiling=lambda: said.append(1))
        assert said == [] and not info.cold and not p.compiling
    finally:
        p.close()


def test_a_killed_child_is_said_as_the_solver_stopped_not_an_internal_error():
    import signal

    from morph_app.model.curves.solve import describe_error
    from morph_app.model.solver_process import SolverStopped

    p = SolverProcess("killed", warm=False)
    try:
        assert p.call(operator.add, (1, 1)) == 2
        with pytest.raises(SolverStopped) as info:
            p.call(os.kill, (p.pid, signal.SIGKILL))
        text = describe_error(info.value)
        assert text.startswith("the solver stopped (restarted") and "report" not in text
        assert p.call(operator.add, (2, 2)) == 4
    finally:
        p.close()


def test_a_child_warmed_for_a_first_solve_is_ready_and_solves_any_kind():
    import morph_app as ma
    from morph_app.runtime.warmup_first import warm_first_solve

    with pytest.raises(ValueError):
        warm_first_solve("spiral")
    with pytest.raises(ValueError):
        SolverProcess("bad", warm="spiral").start()
    p = SolverProcess("first", warm="open")
    try:
        assert p.wait_warm() is not None
        th = np.linspace(0, 2 * np.pi, 40, endpoint=False)
        a = ma.Curve(np.c_[np.cos(th), np.sin(th)], closed=True)
        b = ma.Curve(np.c_[1.5 * np.cos(th), np.sin(th)], closed=True)
        res = p.call(ma.match, (a, b), {"n_samples": 40})  # a closed one loads on demand
        assert res.distance == pytest.approx(ma.match(a, b, n_samples=40).distance)
    finally:
        p.close()


def test_closing_ends_a_ready_child_by_itself_and_kills_one_still_warming(tmp_path,
                                                                          monkeypatch):
    ready = SolverProcess("ready", warm=False)
    ready.wait_warm()
    proc = ready.process
    ready.close(timeout=30.0)
    assert proc.exitcode == 0  # it left on the stop request (no kill, no teardown wait)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))  # it would compile for a while
    warming = SolverProcess("warming", warm=True)
    warming.start()
    proc = warming.process
    warming.close(timeout=30.0)  # killed at once: it reads the request only once warm
    assert proc.exitcode is not None and proc.exitcode < 0


def test_the_closed_extras_warm_up_runs_the_kernels_a_closed_first_solve_needs():
    from morph_app.core.closed import geodesic as closed_geodesic
    from morph_app.core.dp import pieces as dp_pieces
    from morph_app.runtime.warmup_first import warm_closed_extras

    assert warm_closed_extras() >= 0.0
    for kernel in (dp_pieces.path_cross, dp_pieces.path_cross_many,
                   closed_geodesic._project_batch):
        assert kernel.signatures, kernel  # called (compiled or loaded) by it
