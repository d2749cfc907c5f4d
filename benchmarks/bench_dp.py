"""DP speed and quality against fdasrsf, like for like: curves in, warp out.

fdasrsf's curve DP (``optimum_reparam_curve(..., "DP")``, slopes up to 10) is timed with its
SRV step (``curve_to_q``) counted; fdasrsf 2.7 has no exact-integration DP2 for curves (DP2
exists only for functions). Both warps are evaluated by our exact evaluator on the same
grid. Run: ``python benchmarks/bench_dp.py``.
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
from _common import machine, median_time, quiet, smooth_curve, table

import morph_app as ma
from morph_app.core.energy import evaluate_energy
from morph_app.core.sampling import matching_grid, sample_for_matching


def fdasrsf_dp(a, b):
    import fdasrsf.curve_functions as cf

    q1 = cf.curve_to_q(a.T)[0]
    q2 = cf.curve_to_q(b.T)[0]
    return cf.optimum_reparam_curve(q1, q2, 0.0, "DP")


def ours_energy_of(gamma, a, b, n):
    g = matching_grid(n, False)
    src = sample_for_matching(ma.Curve(a), g)
    tgt = sample_for_matching(ma.Curve(b), g)
    return evaluate_energy(src, tgt, ma.Warp(np.linspace(0, 1, n), gamma)).elastic


def cold_start_seconds() -> float:
    code = ("import time; t=time.perf_counter(); import numpy as np, morph_app as ma; "
            "x=np.linspace(0,1,200); ma.match(np.c_[x,np.sin(5*x)], np.c_[x,np.cos(4*x)]); "
            "print(time.perf_counter()-t)")
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)  # warm cache
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True)
    return float(out.stdout.strip())


def main():
    quiet()
    rng = np.random.default_rng(7)
    rows = []
    for n in (100, 200, 400, 1000):
        a, b = smooth_curve(rng, n), smooth_curve(rng, n)
        ma.match(a, b, n_samples=n)  # compile / warm
        reps = 5 if n <= 400 else 3
        t_theirs, gam = median_time(lambda a=a, b=b: fdasrsf_dp(a, b), reps)
        e_theirs = ours_energy_of(gam, a, b, n)
        for nb in (7, 12):
            t_ours, res = median_time(lambda a=a, b=b, n=n, nb=nb: ma.match(
                a, b, n_samples=n, neighborhood=nb), reps)
            rows.append([n, nb, f"{t_ours * 1000:.1f}", f"{t_theirs * 1000:.1f}",
                         f"{t_ours / t_theirs:.2f}", f"{res.energy:.4f}", f"{e_theirs:.4f}",
                         f"{res.energy / e_theirs:.3f}"])
    print(f"machine: {machine()}")
    print(table(["N", "neighbourhood", "ours ms", "fdasrsf DP ms", "time ratio",
                 "our energy", "fdasrsf energy", "energy ratio"], rows))
    t0 = time.perf_counter()
    cold = cold_start_seconds()
    print(f"\nnew process, import + first match at N=200 (numba cache warm): {cold:.2f} s "
          f"(measured in {time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    main()
