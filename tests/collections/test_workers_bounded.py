"""Issue 33 (F4): chunks are submitted as workers free up, and ``jobs`` is bounded by the
machine."""

from __future__ import annotations

import pytest

from morph_app import InputError
from morph_app.runtime import worker_pool as workers
from morph_app.runtime.worker_pool import QUEUED_PER_WORKER, WorkerPool, check_jobs, max_jobs


def _square(shared, chunk, cancel):
    return [x * x for x in chunk]


def test_at_most_a_few_chunks_are_queued_per_worker():
    items = list(range(400))
    seen: dict[int, int] = {}
    with WorkerPool(None, jobs=2) as pool:
        executor = pool._executor
        real_submit = executor.submit
        outstanding = []
        most = [0]

        def submit(*args, **kwargs):
            fut = real_submit(*args, **kwargs)
            outstanding.append(fut)
            most[0] = max(most[0], sum(not f.done() for f in outstanding))
            return fut

        executor.submit = submit
        pool.run(_square, items, on_chunk=lambda c, r: seen.update(zip(c, r, strict=True)))
    assert seen == {x: x * x for x in items}  # every item, once
    chunks = len(workers.chunked(items, 2))
    assert len(outstanding) == chunks > 2 * QUEUED_PER_WORKER
    assert most[0] <= 2 * QUEUED_PER_WORKER  # never every chunk at once


def test_jobs_are_bounded_by_the_cores():
    most = max_jobs()
    assert most >= 2 and check_jobs(most, None) == most
    with pytest.raises(InputError, match=f"between 1 and {most}"):
        check_jobs(most + 1, None)
    with pytest.raises(InputError):
        check_jobs(1024, None)
