"""The narrow fill (``core/dp/kernels_narrow.py``) against the fused uniform fill it equals
bit for bit: the same inputs, interleaved in one process, median of repeats (µs a fill, the
table reset subtracted). Real MPEG-7 outlines of the test subset, the target turned and
re-seeded as the closed search solves it; full grids and bands of half-width 4-25 around the
pair's optimal path and around the diagonal, steps up to 6 and 7.

    python benchmarks/bench_narrow_fill.py [N] [PAIRS]     # default 100 3, about a minute
"""

import sys
import time
from pathlib import Path

import numba
import numpy as np
from _common import machine

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "core"))
from closed_families import mpeg7_outlines  # noqa: E402

import morph_app as ma  # noqa: E402
from morph_app.core.dp import prepare as dp_prepare  # noqa: E402
from morph_app.core.dp.band import band_around, band_around_shifted  # noqa: E402
from morph_app.core.dp.kernels import backtrack, fill_uniform  # noqa: E402
from morph_app.core.dp.kernels_narrow import fill_narrow  # noqa: E402
from morph_app.core.sampling import matching_grid, sample_for_matching  # noqa: E402

SHAPES = mpeg7_outlines()


def rot(deg):
    a = np.radians(deg)
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def problem(rng, n, nbhd, pair=None):
    if pair is None:
        c0, c1 = rng.integers(len(SHAPES), size=2)
        s0, s1 = rng.integers(SHAPES.shape[1], size=2)
    else:
        c0, s0, c1, s1 = pair
    p0 = SHAPES[c0, s0]
    p1 = np.roll(SHAPES[c1, s1] @ rot(rng.uniform(0, 360)).T, int(rng.integers(0, 100)), axis=0)
    grid = matching_grid(n, True, ())
    src = sample_for_matching(ma.Curve(p0, closed=True), grid)
    tgt = sample_for_matching(ma.Curve(p1, closed=True), grid)
    g = dp_prepare.prepare_grids(src.params, tgt.params, src.q, tgt.q, src.points, tgt.points)
    st = dp_prepare.stencils(nbhd, float(g.t[1] - g.t[0]), float(g.u[1] - g.u[0]))
    lm = dp_prepare.prepare_landmarks(None, g, st[0], True)
    return g, st, lm


FLAG = np.zeros(1, dtype=np.uint8)


def run(kernel, g, st, lm, lo, hi, tables=None):
    if tables is None:
        H, pred = dp_prepare.new_tables(g)
    else:
        H, pred = tables
        H.fill(np.inf)
        pred.fill(-1)
        H[0, 0] = 0.0
    kernel(g.t, g.u, g.gram, g.a_sum, g.b_sum, st, lm.marks, lm.flags, lo, hi, np.bool_(True),
           FLAG, H, pred, np.int64(1), np.int64(len(g.t)), np.int64(0), np.int64(len(g.u)))
    return H, pred


def full(g):
    m, n = len(g.t), len(g.u)
    return np.zeros(m, dtype=np.int64), np.full(m, n - 1, dtype=np.int64)


def path_band(g, st, lm, half, shift=0.0):
    """A band of half-width ``half`` around the problem's own optimal path (shifted)."""
    lo, hi = full(g)
    H, pred = run(fill_uniform, g, st, lm, lo, hi)
    ii, jj = backtrack(pred, st[0])
    if shift:
        b = band_around_shifted(g.t, g.u, g.t[ii], g.u[jj], shift, half)
    else:
        b = band_around(g.t, g.u, (g.t[ii], g.u[jj]), half)
    return b.lo, b.hi


def diag_band(g, half):
    b = band_around(g.t, g.u, (np.array([0.0, 1.0]), np.array([0.0, 1.0])), half)
    return b.lo, b.hi



def make(kernel):
    @numba.njit(nogil=True)
    def loop(t, u, gram, a_sum, b_sum, st, marks, flags, lo, hi, flag, H, pred, reps):
        for _ in range(reps):
            H[:, :] = np.inf
            pred[:, :] = -1
            H[0, 0] = 0.0
            kernel(t, u, gram, a_sum, b_sum, st, marks, flags, lo, hi, np.bool_(True), flag,
                   H, pred, np.int64(1), t.shape[0], np.int64(0), u.shape[0])
    return loop


@numba.njit(nogil=True)
def reset_only(H, pred, reps):
    for _ in range(reps):
        H[:, :] = np.inf
        pred[:, :] = -1
        H[0, 0] = 0.0


loops = {"uniform": make(fill_uniform), "narrow": make(fill_narrow)}
flag = np.zeros(1, dtype=np.uint8)
rng = np.random.default_rng(1)
n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
pairs = int(sys.argv[2]) if len(sys.argv) > 2 else 3
inner, outer = 20, 40
print(machine())
print(f"N={n}, {pairs} pairs, median over {outer} interleaved repeats of {inner} fills (us/fill,"
      " table reset subtracted)")
for nbhd in (6, 7):
    probs = [problem(rng, n, nbhd) for _ in range(pairs)]
    for kind in ["full"] + [f"path{h}" for h in (4, 8, 12, 16, 25)] + ["diag12"]:
        res = {k: [] for k in loops}
        cells = 0
        for g, st, lm in probs:
            if kind == "full":
                lo, hi = full(g)
            elif kind.startswith("path"):
                lo, hi = path_band(g, st, lm, int(kind[4:]))
            else:
                lo, hi = diag_band(g, int(kind[4:]))
            cells += int(np.sum(hi - lo + 1))
            H = np.empty((len(g.t), len(g.u)))
            P = np.empty((len(g.t), len(g.u)), dtype=np.int16)
            args = (g.t, g.u, g.gram, g.a_sum, g.b_sum, st, lm.marks, lm.flags, lo, hi, flag, H, P)
            for f in loops.values():
                f(*args, 2)
            reset_only(H, P, 2)
            times = {k: [] for k in loops}
            rs = []
            for _ in range(outer):
                for k, f in loops.items():
                    t0 = time.perf_counter()
                    f(*args, inner)
                    times[k].append((time.perf_counter() - t0) / inner)
                t0 = time.perf_counter()
                reset_only(H, P, inner)
                rs.append((time.perf_counter() - t0) / inner)
            r = np.median(rs)
            for k in loops:
                res[k].append(np.median(times[k]) - r)
        u, w = np.mean(res["uniform"]), np.mean(res["narrow"])
        print(f"  nb {nbhd} {kind:7s} cols/row {cells / pairs / len(g.t):5.1f}: uniform "
              f"{1e6 * u:6.1f}  narrow {1e6 * w:6.1f}  speed-up {u / w:4.2f}x")
