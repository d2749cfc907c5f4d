"""Karcher mean of 50 closed curves: time, iterations, convergence; fdasrsf beside it.

Ours: ``elastic_mean(curves, closed=True, n_samples=N)`` on every core (``jobs`` default),
reporting wall time, Karcher steps, alignment passes, the final gradient norm and the mean
squared shape-space distance ``2F``. fdasrsf (where installed): ``fdacurve(beta, mode="C",
N=N).karcher_mean()`` on the same curves, timed, and its mean scored with *our* functional
(aligning every curve to it with ``match`` and the same θ), so both means are compared by
one yardstick.

Run: ``python benchmarks/bench_mean.py [--quick]`` (``--quick``: 10 curves at N = 60).
"""

from __future__ import annotations

import sys
import time

import numpy as np
from _common import machine, quiet, table

from morph_app import Curve
from morph_app.collections import elastic_mean
from morph_app.core.match import match
from morph_app.runtime.worker_pool import default_jobs


def family(rng, n_curves: int, n_points: int = 120):
    """Blobs of one kind: shared bumps with random amplitudes, warps, seeds, rotations."""
    out = []
    for _ in range(n_curves):
        u = np.linspace(0, 1, n_points, endpoint=False)
        t = 2 * np.pi * np.mod(u + 0.04 * rng.uniform(-1, 1) * np.sin(2 * np.pi * u)
                               + rng.uniform(0, 1), 1.0)
        r = 1.0 + rng.uniform(0.1, 0.25) * np.cos(2 * t) + rng.uniform(0.0, 0.12) * np.cos(3 * t)
        pts = np.c_[r * np.cos(t), 0.8 * r * np.sin(t)]
        ang = rng.uniform(-np.pi, np.pi)
        rot = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
        out.append(rng.uniform(0.5, 2.0) * pts @ rot.T)
    return out


def score(mean_curve: Curve, curves, n: int) -> float:
    """Our yardstick: mean θ² over the curves aligned to ``mean_curve`` (θ from match)."""
    thetas = []
    for c in curves:
        e = match(mean_curve, Curve(c, closed=True), n_samples=n).elastic_energy
        thetas.append(2.0 * np.arcsin(min(np.sqrt(e) / 2.0, 1.0)))
    return float(np.mean(np.square(thetas)))


def fdasrsf_mean(curves, n: int):
    try:
        from fdasrsf import fdacurve
    except ImportError:
        return None
    beta = np.stack([np.vstack([c, c[:1]]).T for c in curves], axis=2)  # (d, N + 1, K)
    obj = fdacurve(beta, mode="C", N=n)
    t0 = time.perf_counter()
    obj.karcher_mean()
    seconds = time.perf_counter() - t0
    mean = np.asarray(obj.beta_mean).T[:-1]
    return seconds, Curve(mean, closed=True)


def main(argv) -> None:
    quiet()
    quick = "--quick" in argv
    n_curves, n = (10, 60) if quick else (50, 100)
    jobs = default_jobs()
    curves = family(np.random.default_rng(0), n_curves)
    print(f"machine: {machine()}; workers: {jobs}")
    print(f"\n### Karcher mean of {n_curves} closed curves, N = {n}\n")
    t0 = time.perf_counter()
    m = elastic_mean(curves, closed=True, n_samples=n, jobs=jobs, tol=1e-4)
    seconds = time.perf_counter() - t0
    ours = score(m.mean, curves, n)
    rows = [["morph_app elastic_mean", f"{seconds:.1f}", m.iterations,
             f"{m.gradient_norms[-1]:.2g}", f"{ours:.5f}", m.message]]
    fd = fdasrsf_mean(curves, n)
    if fd is not None:
        rows.append(["fdasrsf fdacurve.karcher_mean", f"{fd[0]:.1f}", "-", "-",
                     f"{score(fd[1], curves, n):.5f}", ""])
    print(table(["method", "seconds", "steps", "|grad|", "mean θ² (ours)", "note"], rows))
    print("\nhistory F:", " ".join(f"{f:.5f}" for f in m.history))
    print("gradient norms:", " ".join(f"{g:.2g}" for g in m.gradient_norms))


if __name__ == "__main__":
    main(sys.argv[1:])
