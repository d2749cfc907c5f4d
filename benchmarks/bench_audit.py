"""The landmark audit against one solve, for 2, 5 and 10 pairs (issue 20); self-crossings.

1. ``audit_landmarks`` runs one solve with all pairs, one without each pair, one with each
   pair alone and one with none (identical sets once; threads, the numba kernels release
   the GIL): at most ``2 L + 2`` solves, 4 for two pairs. Its time is set against one
   solve with the same pairs, with all cores and with one thread (``jobs=1``), on an open pair (a
   random smooth curve and a warped, stretched copy, 200 samples) and on the Fig. 4 hands
   (closed, 100 samples, pairs from ``suggest_landmarks``). The ideal with ``c`` cores is
   about ``1 + (solves − 1) / c`` solve times (solves differ in cost with their pairs).
2. ``self_crossings`` (uniform grid) against a vectorised all-pairs test, for frames of
   1 000 to 200 000 points (all pairs only where it fits in memory).

Run: ``python benchmarks/bench_audit.py [--quick]`` (``--quick``: one repeat, no 10-pair
closed case). Timings are medians; run on a quiet machine.
"""

from __future__ import annotations

import os
import sys

import numpy as np
from _common import machine, median_time, quiet, smooth_curve, table

from morph_app.animation.crossings import self_crossings
from morph_app.core.audit import audit_landmarks
from morph_app.core.curve import Curve
from morph_app.core.match import match
from morph_app.core.options import SolveOptions
from morph_app.core.suggest import suggest_landmarks
from morph_app.examples import example_path
from morph_app.io import load_project

PAIRS = (2, 5, 10)


def gamma(s):
    return s + 0.1 * np.sin(np.pi * s) ** 2 * np.cos(np.pi * s)


def open_case(rng, n_pairs):
    src_pts = smooth_curve(rng, n=400)
    s = np.linspace(0.0, 1.0, 400)
    s_of_u = np.interp(np.linspace(0.0, 1.0, 400), gamma(s), s)
    src = Curve(src_pts)
    tgt = Curve(src.sample(s_of_u) @ np.diag([1.3, 0.8]))
    s0 = np.linspace(0.0, 1.0, n_pairs + 2)[1:-1]
    pairs = np.c_[s0, gamma(s0)]
    return src, tgt, pairs, SolveOptions(lam=10.0, n_samples=200)


def hands_case(n_pairs, opts):
    project = load_project(example_path("hands-elastic"))
    found = suggest_landmarks(project.source, project.target, k=n_pairs, options=opts)
    pairs = np.array([f.as_pair() for f in found])
    return project.source, project.target, pairs, opts


def time_case(src, tgt, pairs, opts, repeats):
    """Median seconds of one solve, of the audit on all cores and on one thread."""
    one, _ = median_time(lambda: match(src, tgt, pairs, options=opts), repeats)
    par, audit = median_time(lambda: audit_landmarks(src, tgt, pairs, options=opts), repeats)
    ser, _ = median_time(lambda: audit_landmarks(src, tgt, pairs, options=opts, jobs=1),
                         repeats)
    return one, par, ser, audit


def audit_rows(cases, repeats):
    rows = []
    cores = os.cpu_count() or 1
    for name, (src, tgt, pairs, opts) in cases:
        one, par, ser, audit = time_case(src, tgt, pairs, opts, repeats)
        # the full solve runs first, the others spread over the cores
        ideal = 1 + (audit.solves - 1) / cores
        rows.append((name, len(pairs), audit.solves, f"{one:.3f}", f"{par:.3f}",
                     f"{par / one:.1f}", f"{ser:.3f}", f"{ser / one:.1f}", f"{ideal:.1f}",
                     f"{audit.costs.max():.4f}"))
    return rows


def all_pairs_count(pts, closed):
    """Vectorised all-pairs test of proper crossings (the N² baseline)."""
    a = pts if closed else pts[:-1]
    b = np.roll(pts, -1, axis=0) if closed else pts[1:]

    def orient(p, q, r):
        return ((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
                - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))

    A, B = a[:, None], b[:, None]
    C, D = a[None, :], b[None, :]
    hit = ((orient(A, B, C) * orient(A, B, D) < 0) & (orient(C, D, A) * orient(C, D, B) < 0))
    return int(np.triu(hit, 2).sum())


def crossing_rows(repeats):
    rows = []
    rng = np.random.default_rng(3)
    self_crossings(np.array([[0, 0], [1, 1], [1, 0], [0, 1]], float))  # load the kernel
    for n in (1000, 4000, 20000, 200000):
        t = np.linspace(0.0, 1.0, n, endpoint=False)
        # a wobbly loop with a few self-crossings, like an in-between gone wrong
        pts = np.c_[np.cos(2 * np.pi * t) + 0.3 * np.cos(6 * np.pi * t),
                    np.sin(2 * np.pi * t) + 0.3 * np.sin(10 * np.pi * t)]
        pts += 0.05 * (2 * np.pi / n) * rng.normal(size=pts.shape)  # a twentieth of a step
        grid, found = median_time(lambda pts=pts: self_crossings(pts, closed=True), repeats)
        if n <= 4000:
            brute, count = median_time(lambda pts=pts: all_pairs_count(pts, True), repeats)
            brute_s, agree = f"{brute:.3f}", str(count == len(found))
        else:
            brute_s, agree = "(N² too large)", "-"
        rows.append((n, len(found), f"{grid:.4f}", brute_s, agree))
    return rows


def main(argv):
    quiet()
    quick = "--quick" in argv
    repeats = 1 if quick else 5
    rng = np.random.default_rng(0)
    hands_opts = SolveOptions.from_mapping(load_project(example_path("hands-fingertips"))
                                           .settings)
    cases = [(f"open, {n} pairs", open_case(rng, n)) for n in PAIRS]
    cases += [(f"hands, {n} pairs", hands_case(n, hands_opts))
              for n in (PAIRS[:-1] if quick else PAIRS)]
    match(*open_case(rng, 2)[:3], options=SolveOptions(n_samples=20))  # load kernels
    print(f"# landmark audit vs one solve — {machine()}\n")
    print(table(["case", "pairs", "solves", "one solve s", "audit s", "× solve",
                 "audit jobs=1 s", "× solve", "ideal ×", "max cost"], audit_rows(cases, repeats)))
    print("\n# self-crossings: uniform grid vs all pairs\n")
    print(table(["points", "crossings", "grid s", "all pairs s", "same count"],
                crossing_rows(repeats)))


if __name__ == "__main__":
    main(sys.argv[1:])
