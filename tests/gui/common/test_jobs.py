"""The one worker mechanism: latest wins, stale results dropped, cancel, progress, shutdown."""

import threading
import time

import pytest

from morph_app import Cancelled, InputError
from morph_app.gui.common.jobs import JobRunner, live_jobs


@pytest.fixture
def runner(qtbot):
    r = JobRunner("test")
    yield r
    r.shutdown(5.0)
    qtbot.waitUntil(lambda: not live_jobs(), timeout=5000)


def _collect(runner):
    got = {"result": [], "failed": [], "cancelled": [], "progress": [], "busy": []}
    runner.sigResult.connect(lambda rid, v: got["result"].append((rid, v)))
    runner.sigFailed.connect(lambda rid, m: got["failed"].append((rid, m)))
    runner.sigCancelled.connect(lambda rid: got["cancelled"].append(rid))
    runner.sigProgress.connect(lambda rid, b: got["progress"].append((rid, list(b))))
    runner.sigBusy.connect(got["busy"].append)
    return got


def _until_cancelled(value):
    def body(ctx):
        while not ctx.cancelled:
            time.sleep(0.002)
        ctx.check()
        return value
    return body


def test_supersede_cancels_the_running_job_and_only_the_newest_is_shown(qtbot, runner):
    got = _collect(runner)
    r1 = runner.submit(_until_cancelled("old"))
    r2 = runner.submit(lambda ctx: "mid")
    r3 = runner.submit(lambda ctx: "new")
    qtbot.waitUntil(lambda: runner.idle, timeout=5000)
    qtbot.wait(20)
    assert r1 < r2 < r3
    assert got["result"] == [(r3, "new")]  # the superseded and the replaced never show
    assert got["cancelled"] == [] and got["busy"][0] is True and got["busy"][-1] is False


def test_without_supersede_the_running_result_shows_then_the_newest(qtbot, runner):
    got = _collect(runner)
    gate = threading.Event()
    r1 = runner.submit(lambda ctx: gate.wait(5) and "first")
    runner.submit(lambda ctx: "dropped", supersede=False)
    r3 = runner.submit(lambda ctx: "last", supersede=False)
    gate.set()
    qtbot.waitUntil(lambda: runner.idle and len(got["result"]) == 2, timeout=5000)
    assert got["result"] == [(r1, "first"), (r3, "last")]


def test_cancel_reports_once_and_failures_are_words(qtbot, runner):
    got = _collect(runner)
    rid = runner.submit(_until_cancelled("never"))
    qtbot.waitUntil(lambda: runner.busy, timeout=5000)
    runner.cancel()
    qtbot.waitUntil(lambda: runner.idle, timeout=5000)
    qtbot.wait(20)
    assert got["cancelled"] == [rid] and got["result"] == []

    def bad(ctx):
        raise InputError("the curve is empty")

    rid = runner.submit(bad)
    qtbot.waitUntil(lambda: bool(got["failed"]), timeout=5000)
    assert got["failed"] == [(rid, "the curve is empty")]

    def bug(ctx):
        raise ZeroDivisionError("oops")

    rid = runner.submit(bug)
    qtbot.waitUntil(lambda: len(got["failed"]) == 2, timeout=5000)
    assert got["failed"][-1][0] == rid and "ZeroDivisionError: oops" in got["failed"][-1][1]


def test_progress_arrives_in_batches_and_every_item_once(qtbot, runner):
    got = _collect(runner)
    runner.progress_interval = 0.05

    def body(ctx):
        for k in range(40):
            ctx.progress(k)
            time.sleep(0.005)
        return "done"

    runner.submit(body)
    qtbot.waitUntil(lambda: bool(got["result"]), timeout=5000)
    items = [k for _rid, batch in got["progress"] for k in batch]
    assert items == list(range(40))
    assert 1 < len(got["progress"]) < 40  # batched, not one signal per item


def test_shutdown_joins_and_refuses_new_jobs(qtbot, runner):
    got = _collect(runner)
    runner.submit(_until_cancelled("never"))
    qtbot.waitUntil(lambda: runner.busy, timeout=5000)
    assert runner.shutdown(5.0)
    assert not live_jobs()
    assert runner.submit(lambda ctx: 1) == 0
    qtbot.wait(30)
    assert got["result"] == [] and got["cancelled"] == []


def test_check_raises_cancelled():
    from morph_app.gui.common.jobs import JobContext

    ev = threading.Event()
    ctx = JobContext(1, ev, lambda batch: None)
    ctx.check()
    ev.set()
    with pytest.raises(Cancelled):
        ctx.check()


def _job_threads(name):
    return [t for t in threading.enumerate() if t.name == f"morph-app {name}"]


def test_the_idle_thread_runs_the_next_job_and_the_runner_reports_idle_between(qtbot):
    runner = JobRunner("reuse")  # a name of its own: no other test's thread counts
    got = _collect(runner)
    r1 = runner.submit(lambda ctx: threading.get_ident())
    qtbot.waitUntil(lambda: runner.idle and len(got["result"]) == 1, timeout=5000)
    assert got["busy"] == [True, False]  # idle between jobs, though its thread waits on
    assert len(_job_threads("reuse")) == 1
    r2 = runner.submit(lambda ctx: threading.get_ident())
    qtbot.waitUntil(lambda: runner.idle and len(got["result"]) == 2, timeout=5000)
    (id1, t1), (id2, t2) = got["result"]
    assert (id1, id2) == (r1, r2)
    assert t1 == t2  # the same thread: no thread start on the UI thread for the second
    assert got["busy"] == [True, False, True, False]
    assert len(_job_threads("reuse")) == 1
    assert runner.shutdown(5.0)


def test_an_idle_thread_ends_after_its_linger_time_and_at_shutdown(qtbot, monkeypatch):
    from morph_app.gui.common import jobs

    monkeypatch.setattr(jobs, "LINGER_S", 0.15)
    a, b = JobRunner("linger-a"), JobRunner("linger-b")
    for r in (a, b):
        r.submit(lambda ctx: 1)
    qtbot.waitUntil(lambda: a.idle and b.idle, timeout=5000)
    qtbot.waitUntil(lambda: not _job_threads("linger-a"), timeout=5000)  # linger time up
    # a job after that starts a new thread and still runs
    got = _collect(a)
    a.submit(lambda ctx: "again")
    qtbot.waitUntil(lambda: [v for _rid, v in got["result"]] == ["again"], timeout=5000)
    monkeypatch.setattr(jobs, "LINGER_S", 30.0)
    b.submit(lambda ctx: 2)
    qtbot.waitUntil(lambda: b.idle, timeout=5000)
    assert b.shutdown(5.0) and a.shutdown(5.0)
    # the shutdown wakes the idle thread: it ends now, not after its 30 s
    qtbot.waitUntil(lambda: not _job_threads("linger-b") and not _job_threads("linger-a"),
                    timeout=5000)


def test_a_job_handed_to_the_idle_thread_just_before_shutdown_still_finishes(qtbot):
    # the idle thread wakes for the job and finds the runner closed: the job (cancelled by
    # the shutdown) must still run and finish, or it would count as running for ever
    r = JobRunner("handoff")
    r.submit(lambda ctx: 1)
    qtbot.waitUntil(lambda: r.idle, timeout=5000)
    assert _job_threads("handoff")  # idle, waiting for the next job
    for _ in range(20):
        r._closed = False  # reopen (a test of the hand-off alone)
        r.submit(lambda ctx: 1)
        qtbot.waitUntil(lambda: r.idle, timeout=5000)  # its thread waits for the next job
        seen = []
        r.submit(lambda ctx, seen=seen: seen.append(ctx.cancelled))
        r.shutdown(5.0)
        qtbot.waitUntil(lambda: not live_jobs(), timeout=5000)
        assert seen in ([True], [False])  # it ran, once


def test_an_older_jobs_idle_signal_never_ends_busy_before_the_newest_result(qtbot, runner):
    got = []
    runner.sigBusy.connect(lambda b: got.append(("busy", b)))
    runner.sigResult.connect(lambda rid, v: got.append(("result", v)))
    runner.submit(lambda ctx: 1)
    time.sleep(0.05)  # job 1 ran; its idle signal waits for the event loop
    runner.submit(lambda ctx: 2)  # handed to the waiting thread
    time.sleep(0.05)  # job 2 ran too, before the UI thread saw either end
    qtbot.waitUntil(lambda: runner.idle, timeout=5000)
    assert got == [("busy", True), ("result", 2), ("busy", False)]
