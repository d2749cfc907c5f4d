"""The same chunks on a Dask cluster (``client=``): a LocalCluster of two processes."""

import threading

import numpy as np
import pytest

from morph_app import Cancelled, InputError
from morph_app.collections import distance_matrix, nearest

distributed = pytest.importorskip("distributed")

N = 30


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(processes=True, n_workers=2, threads_per_worker=1,
                                       dashboard_address=None)
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


@pytest.fixture
def curves(make_curve):
    return [make_curve(n=40, modes=3, closed=True) for _ in range(5)]


def test_cluster_gives_the_serial_matrix_and_neighbours(client, curves):
    D = distance_matrix(curves, closed=True, n_samples=N, client=client)
    np.testing.assert_array_equal(D, distance_matrix(curves, closed=True, n_samples=N, jobs=1))
    hits = nearest(curves[0], curves[1:], k=2, closed=True, n_samples=N, client=client)
    want = sorted((D[0, j], j - 1) for j in range(1, 5))[:2]
    assert [(h.index, h.distance) for h in hits] == [(i, d) for d, i in want]


def test_cluster_cancel(client, curves):
    cancel = threading.Event()

    def progress(done, total):
        if done >= 1:
            cancel.set()

    with pytest.raises(Cancelled):
        distance_matrix(curves, closed=True, n_samples=N, client=client, progress=progress,
                        cancel=cancel)
    # the cluster is still usable afterwards, and gives the serial numbers
    D = distance_matrix(curves[:3], closed=True, n_samples=N, client=client)
    np.testing.assert_array_equal(D, distance_matrix(curves[:3], closed=True, n_samples=N,
                                                     jobs=1))


def test_jobs_and_client_exclude_each_other(client, curves):
    with pytest.raises(InputError, match="not both"):
        distance_matrix(curves, closed=True, client=client, jobs=2)
    with pytest.raises(InputError, match="Client"):
        distance_matrix(curves, closed=True, client="tcp://localhost:8786")


def test_cluster_mean_is_the_serial_mean(client, curves):
    from morph_app.collections import elastic_mean

    here = elastic_mean(curves[:3], closed=True, n_samples=N, jobs=1, tol=1e-3)
    there = elastic_mean(curves[:3], closed=True, n_samples=N, client=client, tol=1e-3)
    np.testing.assert_array_equal(here.srv, there.srv)
    assert here.history == there.history
