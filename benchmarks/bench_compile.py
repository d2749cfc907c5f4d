"""CPU seconds a first solve compiles on an empty numba cache (issue 30, item 1).

Each row is a fresh process with its own empty ``NUMBA_CACHE_DIR`` that runs
:func:`morph_app.runtime.warmup_first.warm_first_solve` for one kind of curves, either on the
app's first-run quick tier (:mod:`morph_app.core.dp.kernel_tier`: the buffered DP fill, what the
app's solve process compiles on a fresh install) or on the fused kernels (what a library
caller's first ``match`` compiles). CPU time of that process (``time.process_time``), so the
figures hold on a busy machine too; the wall time beside it is what this run took. The
background process's share (the closed geodesic, the crossing check) is measured in the
same way by the last row.

Run: ``python benchmarks/bench_compile.py [--repeats K]`` (about a minute a repeat).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

from _common import machine, table

_CODE = """
import sys, time
c0, w0 = time.process_time(), time.perf_counter()
from morph_app.core.dp import kernel_tier
from morph_app.runtime import warmup_first
kind, tier = sys.argv[1], sys.argv[2]
c1 = time.process_time()
if tier == "background":
    warmup_first.warm_closed_extras()
    warmup_first.warm_crossings()
else:
    if tier == "quick":
        kernel_tier.enter_quick()
    warmup_first.warm_first_solve(kind)
print(time.process_time() - c1, time.perf_counter() - w0, c1 - c0)
"""

ROWS = [("open", "fused"), ("open", "quick"), ("closed", "fused"), ("closed", "quick"),
        ("closed", "background")]


def _run(kind: str, tier: str) -> tuple[float, float]:
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        out = subprocess.run([sys.executable, "-c", _CODE, kind, tier], env=env, text=True,
                             capture_output=True, check=True, timeout=900)
    cpu, wall, _imports = (float(v) for v in out.stdout.split())
    return cpu, wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args()
    print(machine())
    with open("/proc/loadavg") as f:
        print("load average at the start:", " ".join(f.read().split()[:3]))
    rows = []
    for kind, tier in ROWS:
        runs = [_run(kind, tier) for _ in range(args.repeats)]
        cpu = min(r[0] for r in runs)
        wall = min(r[1] for r in runs)
        what = ("the background's closed geodesic and crossing check" if tier == "background"
                else f"first {kind} solve, {tier} kernels")
        rows.append((what, f"{cpu:.1f}", f"{wall:.1f}"))
    print(table(("compiled on an empty cache", "CPU [s]", "wall [s]"), rows))


if __name__ == "__main__":
    main()
