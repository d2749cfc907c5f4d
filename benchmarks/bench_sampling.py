"""A shape against a resampled copy of itself: how much the sampling decides (issue 34, item 3).

Copies of each of 26 MPEG-7 outlines (two of each class of the test subset, 100 points),
each table row the median and worst distance over the outlines, beside fdasrsf's
``elastic_distance_curve(closed=1)`` on the same curves (given in its closed convention, the
first point repeated last):

1. **A resampled copy**: 100 points of the closed polyline at a smooth warp of its own
   parameter, ``u + a/(2πk) (sin(2πk u + c) − sin c)`` with ``a`` in [0.03, 0.08] and ``k``
   in 1..3 drawn at random. The copy's points lie on the outline's edges, so it cuts the
   outline's corners: another polygon, near the outline. Ours at ``n_samples`` 100 to 400
   (a finer grid solves the same two polylines more exactly) and with
   ``sampling="arc-length"``; fdasrsf's distance, and the distance its own alignment (seed,
   rotation, warp) reaches on the two polylines, evaluated exactly by ``core/energy.py``;
   with ``--refined``, fdasrsf on the same two polylines with a point inserted halfway on
   every edge (200 points each, the curves unchanged).
2. **Two samplings of one polyline**: the outline with a point inserted on every edge,
   halfway on one copy and at a random 15-85 % of the edge on the other (rolled by an odd
   count, so it starts between two vertices): the same polyline twice, 200 points each.
3. **A moved, turned, scaled copy re-seeded by an odd count**: the same 100 points.

For scale, the median distance between two different outlines of one class is printed too.

    python benchmarks/bench_sampling.py                # about 10 min (fdasrsf's 3 × 26 pairs)
    python benchmarks/bench_sampling.py --refined      # and fdasrsf on the refined copies
    python benchmarks/bench_sampling.py --pairs 8      # the first 8 outlines only
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from _common import machine, quiet, table

import morph_app as ma
from morph_app.collections import distance_matrix

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "core"))

from closed_families import mpeg7_outlines, with_a_point_on_each_edge  # noqa: E402


def resampled_copy(points: np.ndarray, rng: np.random.Generator, count: int = 100):
    """The closed polyline through ``points`` sampled at ``count`` points of a smooth warp of
    its own (index) parameter."""
    closed = np.vstack([points, points[:1]])
    s = np.arange(len(closed)) / len(points)
    a, k, c = rng.uniform(0.03, 0.08), int(rng.integers(1, 4)), rng.uniform(0.0, 2.0 * np.pi)
    u = np.arange(count) / count
    g = u + a / (2.0 * np.pi * k) * (np.sin(2.0 * np.pi * k * u + c) - np.sin(c))
    return np.column_stack([np.interp(g, s, closed[:, d]) for d in range(points.shape[1])])


def halfway(points: np.ndarray) -> np.ndarray:
    """The closed polyline through ``points`` (N, d) with every edge halved: (2N, d)."""
    return with_a_point_on_each_edge(points, np.full(len(points), 0.5))


def _closed_columns(points: np.ndarray) -> np.ndarray:
    """fdasrsf's closed convention: ``(d, N + 1)`` columns, the first point repeated last
    (its ``shift_f`` re-seeds the first N and closes them again)."""
    return np.vstack([points, points[:1]]).T.copy()


def fdasrsf_alignment(p: np.ndarray, q: np.ndarray) -> tuple[float, float]:
    """fdasrsf's distance of the closed curves ``p`` and ``q`` (``(N, 2)``), and the elastic
    distance its alignment reaches on the two polylines, evaluated exactly.

    The search is ``find_rotation_and_seed_coord(closed=1)`` step by step (every fourth
    seed, Procrustes, its DP, the target resampled at the warp and projected to closed
    curves), so that its seed is known: the first value is what ``elastic_distance_curve``
    reports. Its warp (seed and ``gamI``) then becomes a circle map of our parameters and
    is evaluated by ``morph_app.core.energy`` on the polylines, at its best rotation.
    """
    import fdasrsf.curve_functions as cf
    import fdasrsf.utility_functions as uf

    from morph_app.core.energy import elastic_energy
    from morph_app.core.rotation import optimal_rotation
    from morph_app.core.sampling import sample_for_matching
    from morph_app.core.warp import Warp

    beta1, beta2 = (beta - cf.calculatecentroid(beta)[:, None]  # as it centres
                    for beta in (_closed_columns(p), _closed_columns(q)))
    n = len(p)
    q1 = cf.curve_to_q(beta1)[0]
    best = None
    for ctr in range(n // 4 + 1):
        shifted, _ = cf.find_best_rotation(beta1, cf.shift_f(beta2, 4 * ctr))
        gam_inv = uf.invertGamma(cf.optimum_reparam_curve(cf.curve_to_q(shifted)[0], q1,
                                                          0.0, "DP"))
        warped = cf.group_action_by_gamma_coord(shifted, gam_inv)
        q2 = cf.project_curve(cf.curve_to_q(warped)[0])
        d = float(np.arccos(np.clip(cf.innerprod_q2(q1, q2), -1.0, 1.0)))
        if best is None or d < best[0]:
            best = (d, (-4 * ctr) % n, gam_inv)  # shift_f(f, τ)[i] = f[(i − τ) mod n]
    reported, start, gam_inv = best
    grid = np.append(np.arange(n) / n, 1.0)
    warp = Warp(grid, (start + gam_inv * n) / n)
    src = sample_for_matching(ma.Curve(p, closed=True), grid)
    tgt = sample_for_matching(ma.Curve(q, closed=True), grid)
    energy = elastic_energy(src, tgt, warp, optimal_rotation(src, tgt, warp))
    return reported, float(2.0 * np.arcsin(min(np.sqrt(energy) / 2.0, 1.0)))


def fdasrsf_distance(p: np.ndarray, q: np.ndarray) -> float:
    import fdasrsf.curve_functions as cf

    return float(cf.elastic_distance_curve(_closed_columns(p), _closed_columns(q),
                                           closed=1)[0])


def ours(p: np.ndarray, q: np.ndarray, n: int, sampling: str = "as-given") -> float:
    """``distance_matrix``'s distance of the closed curves ``p`` and ``q`` at ``n`` samples."""
    curves = [ma.Curve(p, closed=True), ma.Curve(q, closed=True)]
    return float(distance_matrix(curves, n_samples=n, jobs=1, sampling=sampling)[0, 1])


class Rows:
    """One table: each row a distance over the pairs; ours counted against fdasrsf's
    distance and against the exact value of its alignment (``exact``, where known)."""

    def __init__(self, fda: np.ndarray, exact: np.ndarray | None = None):
        self.fda, self.exact = fda, exact
        self.rows: list[list[str]] = []

    def add(self, name: str, distances, seconds: float | None = None, counted: bool = True):
        d = np.asarray(distances)
        counts = [f"{int(np.sum(d <= ref))}/{len(d)}" if counted and ref is not None else ""
                  for ref in (self.fda, self.exact)]
        self.rows.append([name, f"{np.median(d):.4f}", f"{d.max():.4f}", *counts,
                          f"{1e3 * seconds / len(d):.0f} ms" if seconds is not None else ""])

    def timed(self, name: str, pairs, solve):
        t0 = time.process_time()
        d = [solve(p, q) for p, q in pairs]
        self.add(name, d, time.process_time() - t0)

    def print(self, title: str):
        print(f"## {title}\n")
        print(table(["distance", "median", "worst", "ours ≤ fdasrsf's",
                     "ours ≤ its alignment's", "CPU a pair"], self.rows) + "\n")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pairs", type=int, default=26, help="outlines (default all 26)")
    parser.add_argument("--refined", action="store_true",
                        help="fdasrsf on the resampled copies with every edge halved too")
    args = parser.parse_args(argv)
    quiet()
    shapes = mpeg7_outlines()
    outlines = [shapes[c, i] for c in range(len(shapes)) for i in (0, 3)][:args.pairs]
    rng = np.random.default_rng(5)
    copies = [(p, resampled_copy(p, rng)) for p in outlines]
    twice = []
    for p in outlines:
        uneven = with_a_point_on_each_edge(p, rng.uniform(0.15, 0.85, len(p)))
        twice.append((halfway(p), np.roll(uneven, -(2 * int(rng.integers(len(p))) + 1),
                                          axis=0)))
    ours(*copies[0], 100)  # kernels loaded (compiled on a first run)
    first_fda = fdasrsf_alignment(*copies[0])[0]
    assert first_fda == fdasrsf_distance(*copies[0]), "the replica is not fdasrsf's search"
    print(f"# A shape against a resampled copy of itself ({machine()}, {len(outlines)} "
          "MPEG-7 outlines)\n")

    for title, pairs, sizes, arc_sizes in (
            ("1. A resampled copy (100 points at a smooth warp of the outline's parameter)",
             copies, (100, 200, 400), (100,)),
            ("2. Two samplings of one polyline (200 points each)", twice, (200, 400),
             (100, 200))):
        fda, exact = np.array([fdasrsf_alignment(p, q) for p, q in pairs]).T
        rows = Rows(fda, exact)
        for n in sizes:
            rows.timed(f"ours, n_samples={n}", pairs, lambda p, q, n=n: ours(p, q, n))
        for n in arc_sizes:
            rows.timed(f'ours, sampling="arc-length", n_samples={n}', pairs,
                       lambda p, q, n=n: ours(p, q, n, "arc-length"))
        rows.add("fdasrsf `elastic_distance_curve(closed=1)`", fda, counted=False)
        rows.add("fdasrsf's alignment, evaluated exactly on the two polylines", exact,
                 counted=False)
        if args.refined and pairs is copies:
            rows.add("fdasrsf on the same polylines with every edge halved",
                     [fdasrsf_distance(halfway(p), halfway(q)) for p, q in pairs], counted=False)
        rows.print(title)

    turn = np.array([[0.6, -0.8], [0.8, 0.6]])
    moved = [(p, 2.5 * np.roll(p, -(2 * k + 1), axis=0) @ turn.T + [40.0, -7.0])
             for k, p in enumerate(outlines)]
    rows = Rows(np.array([fdasrsf_distance(p, q) for p, q in moved]))
    rows.timed("ours, n_samples=100", moved, lambda p, q: ours(p, q, 100))
    rows.add("fdasrsf `elastic_distance_curve(closed=1)`", rows.fda, counted=False)
    rows.print("3. A moved, turned, scaled copy re-seeded by an odd count (100 points)")

    other = [ours(shapes[c, 0], shapes[c, 3], 100) for c in range(len(shapes))]
    print(f"Two different outlines of one class (shapes 0 and 3 of each of the {len(shapes)} "
          f"classes; ours, n_samples=100): median {np.median(other):.4f}.")


if __name__ == "__main__":
    main()
