"""DP speed and quality against fdasrsf's two curve DPs, like for like: same SRVs in, warp out.

* **DP2** — ``optimum_reparamN2.coptimum_reparam_curve(q1, time, q2, lam1, nbhd_dim, pen)``:
  fdasrsf's exact-integration curve DP (every linear piece integrated exactly over merged
  breakpoints, the same coprime step set as ours). It is not reachable through
  ``curve_functions.optimum_reparam_curve``, which calls the ``optimum_reparam_N`` module.
  Fed our piecewise-constant SRVs (the last column repeated, ``time`` our grid) it returns our
  full-grid warp, so its energy is the reference for ours.
* **DP** — ``curve_functions.optimum_reparam_curve(q1, q2, 0.0, "DP")``: the approximate DP
  that ``optimum_reparam_curve`` uses (fixed neighbourhood, its own grid ``linspace(0, 1, N)``).

All three get the same SRVs on the same grid of ``N`` nodes (what ``match(..., n_samples=N)``
builds) and the timings are interleaved in one process (wall time, median of the repeats).
Every warp is scored by our exact evaluator. "ours" is ``solve_dp`` as ``match`` calls it
(coarse to fine from 400 nodes, all cores for large full grids); "ours, full grid" is
``exact=True`` and "full grid, one core" adds ``parallel=False``.
Run: ``python benchmarks/bench_dp.py [--quick]``; ``--cancel`` times how soon a cancelled solve
stops at N = 6000, neighbourhood 30 (issue 10: within 0.2 s); ``--lean`` times the closed
search's small solves (``LeanDP.solve``, ``LeanDP.solve_many``) against ``solve_dp`` on the
same inputs, per solve.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numpy as np
from _common import machine, quiet, smooth_curve, table

import morph_app as ma
from morph_app.core.dp.solve import solve_dp
from morph_app.core.energy import evaluate_energy
from morph_app.core.sampling import matching_grid, sample_for_matching

TARGETS = {200: 0.1, 1000: 0.03}  # ours / DP2 time (issue 12); energy equal to DP2's to 1e-6


def _fdasrsf_inputs(src, tgt):
    """Our segment SRVs as fdasrsf's (d, N) node samples: the last segment repeated."""
    q1 = np.ascontiguousarray(np.vstack([src.q, src.q[-1:]]).T)
    q2 = np.ascontiguousarray(np.vstack([tgt.q, tgt.q[-1:]]).T)
    return q1, q2


def _energy(src, tgt, gamma):
    gamma = np.maximum.accumulate(np.asarray(gamma, dtype=float))
    gamma = (gamma - gamma[0]) / (gamma[-1] - gamma[0])
    return evaluate_energy(src, tgt, ma.Warp(src.params, gamma)).elastic


def _time(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def run_case(rng, n, nbhd, reps, with_dp):
    import fdasrsf.curve_functions as cf
    import optimum_reparamN2

    grid = matching_grid(n, False)
    src = sample_for_matching(ma.Curve(smooth_curve(rng, n)), grid)
    tgt = sample_for_matching(ma.Curve(smooth_curve(rng, n)), grid)
    q1, q2 = _fdasrsf_inputs(src, tgt)
    solvers = {
        "ours": lambda: solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=nbhd),
        "full": lambda: solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=nbhd,
                                 exact=True),
        "full1": lambda: solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=nbhd,
                                  exact=True, parallel=False),
        "DP2": lambda: optimum_reparamN2.coptimum_reparam_curve(q1, src.params.copy(), q2,
                                                                0.0, nbhd, 0),
    }
    if with_dp:
        solvers["DP"] = lambda: cf.optimum_reparam_curve(q1, q2, 0.0, "DP")
    for fn in solvers.values():  # compile / warm caches
        fn()
    times = {k: [] for k in solvers}
    outs = {}
    for _ in range(reps):  # interleaved: load changes hit every solver alike
        for name, fn in solvers.items():
            dt, outs[name] = _time(fn)
            times[name].append(dt)
    med = {k: float(np.median(v)) for k, v in times.items()}
    energy = {"ours": evaluate_energy(src, tgt, ma.Warp(outs["ours"].t, outs["ours"].u)).elastic,
              "full": evaluate_energy(src, tgt, ma.Warp(outs["full"].t, outs["full"].u)).elastic,
              "DP2": _energy(src, tgt, outs["DP2"])}
    if with_dp:
        energy["DP"] = _energy(src, tgt, outs["DP"])
    return med, energy


def cancel_latencies(n=6000, nbhd=30, delays=(0.1, 0.5, 2.0)):
    """Seconds from setting the cancel event to ``Cancelled`` (issue 10: at most 0.2 s)."""
    import threading

    from morph_app.core.errors import Cancelled

    rng = np.random.default_rng(3)
    a, b = smooth_curve(rng, n), smooth_curve(rng, n)
    uniform = matching_grid(n, False)
    cases = {
        "full grid": (uniform, uniform, dict(exact=True)),
        "coarse to fine": (uniform, uniform, {}),
        "hard landmark": (matching_grid(n, False, [0.4]), matching_grid(n, False, [0.55]),
                          dict(hard_pairs=np.array([[0.4, 0.55]]))),
    }
    tiny = np.linspace(0.0, 1.0, 11)
    solve_dp(tiny, tiny, np.ones((10, 2)), np.ones((10, 2)))  # load the kernels (warm-up)
    rows = []
    for name, (g0, g1, kw) in cases.items():
        src = sample_for_matching(ma.Curve(a), g0)
        tgt = sample_for_matching(ma.Curve(b), g1)
        for delay in delays:
            event, stamp = threading.Event(), {}

            def fire(event=event, stamp=stamp, delay=delay):
                time.sleep(delay)
                stamp["t"] = time.perf_counter()
                event.set()

            timer = threading.Thread(target=fire)
            timer.start()
            try:
                solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=nbhd, cancel=event,
                         **kw)
                rows.append([name, delay, "finished first"])
            except Cancelled:
                rows.append([name, delay, f"{time.perf_counter() - stamp['t']:.3f}"])
            timer.join()
    return table(["path", "cancel after s", "stopped after s"], rows)


_FRESH_OURS = ("import numpy as np, morph_app as ma\n"
               "x = np.linspace(0, 1, {n})\n"
               "ma.match(np.c_[x, np.sin(5 * x)], np.c_[x, np.cos(4 * x)], n_samples={n})\n")
_FRESH_DP2 = ("import numpy as np, optimum_reparamN2\n"
              "x = np.linspace(0, 1, {n})\n"
              "q1 = np.ascontiguousarray(np.c_[x, np.sin(5 * x)].T)\n"
              "q2 = np.ascontiguousarray(np.c_[x, np.cos(4 * x)].T)\n"
              "optimum_reparamN2.coptimum_reparam_curve(q1, x.copy(), q2, 0.0, 7, 0)\n")
# numba's own floor: import numpy and numba, load one trivial kernel from the cache (numba
# imports scipy.linalg for its BLAS check as its CPU target starts), nothing of ours
_FLOOR_KERNEL = ("from numba import njit\n"
                 "@njit(cache=True, nogil=True)\n"
                 "def total(x):\n"
                 "    s = 0.0\n"
                 "    for v in x:\n"
                 "        s += v\n"
                 "    return s\n")
_FRESH_FLOOR = ("import sys, numpy as np\n"
                "sys.path.insert(0, {folder!r})\n"
                "import floor_kernel\n"
                "floor_kernel.total(np.ones(3))\n")
_PEAK_RSS = "\nimport resource; print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)"


def _child(code: str) -> tuple[float, float, str]:
    """Wall and CPU seconds (user + system) of a fresh interpreter running ``code``, and
    its output."""
    import resource

    # the child imports the morph_app this process imports (a checkout, not an install)
    root = os.path.dirname(os.path.dirname(os.path.abspath(ma.__file__)))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([root, os.environ.get("PYTHONPATH", "")]))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, out.stdout


def fresh_process(n: int = 200, repeats: int = 5) -> str:
    """A fresh process importing and matching once at ``n``, against one importing fdasrsf's
    DP2 module and running it once, and numba's own floor (a process that imports numba and
    loads one trivial kernel from its cache): medians of wall and CPU time, interleaved
    (issue 27: at most 3x)."""
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        with open(os.path.join(folder, "floor_kernel.py"), "w") as f:
            f.write(_FLOOR_KERNEL)
        codes = {"ours": _FRESH_OURS.format(n=n), "dp2": _FRESH_DP2.format(n=n),
                 "floor": _FRESH_FLOOR.format(folder=folder)}
        for code in codes.values():
            _child(code)  # the numba caches filled, as for every later run
        runs = {name: [] for name in codes}
        for _ in range(repeats):
            for name, code in codes.items():
                runs[name].append(_child(code)[:2])
    rows = []
    for k, what in ((0, "wall s"), (1, "CPU s")):
        a, b, c = (float(np.median([r[k] for r in runs[name]]))
                   for name in ("ours", "dp2", "floor"))
        rows.append([what, f"{a:.3f}", f"{b:.3f}", f"{a / b:.2f}", f"{c:.3f}",
                     f"{c / b:.2f}"])
    return table(["new process, import + one match at N = " + str(n), "morph_app (default)",
                  "fdasrsf DP2", "ratio", "numba alone (one cached kernel)",
                  "numba alone / DP2"], rows)


def peak_memory(sizes=(1000, 4000, 10000), dp2_max=4000) -> str:
    """Peak resident memory of a fresh process that imports and solves once at each N: our
    default ``match`` and fdasrsf's DP2 (up to ``dp2_max``: it is O(N²) in time)."""
    rows = []
    for n in sizes:
        ours = int(_child(_FRESH_OURS.format(n=n) + _PEAK_RSS)[2].split()[-1]) / 1024
        dp2 = "—"
        if n <= dp2_max:
            dp2 = f"{int(_child(_FRESH_DP2.format(n=n) + _PEAK_RSS)[2].split()[-1]) / 1024:.0f}"
        rows.append([n, f"{ours:.0f}", dp2])
    return table(["N", "morph_app default match, peak RSS MB", "fdasrsf DP2, peak RSS MB"],
                 rows)


def _lean_times(src, tgt, band, reps):
    """Seconds per solve of solve_dp, LeanDP.solve and LeanDP.solve_many (48 at once)."""
    from morph_app.core.dp.lean import LeanDP

    res = solve_dp(src.params, tgt.params, src.q, tgt.q, exact=True)
    guide = (res.t, res.u) if band else None
    lean = LeanDP(src.params, src.q, src.points, tgt.params, 7)
    q1s = np.repeat(tgt.q[None], 48, axis=0)
    p1s = np.repeat(tgt.points[None], 48, axis=0)
    runs = {
        "solve_dp": (lambda: solve_dp(src.params, tgt.params, src.q, tgt.q, p0=src.points,
                                      p1=tgt.points, guide=guide, band=band), 1),
        "LeanDP.solve": (lambda: lean.solve(tgt.q, tgt.points, guide=guide, band=band), 1),
    }
    if not band:
        runs["solve_many"] = (lambda: lean.solve_many(q1s, p1s), 48)
    times = {}
    for name, (fn, per) in runs.items():
        fn()
        count = max(1, reps // per)
        t0 = time.perf_counter()
        for _ in range(count):
            fn()
        times[name] = (time.perf_counter() - t0) / (count * per)
    return times


def lean_overhead(reps=200):
    """Per-solve time of solve_dp, LeanDP.solve and LeanDP.solve_many (batches of 48) on the
    closed search's grids: the 32-sample screen and 100/200 samples in a 12-sample band."""
    rng = np.random.default_rng(3)
    rows = []
    for n, band in ((32, 0), (100, 12), (200, 12)):
        grid = matching_grid(n, True)
        src = sample_for_matching(ma.Curve(smooth_curve(rng, 80), closed=True), grid)
        tgt = sample_for_matching(ma.Curve(smooth_curve(rng, 80), closed=True), grid)
        times = _lean_times(src, tgt, band, reps)
        many = f"{times['solve_many'] * 1e6:.0f}" if "solve_many" in times else "—"
        rows.append([n, band or "full", f"{times['solve_dp'] * 1e6:.0f}",
                     f"{times['LeanDP.solve'] * 1e6:.0f}", many])
    print("\n## Small solves of the closed search, µs per solve\n")
    print(table(["N", "band", "solve_dp", "LeanDP.solve", "solve_many (batch of 48)"], rows))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="N = 200 and 1000 only")
    parser.add_argument("--cancel", action="store_true",
                        help="only the stop latency of a cancel at N = 6000, neighbourhood 30")
    parser.add_argument("--lean", action="store_true",
                        help="only the per-solve cost of the closed search's small solves")
    parser.add_argument("--fresh", action="store_true",
                        help="only the fresh-process time and the peak memory per N")
    args = parser.parse_args()
    quiet()
    import fdasrsf

    print(f"fdasrsf {fdasrsf.__version__}, morph_app {ma.__version__}")
    if args.fresh:
        print(f"machine: {machine()}")
        print(fresh_process())
        print()
        print(peak_memory())
        return
    if args.lean:
        print(f"machine: {machine()}")
        lean_overhead()
        return
    if args.cancel:
        print(f"machine: {machine()}")
        print(cancel_latencies())
        return
    rng = np.random.default_rng(7)
    cases = [(200, 7), (1000, 7)] if args.quick else [
        (100, 7), (200, 7), (400, 7), (1000, 7), (2000, 7), (200, 12), (1000, 12)]
    rows, verdicts = [], []
    for n, nbhd in cases:
        reps = 7 if n <= 400 else 3
        med, en = run_case(rng, n, nbhd, reps, with_dp=nbhd == 7)
        ratio = med["ours"] / med["DP2"]
        rel = abs(en["ours"] - en["DP2"]) / en["DP2"]
        dp_ms = f"{med['DP'] * 1e3:.1f}" if "DP" in med else "—"
        dp_ratio = f"{med['ours'] / med['DP']:.3f}" if "DP" in med else "—"
        dp_energy = f"{en['DP']:.6f}" if "DP" in en else "—"
        rows.append([n, nbhd, f"{med['ours'] * 1e3:.2f}", f"{med['full'] * 1e3:.2f}",
                     f"{med['full1'] * 1e3:.2f}",
                     f"{med['DP2'] * 1e3:.1f}", dp_ms, f"{ratio:.3f}", dp_ratio,
                     f"{en['ours']:.6f}", f"{en['DP2']:.6f}", dp_energy, f"{rel:.1e}"])
        if n in TARGETS and nbhd == 7:
            ok = ratio <= TARGETS[n] and (n != 200 or rel <= 1e-6)
            verdicts.append(f"N={n}: ours/DP2 = {ratio:.3f} (target <= {TARGETS[n]}), "
                            f"energy differs by {rel:.1e} -> {'met' if ok else 'NOT met'}")
    print(f"machine: {machine()}")
    print(table(["N", "nbhd", "ours ms", "ours, full grid ms", "full grid, one core ms",
                 "DP2 ms", "DP ms", "ours/DP2", "ours/DP", "our energy", "DP2 energy",
                 "DP energy", "|ours − DP2| / DP2"],
                rows))
    print()
    print("\n".join(verdicts))
    print()
    print(fresh_process())
    if not args.quick:
        print()
        print(peak_memory())


if __name__ == "__main__":
    main()
