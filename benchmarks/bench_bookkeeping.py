"""The bookkeeping of a collection job at scale (issue 35, item 6), solver stubbed out.

``distance_matrix(..., cache=...)`` over ``n`` tiny curves with ``solve_pairs`` replaced by
a stub that returns a distance per pair at once, so what is measured is everything but the
solves: generating the pairs, handing them to the workers in batches, filling the pair
table, appending the cache in blocks, reading it back on a resumed run. Per ``n``: the
seconds of the first run and of a run read wholly from the cache, the peak of Python's
traced memory beyond the ``n × n`` result (``tracemalloc``, which numpy reports to), and the
size of the cache file. The peak is what the issue asked to bound independently of the
number of pairs: the collection, the batches in flight (``BATCH_PER_WORKER`` pairs per
worker) and the cache's buffer (``FLUSH_RECORDS`` records), plus transient ``O(n)``
rows.

Run: ``python benchmarks/bench_bookkeeping.py [--sizes 250 500 1000 2000]`` (2000 items:
2·10⁶ pairs, about a minute).
"""

from __future__ import annotations

import argparse
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
from _common import machine, table

from morph_app.collections import distance_matrix
from morph_app.collections import distances as distances_module


def stub(problem, chunk, cancel):
    """A distance per pair without solving: symmetric in (i, j), distinct per pair."""
    return [1.0 + abs(i - j) + 1e-3 * (i + j) for i, j in chunk]


def run(n: int, folder: Path) -> list:
    rng = np.random.default_rng(n)
    items = [rng.normal(size=(8, 2)) for _ in range(n)]
    cache = folder / f"d{n}.cache"
    pairs = n * (n - 1) // 2
    rows = []
    for label in ("first run", "from the cache"):
        tracemalloc.start()
        base = tracemalloc.get_traced_memory()[0]
        t0 = time.perf_counter()
        D = distance_matrix(items, n_samples=8, jobs=1, cache=cache)
        seconds = time.perf_counter() - t0
        peak = tracemalloc.get_traced_memory()[1] - base
        tracemalloc.stop()
        beyond = peak - D.nbytes
        i, j = n // 3, n - 1
        assert D[i, j] == stub(None, [(i, j)], None)[0]
        rows.append([n, f"{pairs:,}", label, f"{seconds:.1f}", f"{1e6 * seconds / pairs:.2f}",
                     f"{D.nbytes / 2**20:.0f}", f"{beyond / 2**20:.1f}",
                     f"{cache.stat().st_size / 2**20:.0f}"])
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[250, 500, 1000, 2000])
    args = parser.parse_args()
    distances_module.solve_pairs = stub
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for n in args.sizes:
            rows += run(n, Path(d))
    print(machine())
    print(table(["items", "pairs", "run", "s", "µs/pair", "result MB",
                 "peak beyond result MB", "cache MB"], rows))


if __name__ == "__main__":
    main()
