"""One uniform-grid fill within a band: serial, or pipelined over the cores, and cancellable."""

from __future__ import annotations

import os

import numpy as np

from .band import Band
from .cancel import CancelFlag
from .kernel_tier import uniform_fill
from .parallel import fill_uniform_pipelined
from .prepare import Grids, KernelLandmarks

__all__ = ["PARALLEL_MIN_WORK", "WATCH_MIN_WORK", "fill_band", "workers"]

# Work (piece terms summed) above which a fill uses all cores / a cancel watcher: about 10 ms.
PARALLEL_MIN_WORK = 2.0e7
WATCH_MIN_WORK = 2.0e7
MAX_WORKERS = 8


def workers() -> int:
    """CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on every platform
        return os.cpu_count() or 1


def fill_band(g: Grids, stencil: tuple, lm: KernelLandmarks, band: Band,
              parallel: bool | None, cancel, H: np.ndarray, pred: np.ndarray,
              contract: bool = True) -> None:
    """Fill ``H``, ``pred`` (M + 1, N + 1), fresh from :func:`prepare.new_tables`, within
    ``band`` on uniform grids.

    The full grid runs on all cores where it pays (``parallel=None``) or where asked; a band
    is narrow and runs on one. ``cancel`` (with ``is_set()``) is polled while it runs;
    ``contract=False`` is the uncontracted reference of the tests.
    """
    work = band.cells() * (len(stencil[2]) + 2 * len(stencil[0]))
    full = bool(np.all(band.lo == 0) and np.all(band.hi == len(g.u) - 1))
    if parallel is None:
        parallel = work >= PARALLEL_MIN_WORK
    n_workers = min(workers(), MAX_WORKERS) if parallel and full else 1
    with CancelFlag(cancel, watch=work >= WATCH_MIN_WORK) as flag:
        args = (g.t, g.u, g.gram, g.a_sum, g.b_sum, stencil, lm.marks, lm.flags, band.lo,
                band.hi, contract, flag.array, H, pred)
        kernel = uniform_fill()
        if n_workers > 1:
            fill_uniform_pipelined(args, len(g.t), len(g.u), n_workers, kernel)
        else:
            kernel(*args, 1, len(g.t), 0, len(g.u))
        flag.check()
