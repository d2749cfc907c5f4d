"""Both cores on one uniform-grid fill: a pipeline over column blocks.

Every DP step moves at least one row and one column, so a cell needs only cells above it and
to its left. Worker ``c`` owns the column block ``c`` and fills it strip by strip (a strip is
``TILE_ROWS`` rows); strip ``s`` of block ``c`` needs strip ``s`` of block ``c - 1`` and its
own earlier strips, nothing else. Worker 0 never waits; worker ``c`` runs one strip behind
worker ``c - 1``. This is the block wavefront over anti-diagonals, with one wait per strip
on a neighbour instead of a barrier per diagonal, so a core taken by another process delays
only its own block (a barrier-per-diagonal numba ``prange`` wavefront ran 1.5–4x slower than
one core on a loaded 2-core machine). The kernel releases the GIL, so plain threads share
the work.
"""

from __future__ import annotations

import threading

from .kernels import TILE_ROWS, fill_uniform

__all__ = ["fill_uniform_pipelined"]

MIN_BLOCK_COLS = 64  # narrower blocks cost more in waits than they gain


class _Progress:
    """Strips finished per column block, and the first error of any worker."""

    def __init__(self, n_blocks: int):
        self.done = [0] * n_blocks
        self.error: BaseException | None = None
        self.cond = threading.Condition()

    def wait_for(self, block: int, strips: int) -> bool:
        """Wait until ``block`` has finished ``strips`` strips; False if a worker failed."""
        with self.cond:
            self.cond.wait_for(lambda: self.done[block] >= strips or self.error is not None)
            return self.error is None

    def finish(self, block: int, strips: int) -> None:
        with self.cond:
            self.done[block] = strips
            self.cond.notify_all()

    def fail(self, error: BaseException) -> None:
        with self.cond:
            if self.error is None:
                self.error = error
            self.cond.notify_all()


def _work(block: int, cols: tuple[int, int], args: tuple, n_rows: int,
          progress: _Progress, kernel=fill_uniform) -> None:
    try:
        for s, r0 in enumerate(range(1, n_rows, TILE_ROWS)):
            if block > 0 and not progress.wait_for(block - 1, s + 1):
                return
            kernel(*args, r0, min(n_rows, r0 + TILE_ROWS), *cols)
            progress.finish(block, s + 1)
    except BaseException as exc:  # handed to the calling thread, which re-raises it
        progress.fail(exc)


def fill_uniform_pipelined(args: tuple, n_rows: int, n_cols: int, n_workers: int,
                           kernel=fill_uniform) -> None:
    """Fill the whole table with ``n_workers`` threads (the caller's thread is worker 0).

    ``args`` are :func:`kernels.fill_uniform`'s arguments up to ``pred``; the column
    blocks are equal, since every cell of a full uniform grid costs the same. ``kernel`` is
    any fill with that signature (``band_fill.fill_banded`` for banded storage).
    """
    n_workers = max(1, min(n_workers, n_cols // MIN_BLOCK_COLS))
    edges = [round(c * n_cols / n_workers) for c in range(n_workers + 1)]
    progress = _Progress(n_workers)
    threads = [threading.Thread(target=_work, name=f"dp-block-{c}", daemon=True,
                                args=(c, (edges[c], edges[c + 1]), args, n_rows, progress,
                                      kernel))
               for c in range(1, n_workers)]
    for th in threads:
        th.start()
    _work(0, (edges[0], edges[1]), args, n_rows, progress, kernel)
    for th in threads:
        th.join()
    if progress.error is not None:
        raise progress.error
