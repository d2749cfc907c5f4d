"""Shared helpers for the benchmarks: random smooth curves, timing, tables, machine line."""

from __future__ import annotations

import os
import platform
import time
import warnings

import numpy as np

from morph_app.core.synthetic import random_smooth_curve

smooth_curve = random_smooth_curve  # the library's generator, shared with the tests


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
