"""Module-level functions the runtime tests run in worker processes (pickled by name)."""

import numpy as np

import morph_app as ma
from morph_app.core.dp import solve_dp
from morph_app.core.dp_cancel import CancelFlag
from morph_app.core.sampling import matching_grid, sample_for_matching

#: set by a test in its own process; a spawned worker imports this module afresh
MARK = None

# large enough that the fill cannot finish before a cancel arrives (seconds of work)
N_BIG = 1500
NBHD_BIG = 20


def mark():
    return MARK


def _curves(n: int):
    t = np.linspace(0.0, 2.0 * np.pi, 60)
    a = np.column_stack([np.cos(t) + 0.2 * np.cos(3 * t), np.sin(t)])
    b = np.column_stack([np.cos(t), np.sin(t) + 0.3 * np.sin(2 * t)])
    grid = matching_grid(n, False, ())
    return sample_for_matching(ma.Curve(a), grid), sample_for_matching(ma.Curve(b), grid)


def long_fill_after_saying_started(progress, cancel):
    """Say "started", then run one DP fill of seconds; "finished" if nothing stopped it."""
    src, tgt = _curves(N_BIG)
    progress("started")
    solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=NBHD_BIG, cancel=cancel)
    return "finished"


def kernel_reads(cancel):
    """What the kernels poll for ``cancel`` here: its own byte, and no watcher thread."""
    flag = CancelFlag(cancel)
    return flag.array is getattr(cancel, "flag", None), flag._watch


def set_token(token):
    token.set()


def is_set(cancel):
    return cancel.is_set()


# -- collection-pool tasks: task(shared, chunk, cancel) -> one result per item ----------------
def kernel_reads_task(shared, chunk, cancel):
    return [kernel_reads(cancel) for _ in chunk]


def fill_until_cancelled(shared, chunk, cancel):
    """Touch the file ``shared`` names, then a long fill per item; writes "cancelled" to
    ``shared`` + ".outcome" once a kernel stopped for the cancel (fewer results then)."""
    from pathlib import Path

    from morph_app import Cancelled

    out = []
    for item in chunk:
        src, tgt = _curves(N_BIG)
        Path(shared).touch()
        try:
            solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=NBHD_BIG,
                     cancel=cancel)
        except Cancelled:
            Path(shared + ".outcome").write_text("cancelled")
            break
        out.append(item)
    return out
