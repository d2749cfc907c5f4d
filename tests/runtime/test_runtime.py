"""The runtime: one cancel token the kernels read, spawned warm workers, restarts."""

import multiprocessing.context
import operator
import pickle
import threading
import time

import pytest
import runtime_tasks

from morph_app import Cancelled
from morph_app.core.dp.solve import solve_dp
from morph_app.runtime import CANCEL, PROGRESS, CancelToken, InThread, WarmWorker, WorkerStopped
from morph_app.runtime.spawn import context


@pytest.fixture(scope="module")
def worker():
    w = WarmWorker("runtime-test")
    yield w
    w.close()


def _wait_until(predicate, limit_s=60.0):
    end = time.monotonic() + limit_s
    while not predicate():
        assert time.monotonic() < end, "the condition never came"
        time.sleep(0.01)


# -- the token --------------------------------------------------------------------------------
def test_a_token_has_the_events_methods_on_its_byte():
    token = CancelToken()
    assert not token.is_set() and token.flag[0] == 0 and not token.wait(0)
    threading.Timer(0.05, token.set).start()
    assert token.wait(60)
    assert token.is_set() and token.flag[0] == 1
    token.clear()
    assert not token.is_set() and token.flag[0] == 0


def test_a_linked_byte_is_set_with_the_token_and_only_while_linked():
    token = CancelToken()
    other = CancelToken().flag
    with token.linked(other):
        token.set()
    assert other[0] == 1
    token.clear()
    late = CancelToken().flag
    with token.linked(late):
        pass
    token.set()
    assert late[0] == 0  # no longer linked
    already = CancelToken().flag
    with token.linked(already):  # a token set before the link sets the byte on entry
        assert already[0] == 1


def test_only_a_shared_token_crosses_to_a_process_and_only_when_one_starts():
    with pytest.raises(TypeError):
        pickle.dumps(CancelToken())
    # its shared memory is handed over as a process starts, never in a message
    with pytest.raises((RuntimeError, pickle.PicklingError)):
        pickle.dumps(CancelToken.shared(context()))


def test_a_shared_token_set_in_a_worker_is_set_here():
    token = CancelToken.shared(context())
    proc = context().Process(target=runtime_tasks.set_token, args=(token,))
    proc.start()
    proc.join(60)
    assert proc.exitcode == 0
    assert token.is_set() and token.wait(0)


# -- one step to the kernel -------------------------------------------------------------------
def test_the_kernels_poll_the_tokens_own_byte_with_no_watcher_thread():
    token = CancelToken()
    assert runtime_tasks.kernel_reads(token) == (True, False)
    event = threading.Event()  # a library caller's event still gets a watcher
    assert runtime_tasks.kernel_reads(event) == (False, True)


def test_a_cancel_stops_a_running_fill_here_without_a_watcher_thread():
    src, tgt = runtime_tasks._curves(runtime_tasks.N_BIG)
    token = CancelToken()
    threads_at_cancel = []

    def cancel_soon():
        time.sleep(0.05)
        threads_at_cancel.extend(t.name for t in threading.enumerate())
        token.set()

    timer = threading.Thread(target=cancel_soon)
    timer.start()
    with pytest.raises(Cancelled):
        solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=runtime_tasks.NBHD_BIG,
                 cancel=token)
    timer.join()
    assert threads_at_cancel and "dp-cancel" not in threads_at_cancel


@pytest.mark.parametrize("where", ["thread", "process"])
def test_a_cancel_reaches_the_running_kernel(where, worker):
    runner = InThread() if where == "thread" else worker
    token = CancelToken()
    said = []

    def progress(item):
        said.append(item)
        token.set()  # the fill is about to run: cancel it

    with pytest.raises(Cancelled):
        runner.call(runtime_tasks.long_fill_after_saying_started,
                    kwargs={"progress": PROGRESS, "cancel": CANCEL}, cancel=token,
                    progress=progress)
    assert said == [("started",)]
    # the next call's kernels read a byte of its own (the worker's shared one, cleared)
    fresh = CancelToken()
    assert runner.call(runtime_tasks.kernel_reads, kwargs={"cancel": CANCEL},
                       cancel=fresh) == (True, False)
    assert runner.call(runtime_tasks.is_set, kwargs={"cancel": CANCEL}, cancel=fresh) is False


def test_a_plain_event_still_cancels_a_call_in_the_worker(worker):
    event = threading.Event()
    with pytest.raises(Cancelled):
        worker.call(runtime_tasks.long_fill_after_saying_started,
                    kwargs={"progress": PROGRESS, "cancel": CANCEL}, cancel=event,
                    progress=lambda item: event.set())


# -- spawn, and the "worker died" rule --------------------------------------------------------
def test_the_worker_is_spawned_not_forked(worker, monkeypatch):
    monkeypatch.setattr(runtime_tasks, "MARK", "set in the parent")
    assert worker.call(runtime_tasks.mark) is None  # a forked child would see the parent's
    assert isinstance(worker.process, multiprocessing.context.SpawnProcess)
    assert context().get_start_method() == "spawn"


def test_a_worker_killed_between_calls_is_replaced_by_the_next_call():
    w = WarmWorker("killed-idle")
    try:
        assert w.call(operator.add, (1, 1)) == 2
        first = w.process
        first.kill()
        first.join(60)
        assert w.call(operator.add, (2, 2)) == 4
        assert w.starts == 2 and w.process is not first and w.alive
    finally:
        w.close()


def test_a_worker_killed_under_a_call_fails_that_call_and_is_replaced():
    w = WarmWorker("killed-busy")
    outcome = []

    def run():
        try:
            w.call(time.sleep, (120,))
        except BaseException as exc:  # recorded for the test
            outcome.append(exc)

    try:
        w.wait_ready()
        th = threading.Thread(target=run)
        th.start()
        _wait_until(lambda: w.busy)
        w.process.kill()
        th.join(60)
        assert not th.is_alive()
        assert len(outcome) == 1 and isinstance(outcome[0], WorkerStopped)
        assert not isinstance(outcome[0], Cancelled)
        assert w.call(operator.mul, (6, 7)) == 42
        assert w.starts == 2
    finally:
        w.close()


# -- the collections' pool: the same token ----------------------------------------------------
def test_a_pool_workers_kernels_poll_the_jobs_shared_byte():
    from morph_app.runtime.worker_pool import WorkerPool

    seen = []
    with WorkerPool(None, jobs=2) as pool:
        pool.run(runtime_tasks.kernel_reads_task, [0, 1], on_chunk=lambda c, r: seen.extend(r))
    assert seen == [(True, False), (True, False)]


def test_a_callers_token_reaches_the_kernel_running_in_a_pool_worker(tmp_path, monkeypatch):
    from morph_app.runtime import worker_pool as workers

    # after the cancel the chunk may take as long as it likes to end: whether its kernel
    # saw the cancel or ran to the end, it says so itself
    monkeypatch.setattr(workers, "DRAIN_SECONDS", 120.0)
    started = tmp_path / "started"
    token = CancelToken()

    def cancel_once_started():
        _wait_until(started.exists, limit_s=120)
        token.set()

    handed_in = []
    setter = threading.Thread(target=cancel_once_started)
    setter.start()
    with workers.WorkerPool(str(started), jobs=2) as pool, pytest.raises(Cancelled):
        pool.run(runtime_tasks.fill_until_cancelled, [0], cancel=token,
                 on_chunk=lambda chunk, results: handed_in.extend(results))
    setter.join()
    assert handed_in == []
    assert (tmp_path / "started.outcome").read_text() == "cancelled"


def test_no_worker_starts_from_an_unguarded_main_script(tmp_path, monkeypatch):
    import sys
    import types

    from morph_app.runtime import WorkerUnavailable

    script = tmp_path / "job.py"
    script.write_text("from morph_app.runtime import WarmWorker\nWarmWorker().call(print)\n")
    main = types.ModuleType("__main__")
    main.__file__, main.__spec__ = str(script), None
    monkeypatch.setitem(sys.modules, "__main__", main)
    w = WarmWorker("unguarded")
    with pytest.raises(WorkerUnavailable, match="guard"):
        w.call(operator.add, (1, 2))  # the child would run the script again
    assert w.process is None and w.starts == 0
