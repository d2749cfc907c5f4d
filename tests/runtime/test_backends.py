"""The runtime's one interface on each backend, a cancel reaching a Dask task, the "worker
died" rule on a local pool, and the warm-up's compile child as a runtime process."""

import os
import signal
import threading
import time

import pytest
import runtime_tasks

from morph_app import Cancelled, InputError
from morph_app.runtime import (
    CANCEL,
    PROGRESS,
    CancelToken,
    DaskPool,
    InThread,
    LocalPool,
    WarmWorker,
    WorkerStopped,
)

distributed = pytest.importorskip("distributed")


def _wait_until(predicate, limit_s=120.0):
    end = time.monotonic() + limit_s
    while not predicate():
        assert time.monotonic() < end, "the condition never came"
        time.sleep(0.01)


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(processes=True, n_workers=1, threads_per_worker=1,
                                       dashboard_address=None)
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


@pytest.fixture(scope="module")
def backends(client):
    made = {"thread": InThread(), "warm worker": WarmWorker("backend-test"),
            "local pool": LocalPool(1, name="backend-test pool"),
            "dask": DaskPool(client)}
    yield made
    for backend in made.values():
        backend.close()


KINDS = ["thread", "warm worker", "local pool", "dask"]


# -- one interface ----------------------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_call_gives_the_value_and_the_progress_in_order_on_every_backend(kind, backends):
    runner = backends[kind]
    token = CancelToken()
    seen = []
    value, reads = runner.call(runtime_tasks.add_and_report, (2, 3),
                               {"progress": PROGRESS, "cancel": CANCEL}, cancel=token,
                               progress=seen.append)
    assert value == 5
    assert seen == [("half", 2), ("done", 3)]
    # wherever it ran, its kernels read a byte of their own: no watcher thread
    assert reads == (True, False)


@pytest.mark.parametrize("kind", ["warm worker", "local pool", "dask"])
def test_no_process_path_gives_its_kernels_a_watcher_thread_even_for_a_plain_event(kind,
                                                                                  backends):
    # a library caller's threading.Event: the process's own token is what ``fn`` gets
    _value, reads = backends[kind].call(runtime_tasks.add_and_report, (1, 1),
                                        {"progress": PROGRESS, "cancel": CANCEL},
                                        cancel=threading.Event())
    assert reads == (True, False)


@pytest.mark.parametrize("kind", KINDS)
def test_submit_gives_a_future_and_an_input_error_stays_one(kind, backends):
    runner = backends[kind]
    seen = []
    future = runner.submit(runtime_tasks.add_and_report, (4, 5),
                           {"progress": PROGRESS, "cancel": CANCEL}, progress=seen.append)
    value, _reads = future.result(timeout=120)
    assert value == 9
    _wait_until(lambda: len(seen) == 2)  # delivered by the backend, in order
    assert seen == [("half", 4), ("done", 5)]
    with pytest.raises(InputError, match="refused 7"):
        runner.submit(runtime_tasks.refuse, (7,)).result(timeout=120)
    with pytest.raises(InputError, match="refused 8"):
        runner.call(runtime_tasks.refuse, (8,))


@pytest.mark.parametrize("kind", ["thread", "local pool", "dask"])
def test_a_call_set_before_it_runs_is_cancelled(kind, backends):
    token = CancelToken()
    token.set()
    with pytest.raises(Cancelled):  # its fill's first check raises, in the backend
        backends[kind].call(runtime_tasks.long_fill_after_saying_started,
                            kwargs={"progress": PROGRESS, "cancel": CANCEL}, cancel=token)


# -- the cancel reaches a Dask task -----------------------------------------------------------
def test_a_callers_token_reaches_a_running_dask_task(backends):
    token = CancelToken()
    said = []

    def progress(item):
        said.append(item)
        token.set()  # the task runs: cancel it

    outcome = backends["dask"].call(runtime_tasks.checks_until_cancelled,
                                    kwargs={"progress": PROGRESS, "cancel": CANCEL},
                                    cancel=token, progress=progress)
    assert said == [("started",)]
    # its kernels read the task token's own byte, which the event set: no watcher thread
    assert outcome == ("cancelled", (True, False), True, False)


def test_stop_reaches_a_running_dask_task(backends):
    runner = backends["dask"]
    said = threading.Event()
    future = runner.submit(runtime_tasks.checks_until_cancelled,
                           kwargs={"progress": PROGRESS, "cancel": CANCEL},
                           progress=lambda item: said.set())
    assert said.wait(120)
    runner.stop(future)
    assert future.result(timeout=120)[0] == "cancelled"


def test_a_collection_jobs_cancel_reaches_its_dask_tasks(client, tmp_path, monkeypatch):
    from morph_app.runtime import worker_pool as workers

    # after the cancel the chunk may take as long as it likes: it says what it saw itself
    monkeypatch.setattr(workers, "DRAIN_SECONDS", 120.0)
    started = tmp_path / "started"
    token = CancelToken()
    handed_in = []

    def cancel_once_started():
        _wait_until(started.exists)
        token.set()

    setter = threading.Thread(target=cancel_once_started)
    setter.start()
    with workers.WorkerPool(str(started), client=client) as pool, pytest.raises(Cancelled):
        pool.run(runtime_tasks.checks_until_cancelled_task, [0], cancel=token,
                 on_chunk=lambda chunk, results: handed_in.extend(results))
    setter.join()
    # the task saw the cancel at a check and said what its kernels polled
    assert handed_in == [("cancelled", (True, False), True, False)]


# -- the "worker died" rule on a local pool ---------------------------------------------------
def test_a_pool_worker_killed_under_a_call_fails_it_and_the_next_call_gets_a_new_one():
    pool = LocalPool(1, name="killed pool")
    try:
        first = pool.call(runtime_tasks.pid_of_this_process)
        future = pool.submit(runtime_tasks.sleep_long)
        _wait_until(lambda: future.running() and pool.processes)
        time.sleep(0.2)  # let the worker take the call (either way the call must fail)
        os.kill(first, signal.SIGKILL)
        with pytest.raises(WorkerStopped):
            future.result(timeout=120)
        second = pool.call(runtime_tasks.pid_of_this_process)
        assert second != first and pool.starts == 2
    finally:
        pool.close()


# -- the warm-up's compile child --------------------------------------------------------------
def _warm_up(monkeypatch, tmp_path, child):
    from morph_app.gui.common import solver_pool
    from morph_app.gui.common.solver_warmup import SolverWarmUp

    monkeypatch.setenv("MORPH_APP_SOLVER_PROCESS", "0")  # compile in a throwaway child
    monkeypatch.setattr(solver_pool, "_unavailable", False)
    record = tmp_path / "child"
    monkeypatch.setenv(runtime_tasks.WARMUP_FILE_ENV, str(record))
    here = []
    warm = SolverWarmUp(None, warm_up=lambda: here.append(os.getpid()),
                        cache_is_cold=lambda: True, compile_child=child)
    return warm, record, here


def test_the_warm_up_compiles_in_a_spawned_runtime_child_then_loads_here(qtbot, tmp_path,
                                                                        monkeypatch):
    warm, record, here = _warm_up(monkeypatch, tmp_path, runtime_tasks.record_compile_child)
    with qtbot.waitSignal(warm.sigDone, timeout=120_000) as done:
        warm.start()
    assert done.args[1] is True  # the cache was cold
    child, parent = map(int, record.read_text().split())
    # a multiprocessing child of this process (a Popen'd interpreter has no parent_process)
    assert parent == os.getpid() and child != os.getpid()
    assert here == [os.getpid()]  # then this process loaded the kernels
    assert not warm._child.alive  # the child was closed once it was done


def test_closing_kills_a_compiling_child_at_once(qtbot, tmp_path, monkeypatch):
    warm, record, here = _warm_up(monkeypatch, tmp_path,
                                  runtime_tasks.record_then_compile_for_ever)
    warm.start()
    qtbot.waitUntil(record.exists, timeout=120_000)
    child = warm._child
    proc = child.process
    warm.stop()
    proc.join(60)  # it would "compile" for two minutes: it was killed
    assert proc.exitcode == -signal.SIGKILL
    warm._thread.join(120)
    assert not warm._thread.is_alive()
    assert here == []  # closed: nothing loads here afterwards
    assert not warm.done
