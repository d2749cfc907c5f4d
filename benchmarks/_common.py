"""Shared helpers for the benchmarks: random smooth curves, timing, tables, machine line."""

from __future__ import annotations

import os
import platform
import time
import warnings

import numpy as np


def smooth_curve(rng, n, d=2, modes=4, closed=False):
    t = np.linspace(0.0, 1.0, n, endpoint=not closed)
    pts = np.zeros((n, d))
    for k in range(1, modes + 1):
        a = rng.normal(size=d) / k**1.5
        b = rng.normal(size=d) / k**1.5
        pts += np.outer(np.cos(2 * np.pi * k * t), a) + np.outer(np.sin(2 * np.pi * k * t), b)
    if not closed:
        pts += np.outer(t, rng.normal(size=d) * 2.0)
    return pts


def median_time(fn, repeats=5):
    """Median wall time of ``fn()`` over ``repeats`` runs, and its last result."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"


def table(header, rows) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def quiet():
    warnings.simplefilter("ignore")
