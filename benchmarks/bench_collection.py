"""Distance matrices of collections: speed on all cores and on Dask, and retrieval quality.

1. **Speed** — 60 closed curves at N = 100 (1 770 pairs): total time serial (``jobs=1``),
   on every core (``jobs=cores``) and through a Dask ``LocalCluster`` of one single-threaded
   process per core; pairs per second per core, parallel efficiency (serial time / (cores ×
   parallel time), target ≥ 80 %), and from the measured per-pair cost the projected time of
   10 000 shapes (≈ 5·10⁷ pairs) on a 64-core cluster at the measured efficiency. Also the
   cancel latency: how long after ``cancel.set()`` the call returns with every worker gone.
2. **Quality** — synthetic labelled families (shape classes; each member with a random
   warp, seed, rotation, scale, position and noise): leave-one-out 1-nearest-neighbour
   accuracy of the elastic distance against the Procrustes distance of the point sets
   (``scipy.spatial.procrustes`` on the points as sampled, i.e. index correspondence).

Run: ``python benchmarks/bench_collection.py [--quick]`` (``--quick``: 12 curves and small
families, a minute or two; the full run takes minutes on two cores). Timings need a quiet
machine; the script prints the machine line with its table.
"""

from __future__ import annotations

import multiprocessing
import sys
import threading
import time

import numpy as np
from _common import machine, quiet, table

from morph_app.collections import distance_matrix
from morph_app.core.errors import Cancelled
from morph_app.runtime.worker_pool import default_jobs


def closed_family(rng, n_curves, n_points=100):
    """Random smooth closed curves (star-shaped blobs with a few Fourier bumps)."""
    th = np.linspace(0, 2 * np.pi, n_points, endpoint=False)
    out = []
    for _ in range(n_curves):
        r = 1.0 + sum(rng.uniform(0.0, 0.25 / k) * np.cos(k * th + rng.uniform(0, 2 * np.pi))
                      for k in range(2, 6))
        out.append(np.c_[r * np.cos(th), r * np.sin(th)])
    return out


def speed(n_curves: int, n_samples: int, jobs: int) -> list:
    rng = np.random.default_rng(0)
    curves = closed_family(rng, n_curves)
    pairs = n_curves * (n_curves - 1) // 2
    opts = dict(closed=True, n_samples=n_samples)
    rows = []
    t0 = time.perf_counter()
    serial = distance_matrix(curves, jobs=1, **opts)
    t_serial = time.perf_counter() - t0
    per_pair = t_serial / pairs
    rows.append(["serial (jobs=1)", 1, f"{t_serial:.1f}", f"{pairs / t_serial:.2f}", "100 %"])
    t0 = time.perf_counter()
    par = distance_matrix(curves, jobs=jobs, **opts)
    t_par = time.perf_counter() - t0
    assert np.array_equal(par, serial), "parallel matrix differs from the serial one"
    eff = t_serial / (jobs * t_par)
    rows.append([f"processes (jobs={jobs})", jobs, f"{t_par:.1f}",
                 f"{pairs / t_par / jobs:.2f}", f"{100 * eff:.0f} %"])
    eff_dask = None
    try:
        import distributed
    except ImportError:
        rows.append(["Dask LocalCluster", "-", "not installed", "-", "-"])
    else:
        with distributed.LocalCluster(processes=True, n_workers=jobs, threads_per_worker=1,
                                      dashboard_address=None) as cluster, \
                distributed.Client(cluster) as client:
            distance_matrix(curves[:3], client=client, **opts)  # workers import and warm up
            t0 = time.perf_counter()
            dd = distance_matrix(curves, client=client, **opts)
            t_dask = time.perf_counter() - t0
        assert np.array_equal(dd, serial), "Dask matrix differs from the serial one"
        eff_dask = t_serial / (jobs * t_dask)
        rows.append([f"Dask LocalCluster ({jobs} × 1 thread)", jobs, f"{t_dask:.1f}",
                     f"{pairs / t_dask / jobs:.2f}", f"{100 * eff_dask:.0f} %"])
    t0 = time.perf_counter()
    distance_matrix(curves[:3], jobs=jobs, **opts)
    t_start = time.perf_counter() - t0 - 3 * per_pair / jobs
    print(f"\n### {n_curves} closed curves, N = {n_samples}: {pairs} pairs "
          f"({per_pair * 1e3:.0f} ms a pair serial; starting {jobs} worker processes "
          f"costs about {t_start:.1f} s, part of the processes row)\n")
    print(table(["run", "cores", "seconds", "pairs/s per core", "efficiency"], rows))
    big = 10_000 * 9_999 // 2
    for name, e in (("processes", eff), ("Dask", eff_dask)):
        if e is not None:
            hours = big * per_pair / (64 * min(e, 1.0)) / 3600
            print(f"\nprojected, 10 000 shapes ({big:.2e} pairs) on 64 cores at the {name} "
                  f"efficiency ({100 * e:.0f} %): {hours:.1f} h")
    return curves


def cancel_latency(curves, n_samples: int, jobs: int) -> None:
    cancel = threading.Event()
    result = {}

    def run():
        try:
            distance_matrix(curves, closed=True, n_samples=n_samples, jobs=jobs,
                            cancel=cancel)
        except Cancelled:
            result["returned"] = time.perf_counter()

    th = threading.Thread(target=run)
    th.start()
    time.sleep(4.0)  # workers started and busy
    set_at = time.perf_counter()
    cancel.set()
    th.join()
    alive = len(multiprocessing.active_children())
    if "returned" in result:
        print(f"\ncancel: returned {result['returned'] - set_at:.2f} s after cancel.set(), "
              f"{alive} worker processes left")
    else:
        print("\ncancel: the job finished before the cancel (use more curves)")


# -- quality ---------------------------------------------------------------------------------
def labelled_families(rng, n_classes: int, per_class: int, n_points: int = 100,
                      noise: float = 0.01):
    """Shape classes (fixed Fourier bumps each) and members with random nuisances."""
    protos = []
    for _ in range(n_classes):
        coef = [(k, rng.uniform(0.05, 0.3 / k), rng.uniform(0, 2 * np.pi)) for k in range(2, 6)]
        protos.append(coef)
    curves, labels = [], []
    for c, coef in enumerate(protos):
        for _ in range(per_class):
            u = np.linspace(0, 1, n_points, endpoint=False)
            warp = u + rng.uniform(-0.05, 0.05) * np.sin(2 * np.pi * u)
            t = 2 * np.pi * np.mod(warp + rng.uniform(0, 1), 1.0)      # warp and seed
            jitter = [(k, a * rng.uniform(0.85, 1.15), p + rng.normal(0, 0.1))
                      for k, a, p in coef]                              # within-class spread
            r = 1.0 + sum(a * np.cos(k * t + p) for k, a, p in jitter)
            pts = np.c_[r * np.cos(t), r * np.sin(t)]
            ang = rng.uniform(-np.pi, np.pi)
            rot = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
            pts = rng.uniform(0.5, 2.0) * pts @ rot.T + rng.normal(size=2)
            pts += noise * rng.normal(size=pts.shape)
            curves.append(pts)
            labels.append(c)
    return curves, np.array(labels)


def loo_1nn(D: np.ndarray, labels: np.ndarray) -> float:
    D = D.copy()
    np.fill_diagonal(D, np.inf)
    return float(np.mean(labels[np.argmin(D, axis=1)] == labels))


def procrustes_matrix(curves) -> np.ndarray:
    from scipy.spatial import procrustes

    n = len(curves)
    D = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1, n):
            D[i, j] = D[j, i] = np.sqrt(procrustes(curves[i], curves[j])[2])
    return D


def quality(n_classes: int, per_class: int, n_samples: int, jobs: int) -> None:
    rng = np.random.default_rng(1)
    curves, labels = labelled_families(rng, n_classes, per_class)
    t0 = time.perf_counter()
    D = distance_matrix(curves, closed=True, n_samples=n_samples, jobs=jobs)
    seconds = time.perf_counter() - t0
    P = procrustes_matrix(curves)
    print(f"\n### leave-one-out 1-NN accuracy: {n_classes} classes × {per_class} "
          f"(random warp, seed, rotation, scale, noise), N = {n_samples}\n")
    print(table(["distance", "1-NN accuracy"],
                [["elastic (distance_matrix)", f"{100 * loo_1nn(D, labels):.0f} %"],
                 ["Procrustes of the point sets", f"{100 * loo_1nn(P, labels):.0f} %"]]))
    print(f"\n(elastic matrix: {seconds:.1f} s on {jobs} processes)")


def main(argv) -> None:
    quiet()
    quick = "--quick" in argv
    jobs = default_jobs()
    print(f"machine: {machine()}; workers: {jobs}")
    curves = speed(12 if quick else 60, 100, jobs)
    cancel_latency(closed_family(np.random.default_rng(2), 30), 100, jobs)
    del curves
    if quick:
        quality(3, 5, 60, jobs)
    else:
        quality(5, 12, 100, jobs)


if __name__ == "__main__":
    main(sys.argv[1:])
