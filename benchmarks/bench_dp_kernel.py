"""The uniform fill's kernels side by side: the fused row kernel (``fill_uniform``, at most
three passes a step) against the buffered reference (``fill_uniform_buffered``).

Closed pairs of real MPEG-7 outlines (``../shared/data/mpeg7``, see tests/mpeg7_sets.py),
resampled to ``N`` nodes as ``match(..., closed=True, n_samples=N)`` does, full grid (or a
band), neighbourhood 7, no landmarks: the fill alone (Gram matrix and prefix sums prepared
once).
The two kernels alternate in one process, pair by pair and repeat by repeat, so a loaded
machine slows both alike; each kernel's time per pair is its minimum over the repeats (wall
and this thread's CPU time), and the tables are checked equal bit for bit.
Run: ``python benchmarks/bench_dp_kernel.py [--n 100 200] [--pairs 6] [--repeats 7]
[--band 12]`` (``--band``: a band of that half-width around the identity, as the closed
search's fine solves fill one).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from _common import machine, table

import morph_app as ma
from morph_app.core.dp import prepare as dp_prepare
from morph_app.core.dp.band import Band, band_around
from morph_app.core.dp.kernels import fill_uniform, fill_uniform_buffered
from morph_app.core.sampling import matching_grid, sample_for_matching

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from mpeg7_sets import MPEG7

KERNELS = {"fused": fill_uniform, "buffered": fill_uniform_buffered}


def _problem(c0, c1, n, nbhd, band):
    grid = matching_grid(n, True)
    src = sample_for_matching(ma.Curve(c0, closed=True), grid)
    tgt = sample_for_matching(ma.Curve(c1, closed=True), grid)
    g = dp_prepare.prepare_grids(src.params, tgt.params, src.q, tgt.q, src.points, tgt.points)
    st = dp_prepare.stencils(nbhd, float(g.t[1] - g.t[0]), float(g.u[1] - g.u[0]))
    lm = dp_prepare.prepare_landmarks(None, g, st[0], True)
    if band <= 0:
        return g, st, lm, Band.full(len(g.t), len(g.u))
    # a band around the identity warp, as the closed search's fine solves use one
    ends = np.array([0.0, 1.0])
    return g, st, lm, band_around(g.t, g.u, (ends, ends), band)


def _fill(kernel, g, st, lm, band):
    H, pred = dp_prepare.new_tables(g)
    flag = np.zeros(1, dtype=np.uint8)
    w0, c0 = time.perf_counter(), time.thread_time()
    kernel(g.t, g.u, g.gram, g.a_sum, g.b_sum, st, lm.marks, lm.flags, band.lo, band.hi, True,
           flag, H, pred, 1, len(g.t), 0, len(g.u))
    return time.perf_counter() - w0, time.thread_time() - c0, H, pred


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, nargs="+", default=[100, 200])
    ap.add_argument("--pairs", type=int, default=6)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--nbhd", type=int, default=7)
    ap.add_argument("--band", type=int, default=0,
                    help="half-width of a band around the identity (0: the full grid)")
    args = ap.parse_args()
    curves = np.load(MPEG7)["curves"]
    rng = np.random.default_rng(0)
    picks = [(tuple(rng.integers(0, (65, 20))), tuple(rng.integers(0, (65, 20))))
             for _ in range(args.pairs)]
    print(machine())
    rows = []
    for n in args.n:
        best = {name: np.full((args.pairs, 2), np.inf) for name in KERNELS}
        for p, (a, b) in enumerate(picks):
            prob = _problem(curves[a], curves[b], n, args.nbhd, args.band)
            tables = {}
            for _ in range(args.repeats + 1):  # the first round compiles / warms
                for name, kernel in KERNELS.items():
                    wall, cpu, H, pred = _fill(kernel, *prob)
                    best[name][p] = np.minimum(best[name][p], (wall, cpu))
                    tables[name] = (H, pred)
            (h1, p1), (h0, p0) = tables["fused"], tables["buffered"]
            if not (np.array_equal(h1, h0) and np.array_equal(p1, p0)):
                raise SystemExit(f"tables differ at N = {n}, pair {p}")
        new, old = best["fused"], best["buffered"]
        rows.append([n, f"{np.median(old[:, 0]) * 1e3:.2f}", f"{np.median(new[:, 0]) * 1e3:.2f}",
                     f"{np.median(old[:, 0] / new[:, 0]):.2f}",
                     f"{np.min(old[:, 0] / new[:, 0]):.2f}–{np.max(old[:, 0] / new[:, 0]):.2f}",
                     f"{np.median(old[:, 1] / new[:, 1]):.2f}"])
    where = f"a band of ±{args.band}" if args.band > 0 else "full grid"
    print(f"{args.pairs} closed MPEG-7 pairs, neighbourhood {args.nbhd}, {where}, "
          f"min of {args.repeats} interleaved repeats; tables equal bit for bit")
    print(table(["N", "buffered ms", "fused ms", "speed-up (wall, median)",
                 "range", "speed-up (CPU)"], rows))


if __name__ == "__main__":
    main()
