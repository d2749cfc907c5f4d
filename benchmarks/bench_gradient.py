"""Gradient descent and DP+gradient against fdasrsf's RBFGS (and its DP), like for like.

Every solver gets the same open curves (``N`` points, uniform reference parameter) and hands
back a warp; every warp is scored with our evaluator (``core/energy.py``) on the same
``N``-point grids. fdasrsf's time includes its SRV step (``curve_to_q``); ours is the whole
``morph_app.match`` call (resampling, SRVs, solve, energy). fdasrsf's ``gamma`` aligns
``q2 ∘ gamma`` to ``q1``, which with ``q1`` the source is exactly our φ on the uniform grid.

Two problem families: *similar* shapes (a smooth curve against a smoothly deformed and
reparametrized copy, where descent from the identity is in the right basin) and *distinct*
random shapes (where any local method, fdasrsf's RBFGS included, can stop in a local
minimum and the DP start matters). Medians over problems and repeats; the last column is the
worst ratio to our DP over the problems (``gradient`` from the identity: at most 1.05 on
distinct shapes, issue 11, thanks to the several-starts coarse-to-fine schedule of
``core/gradient/start.py``).

Ratios are medians over the problems of the per-problem ratios (``time / RBFGS`` and
``energy / RBFGS``: ours against fdasrsf's RBFGS on the same pair, in the same process).

Run: ``python benchmarks/bench_gradient.py [--sizes 100 200 400 1000] [--problems 5]``
(from a git worktree, ``PYTHONPATH=.`` so that its own ``morph_app`` is imported)
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

import morph_app as ma
from morph_app.core.curve import Curve
from morph_app.core.energy import evaluate_energy
from morph_app.core.sampling import matching_grid, sample_for_matching
from morph_app.core.synthetic import random_smooth_function
from morph_app.core.warp import Warp

try:
    import fdasrsf.curve_functions as cf
except ImportError:  # pragma: no cover - the benchmark needs it, the package does not
    cf = None


fourier_curve = random_smooth_function  # shared with the library's tests


def problem(rng, n, family):
    u = np.linspace(0.0, 1.0, n)
    f, g = fourier_curve(rng), fourier_curve(rng)
    if family == "distinct":
        return f(u), g(u)
    amp = 0.25 * rng.uniform(-1.0, 1.0)
    fine = np.linspace(0.0, 1.0, 8001)
    gam = fine + amp * np.sin(np.pi * fine) * (1.0 - fine)
    back = np.interp(u, gam, fine)
    return f(u), f(back) + 0.2 * g(back)


def ours(a, b, method):
    t0 = time.perf_counter()
    res = ma.match(a, b, method=method, n_samples=len(a))
    return res.warp, time.perf_counter() - t0


def fdasrsf_solve(a, b, method):
    t0 = time.perf_counter()
    q1 = cf.curve_to_q(np.ascontiguousarray(a.T))[0]
    q2 = cf.curve_to_q(np.ascontiguousarray(b.T))[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # RBFGS divides by zero steps
        gam = cf.optimum_reparam_curve(q1, q2, 0.0, method)
    seconds = time.perf_counter() - t0
    t = np.linspace(0.0, 1.0, len(gam))
    gam = np.maximum.accumulate(np.clip(gam, 0.0, 1.0))
    gam[0], gam[-1] = 0.0, 1.0
    return Warp(t, gam), seconds


def score(a, b, warp):
    n = len(a)
    src = sample_for_matching(Curve(a), matching_grid(n, False))
    tgt = sample_for_matching(Curve(b), matching_grid(n, False))
    return evaluate_energy(src, tgt, warp).total


def run(sizes, n_problems, repeats, families):
    solvers = {
        "ours default (auto)": lambda a, b: ours(a, b, "auto"),
        "ours dp": lambda a, b: ours(a, b, "dp"),
        "ours gradient": lambda a, b: ours(a, b, "gradient"),
        "ours dp+gradient": lambda a, b: ours(a, b, "dp+gradient"),
        "fdasrsf DP": lambda a, b: fdasrsf_solve(a, b, "DP"),
        "fdasrsf RBFGS": lambda a, b: fdasrsf_solve(a, b, "RBFGS"),
    }
    # warm the numba caches so compile time is not timed
    a, b = problem(np.random.default_rng(0), 60, "similar")
    for name, solve in solvers.items():
        if name.startswith("ours"):
            solve(a, b)
    rows = []
    for family in families:
        for n in sizes:
            rng = np.random.default_rng(1000 + n)
            times = {k: [] for k in solvers}
            energies = {k: [] for k in solvers}
            for _ in range(n_problems):
                a, b = problem(rng, n, family)
                for name, solve in solvers.items():
                    best = np.inf
                    for _ in range(repeats):
                        warp, seconds = solve(a, b)
                        best = min(best, seconds)
                    times[name].append(best)
                    energies[name].append(score(a, b, warp))
            rows.append((family, n, times, energies))
    return rows


def table(rows):
    lines = [
        "| shapes | N | solver | median time (s) | median energy | energy / fdasrsf DP "
        "| time / RBFGS | energy / RBFGS | energy / ours dp | worst energy / ours dp |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for family, n, times, energies in rows:
        ref_e = np.array(energies["fdasrsf DP"])
        ref_t = np.array(times["fdasrsf RBFGS"])
        rbfgs_e = np.array(energies["fdasrsf RBFGS"])
        dp_e = np.array(energies["ours dp"])
        for name in times:
            t = np.array(times[name])
            e = np.array(energies[name])
            lines.append(
                f"| {family} | {n} | {name} | {np.median(t):.4f} | {np.median(e):.5f} "
                f"| {np.median(e / ref_e):.3f} | {np.median(t / ref_t):.3f} "
                f"| {np.median(e / rbfgs_e):.3f} "
                f"| {np.median(e / dp_e):.3f} | {np.max(e / dp_e):.3f} |")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 200, 400, 1000])
    parser.add_argument("--problems", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--families", nargs="+", default=["similar", "distinct"])
    args = parser.parse_args()
    if cf is None:
        raise SystemExit("fdasrsf is not installed; pip install fdasrsf")
    import fdasrsf

    print(f"fdasrsf {fdasrsf.__version__}, morph_app {ma.__version__}\n")
    print(table(run(args.sizes, args.problems, args.repeats, args.families)))


if __name__ == "__main__":
    main()
