"""Local worker processes: the same numbers as serial, cancel stops them all, keeps the rest."""

import multiprocessing
import threading

import numpy as np
import pytest

from morph_app import Cancelled
from morph_app.collections import distance_matrix
from morph_app.runtime.worker_pool import chunked

N = 30


@pytest.fixture
def no_new_children():
    """Asserts that no process started during the test outlives it (a solver process another
    test file's window left running is not this call's worker)."""
    before = set(multiprocessing.active_children())
    yield
    assert set(multiprocessing.active_children()) <= before


@pytest.fixture
def curves(make_curve):
    return [make_curve(n=40, modes=3, closed=True) for _ in range(6)]


def test_chunks_cover_every_item_once():
    items = list(range(103))
    for workers in (1, 2, 7, 500):
        chunks = chunked(items, workers)
        assert [x for c in chunks for x in c] == items
        assert max(len(c) for c in chunks) <= 16


def test_processes_give_the_serial_matrix(curves, no_new_children):
    serial = distance_matrix(curves, closed=True, n_samples=N, jobs=1)
    parallel = distance_matrix(curves, closed=True, n_samples=N, jobs=2)
    np.testing.assert_array_equal(serial, parallel)


def test_cancel_stops_every_worker_and_keeps_finished_pairs(curves, tmp_path):
    before = set(multiprocessing.active_children())
    path = tmp_path / "d.cache"
    cancel = threading.Event()
    seen = []

    def progress(done, total):
        seen.append(done)
        if done >= 1:
            cancel.set()  # after the first finished chunk

    with pytest.raises(Cancelled):
        distance_matrix(curves, closed=True, n_samples=N, jobs=2, cache=path,
                        progress=progress, cancel=cancel)
    assert set(multiprocessing.active_children()) <= before  # no worker outlives the call
    assert 1 <= seen[-1] < 15
    resumed = []
    D = distance_matrix(curves, closed=True, n_samples=N, jobs=1, cache=path,
                        progress=lambda d, t: resumed.append(d))
    assert resumed[0] == seen[-1]  # what finished before the cancel was kept
    np.testing.assert_array_equal(D, distance_matrix(curves, closed=True, n_samples=N,
                                                     jobs=1))


def test_cancel_before_start_solves_nothing(curves):
    cancel = threading.Event()
    cancel.set()
    with pytest.raises(Cancelled):
        distance_matrix(curves, closed=True, n_samples=N, jobs=1, cancel=cancel)


def test_mean_on_processes_is_the_serial_mean(curves, no_new_children):
    from morph_app.collections import elastic_mean

    here = elastic_mean(curves[:4], closed=True, n_samples=N, jobs=1, tol=1e-3)
    there = elastic_mean(curves[:4], closed=True, n_samples=N, jobs=2, tol=1e-3)
    np.testing.assert_array_equal(here.srv, there.srv)


def test_plain_script_without_main_guard_still_works(tmp_path):
    import subprocess
    import sys

    script = tmp_path / "plain.py"
    script.write_text(
        "import numpy as np\n"
        "from morph_app.collections import distance_matrix\n"
        "t = np.linspace(0, 1, 30)\n"
        "D = distance_matrix([np.c_[t, t ** k] for k in (1, 2, 3)], n_samples=20, jobs=2)\n"
        "print(D[0, 1] > 0)\n")
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "True"
    assert "guard" in out.stderr  # said why it ran serially


def _numba_threads(shared, chunk, cancel):
    import numba

    return [numba.get_num_threads() for _ in chunk]


def test_kernels_are_single_threaded_inside_workers():
    from morph_app.runtime.worker_pool import WorkerPool

    seen = []
    with WorkerPool(None, jobs=2) as pool:
        pool.run(_numba_threads, list(range(4)), on_chunk=lambda c, r: seen.extend(r))
    assert seen == [1, 1, 1, 1]
