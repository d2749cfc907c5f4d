"""Module-level functions the runtime tests run in worker processes (pickled by name)."""

import numpy as np

import morph_app as ma
from morph_app.core.dp.cancel import CancelFlag
from morph_app.core.dp.solve import solve_dp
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


# -- the one interface on every backend ------------------------------------------------------
def add_and_report(a, b, progress, cancel):
    """Report twice, then the sum and what the kernels would poll for ``cancel``."""
    progress("half", a)
    progress("done", b)
    return a + b, kernel_reads(cancel)


def refuse(value):
    raise ma.InputError(f"refused {value}")


def checks_until_cancelled(progress, cancel):
    """Say "started", then short DP fills (each checks ``cancel`` on entry) until one is
    cancelled; what the last fill's kernels polled (its own byte, no watcher thread)."""
    import threading
    import time

    from morph_app import Cancelled

    src, tgt = _curves(40)
    progress("started")
    end = time.monotonic() + 120
    while time.monotonic() < end:
        try:
            solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=4, cancel=cancel)
        except Cancelled:
            names = [t.name for t in threading.enumerate()]
            return "cancelled", kernel_reads(cancel), bool(cancel.flag[0]), \
                "dp-cancel" in names
    return "never cancelled", None, None, None


def sleep_long(seconds=120):
    import time

    time.sleep(seconds)
    return "slept"


def pid_of_this_process():
    import os

    return os.getpid()


# -- the warm-up's compile child --------------------------------------------------------------
WARMUP_FILE_ENV = "MORPH_APP_TEST_WARMUP_FILE"


def record_compile_child():
    """A compile child's stand-in: write this process's id and its parent's to the file the
    environment names (a spawned child inherits it)."""
    import multiprocessing
    import os
    from pathlib import Path

    parent = multiprocessing.parent_process()
    Path(os.environ[WARMUP_FILE_ENV]).write_text(
        f"{os.getpid()} {parent.pid if parent is not None else -1}")


def record_then_compile_for_ever():
    """Record (as above), then "compile" for two minutes: only a kill ends it in time."""
    import time

    record_compile_child()
    time.sleep(120)


def checks_until_cancelled_task(shared, chunk, cancel):
    """A collection task: touch the file ``shared`` names, then
    :func:`checks_until_cancelled` per item (its outcome is the item's result, so a
    cancelled chunk still hands it in)."""
    from pathlib import Path

    return [checks_until_cancelled(lambda *_: Path(shared).touch(), cancel) for _ in chunk]
