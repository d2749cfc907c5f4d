"""Closed curves against fdasrsf, and the paper's Table 1 (hand outlines, Fig. 4).

1. Seed + rotation + warp: ours ``ma.match(..., closed)`` against fdasrsf's
   ``curve_functions.find_rotation_and_seed_coord(beta1, beta2, closed=1)`` (every 4th seed,
   one full DP each). fdasrsf's seed, rotation and warp are read back and evaluated with our
   exact evaluator on the same grid, so the energies compare like for like.
2. Geodesic: our path straightening against the loop of
   ``fdasrsf.geodesic.path_straightening`` (its helpers, run on our aligned end SRVs: called
   on curves it redoes its own resampling and open-curve alignment, and its end frames are
   then far from the inputs); both paths are measured by the same L² length.
3. Table 1 of the paper: two hand outlines at 100/200/400 points, no landmarks, the right
   fingertips, the wrong ones; match plus a 20-frame geodesic, next to the paper's times
   (target: under 0.5 s at N=400 with landmarks).
4. The seed search against the exhaustive one (issue 11): the test families of
   ``tests/core/closed_families.py`` (strong warps, nearly symmetric shapes, unrelated
   shapes, soft and hard landmarks), worst energy ratio (at most 1) and times.
5. Hard landmarks: ``ma.match`` with hard pairs (the prepared, batched forced-node path of
   ``closed_search.py``) against the same match on the old seed-by-seed path
   (``SeedSearch(per_seed=True)``) and against soft pairs (λ = 100), hands and a random
   closed pair, 1 and 2 pairs, median of 5; the energies of both hard paths must be equal.
   fdasrsf has no landmarks, so it has no row here.

Run: ``python benchmarks/bench_closed.py [--quick] [--hard]`` (``--quick`` skips fdasrsf at
N=400, which takes about a minute, and the exhaustive comparison; ``--hard`` runs section 5
only). Timings need a quiet machine.
"""

from __future__ import annotations

import json
import sys
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from _common import machine, median_time, quiet, table

import morph_app as ma
from morph_app.core.closed import match as closed_module
from morph_app.core.closed.geodesic import path_straighten
from morph_app.core.closed.search import SeedSearch
from morph_app.core.energy import evaluate_energy
from morph_app.core.sampling import matching_grid, sample_for_matching

EXAMPLES = Path(__file__).resolve().parent.parent / "resources" / "examples"
PAPER = {  # Table 1 of the paper: seconds (iterations)
    100: ("17 s (6)", "11 s (3)", "22 s (6)"),
    200: ("32 s (6)", "22 s (3)", "50 s (6)"),
    400: ("67 s (6)", "48 s (3)", "95 s (8)"),
}


def load(name):
    data = json.loads((EXAMPLES / f"{name}.morph.json").read_text())

    def curve(key):
        c = data[key]
        return ma.Curve(c["points"], closed=bool(c["closed"]), params=c.get("params"))

    return curve("source"), curve("target"), data["landmarks"], data["settings"]


def closing_samples(curve, n):
    """(2, n + 1) fdasrsf layout: n points at k/n and the first one repeated."""
    pts = curve.sample(np.arange(n + 1) / n)
    pts[-1] = pts[0]
    return np.ascontiguousarray(pts.T)


def fdasrsf_match(src, tgt, n):
    import fdasrsf.curve_functions as cf

    b1, b2 = closing_samples(src, n), closing_samples(tgt, n)
    best, _, rot, gam_inv = cf.find_rotation_and_seed_coord(b1, b2, closed=1)
    return b1, b2, best, rot, gam_inv


def fdasrsf_warp(b2, best, rot, gam_inv, n):
    """Recover fdasrsf's seed: beta2best = R · shift_f(beta2, τ) ∘ γ⁻¹, so φ = γ⁻¹ − τ/n."""
    import fdasrsf.curve_functions as cf

    grid = np.linspace(0.0, 1.0, n + 1)
    errs = []
    for tau in range(0, n + 1, 4):
        moved = cf.group_action_by_gamma_coord(rot @ cf.shift_f(b2, tau), gam_inv)
        errs.append((np.abs(moved - best).max(), tau))
    tau = min(errs)[1]
    values = np.maximum.accumulate(np.asarray(gam_inv, dtype=float)) - tau / n
    values -= np.floor(values[0])
    return ma.Warp(grid, values, closed=True)


def our_energy(src, tgt, warp, rot, n):
    grid = matching_grid(n, True)
    return evaluate_energy(sample_for_matching(src, grid), sample_for_matching(tgt, grid),
                           warp, rotation=rot).elastic


def bench_match(quick):
    src, tgt, _, _ = load("hands-elastic")
    rows = []
    for n in (100, 200, 400):
        ours_t, res = median_time(lambda n=n: ma.match(src, tgt, n_samples=n), repeats=5)
        if quick and n == 400:
            rows.append([n, f"{ours_t * 1e3:.0f} ms", "skipped", "", f"{res.energy:.5f}", ""])
            continue
        fd_t, fd = median_time(lambda n=n: fdasrsf_match(src, tgt, n),
                               repeats=3 if n == 100 else 1)
        b1, b2, best, rot, gam_inv = fd
        warp = fdasrsf_warp(b2, best, rot, gam_inv, n)
        fd_e = our_energy(src, tgt, warp, rot, n)
        rows.append([n, f"{ours_t * 1e3:.0f} ms", f"{fd_t:.2f} s", f"{ours_t / fd_t:.3f}",
                     f"{res.energy:.5f}", f"{fd_e:.5f} ({res.energy / fd_e:.3f})"])
    print("\n## Closed matching (seed, rotation, warp): hands, no landmarks\n")
    print(table(["N", "ours", "fdasrsf", "time ratio", "our energy", "fdasrsf energy (ratio)"],
                rows))


def fdasrsf_straighten(q0, q1, k, maxit=20):
    """fdasrsf's path-straightening loop (``geodesic.path_straightening``) run on our
    aligned end SRVs: its end frames are then the same shapes as ours (called on curves it
    redoes its own seed search and resampling first). Returns the SRV path (k, n, d)."""
    import fdasrsf.curve_functions as cf
    import fdasrsf.geodesic as g

    def layout(q):  # per-segment (n, d) -> fdasrsf's per-point (d, n + 1)
        return np.ascontiguousarray(np.vstack([q, q[:1]]).T)

    a0, a1 = layout(q0), layout(q1)
    n_pts = a0.shape[1]
    alpha = np.zeros((2, n_pts, k))
    taus = np.linspace(0.0, 1.0, k)
    for j, tau in enumerate(taus):
        alpha[:, :, j] = cf.project_curve((1 - tau) * a0 + tau * a1)
    alpha[:, :, 0], alpha[:, :, -1] = a0, a1
    beta = np.zeros_like(alpha)
    for _ in range(maxit):
        basis = g.find_basis_normal_path(alpha, k)
        alphadot = g.calc_alphadot(alpha, basis, n_pts, k)
        u1 = g.cov_integral(alpha, alphadot, basis, n_pts, k)
        utilde = g.back_parallel_transport(u1[:, :, -1], alpha, basis, n_pts, k)
        grad, normgrad = g.calculate_gradE(u1, utilde, n_pts, k)
        alpha, beta = g.update_path(alpha, beta, grad, 0.5, n_pts, k)
        if np.linalg.norm(normgrad) < 1e-2:
            break
    return np.moveaxis(alpha, 2, 0).transpose(0, 2, 1)[:, :-1, :]


def srv_length(qs, grid):
    h = np.diff(grid)
    return float(sum(np.sqrt(np.sum(np.sum((b - a) ** 2, axis=1) * h))
                     for a, b in zip(qs[:-1], qs[1:], strict=True)))


def bench_geodesic():
    src, tgt, _, _ = load("hands-elastic")
    rows = []
    for n in (100, 200, 400):
        res = ma.match(src, tgt, n_samples=n)
        q0, q1 = res.geodesic.endpoint_srvs
        grid = res.geodesic.grid  # the merged grid of the matched polylines
        ours_t, path = median_time(
            lambda q0=q0, q1=q1, grid=grid: path_straighten(q0, q1, grid, n_steps=16), 5)
        fd_t, fd_path = median_time(lambda q0=q0, q1=q1: fdasrsf_straighten(q0, q1, 17), 1)
        fd_len = srv_length(fd_path, grid)
        chord = srv_length(np.array([q0, q1]), grid)
        angle = 2.0 * np.arcsin(min(chord / 2.0, 1.0))
        rows.append([n, f"{ours_t * 1e3:.1f} ms ({path.iterations} it)", f"{fd_t:.2f} s",
                     f"{ours_t / fd_t:.4f}", f"{path.length:.5f}",
                     f"{fd_len:.5f} ({path.length / fd_len:.3f})", f"{angle:.5f}"])
    print("\n## Path straightening, 17 curves, same aligned ends (hands)\n")
    print("Both paths stay on the unit-length closed curves; ours is measured as the sum of "
          "its steps' angles, fdasrsf's by the summed L² steps; a path's length is never below "
          "the great-circle angle of its ends.\n")
    print(table(["N", "ours", "fdasrsf loop", "time ratio", "our length",
                 "fdasrsf length (ratio)", "great-circle angle"], rows))


def bench_table1():
    cases = [("hands-elastic", "elastic"), ("hands-fingertips", "correct features"),
             ("hands-wrong", "incorrect features")]
    rows = []
    for n in (100, 200, 400):
        row = [n]
        for k, (name, _) in enumerate(cases):
            src, tgt, lm, st = load(name)

            def run(src=src, tgt=tgt, lm=lm, st=st, n=n):
                res = ma.match(src, tgt, landmarks=lm, lam=st["lam"], n_samples=n,
                               neighborhood=st["neighborhood"])
                res.path(20)
                return res

            seconds, res = median_time(run, repeats=3)
            row.append(f"{seconds:.2f} s, E={res.energy:.4f} (paper {PAPER[n][k]})")
        rows.append(row)
    print("\n## Table 1 (paper Fig. 4): match + 20-frame geodesic, median of 3\n")
    print(table(["points"] + [c for _, c in cases], rows))


def bench_exhaustive(n_pairs=10):
    """Worst ratio of our energy to the exhaustive search's, per family (N = 48 and 64)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "core"))
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    import closed_families as fam
    from reference.closed import exhaustive

    rows = []
    for name in fam.FAMILIES:
        ratios, ours_t, ref_t = [], [], []
        for k in range(n_pairs):
            rng = np.random.default_rng(7000 + k + 100 * fam.FAMILIES.index(name))
            n = 48 if k % 2 else 64
            src, tgt, lm, kw = fam.family(name, rng, n)
            seconds, res = median_time(
                lambda src=src, tgt=tgt, lm=lm, kw=kw, n=n: ma.match(
                    src, tgt, landmarks=lm, n_samples=n, **kw), repeats=1)
            ref_seconds, ref = median_time(
                lambda src=src, tgt=tgt, lm=lm, kw=kw, n=n: exhaustive(
                    src, tgt, n, lm, kw.get("lam", 0.0), kw.get("landmark_mode", "soft")),
                repeats=1)
            ratios.append(res.energy / ref)
            ours_t.append(seconds)
            ref_t.append(ref_seconds)
        rows.append([name, n_pairs, f"{max(ratios):.6f}", f"{min(ratios):.4f}",
                     f"{np.median(ours_t) * 1e3:.0f} ms", f"{np.median(ref_t) * 1e3:.0f} ms"])
    print("\n## Seed search against the exhaustive search (N = 48, 64)\n")
    print(table(["family", "pairs", "worst energy / exhaustive", "best", "ours (median)",
                 "exhaustive (median)"], rows))


@contextmanager
def seed_by_seed():
    """``ma.match`` on the old hard-landmark path (every seed through ``solve_dp``)."""

    class PerSeed(SeedSearch):
        def __init__(self, *args):
            super().__init__(*args, per_seed=True)

    real = closed_module.SeedSearch
    closed_module.SeedSearch = PerSeed
    try:
        yield
    finally:
        closed_module.SeedSearch = real


def hard_cases():
    """(name, source, target, pairs, λ, neighbourhood, sizes) of the hard-landmark rows."""
    src, tgt, lm, st = load("hands-fingertips")
    pairs = np.asarray(lm, dtype=float)
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "core"))
    import closed_families as fam

    rsrc, rtgt, rlm, _ = fam.family("hard", np.random.default_rng(7004), 100)
    rpairs = np.asarray(rlm, dtype=float)
    return [("hands-fingertips", src, tgt, pairs, st["lam"], st["neighborhood"], (80, 200)),
            ("hands, first pair", src, tgt, pairs[:1], st["lam"], st["neighborhood"],
             (100, 200)),
            ("random closed (hard family)", rsrc, rtgt, rpairs[:1], 100.0, 7, (100, 200)),
            ("random closed (hard family)", rsrc, rtgt, rpairs, 100.0, 7, (100, 200))]


def bench_hard(repeats=5):
    rows = []
    for name, src, tgt, pairs, lam, nbhd, sizes in hard_cases():
        for n in sizes:
            def run(mode, n=n, src=src, tgt=tgt, pairs=pairs, lam=lam, nbhd=nbhd):
                return ma.match(src, tgt, landmarks=pairs, lam=lam, landmark_mode=mode,
                                n_samples=n, neighborhood=nbhd)

            new_t, new = median_time(lambda run=run: run("hard"), repeats)
            with seed_by_seed():
                old_t, old = median_time(lambda run=run: run("hard"), repeats)
            soft_t, soft = median_time(lambda run=run: run("soft"), repeats)
            same = "yes" if new.energy == old.energy else f"NO ({new.energy - old.energy:.2e})"
            rows.append([name, n, len(pairs), f"{new_t * 1e3:.0f} ms", f"{old_t * 1e3:.0f} ms",
                         f"{old_t / new_t:.2f}", f"{soft_t * 1e3:.0f} ms",
                         f"{new_t / soft_t:.2f}", f"{new.energy:.5f}", same])
    print(f"\n## Hard landmarks on closed curves: batched vs seed by seed vs soft, median of "
          f"{repeats}\n")
    print(table(["case", "N", "pairs", "hard", "hard, seed by seed (old)", "speed-up", "soft",
                 "hard / soft", "hard energy", "same energy"], rows))


def main():
    quiet()
    quick = "--quick" in sys.argv
    print(f"machine: {machine()}")
    src, tgt, _, _ = load("hands-elastic")
    ma.match(src, tgt, n_samples=40).path(3)  # compile the kernels first
    for case in hard_cases()[:1]:
        ma.match(case[1], case[2], landmarks=case[3], landmark_mode="hard", n_samples=40)
    if "--hard" in sys.argv:
        bench_hard()
        return
    bench_table1()
    bench_match(quick)
    bench_geodesic()
    bench_hard()
    if not quick:
        bench_exhaustive()


if __name__ == "__main__":
    main()
