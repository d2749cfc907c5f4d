"""Closed curves at shape-database scale: the MPEG-7 CE-Shape-1 outlines (issue 34).

1. **A pair, side by side.** Random pairs of the 1 300 outlines (100 points each, half of
   one class): ``ma.match(a, b, n_samples=100)`` — match plus the distance that
   ``distance_matrix`` reports (the great-circle angle of the aligned pair, docs/design.md
   §2) — against fdasrsf's ``elastic_distance_curve(beta1, beta2, closed=1)`` on the same
   pairs in the same run, pair by pair interleaved: wall and CPU seconds per pair, and
   their ratio.
2. **Throughput.** Pairs per second on one core (section 1's pairs, serial) and on all cores
   (``distance_matrix(..., jobs=cores)`` on a sub-database of ``--classes`` classes × 20
   shapes); the projected time of all 844 350 pairs of the 1 300 shapes from each.
3. **Retrieval.** The bullseye score (each shape's 40 nearest, the query itself included as
   is usual on this set, share of its class's 20) of our distance matrix on the
   sub-database, all rows, and beside fdasrsf's on a sample of ``--fda-rows`` rows (the
   full fdasrsf matrix is out of reach: about 2 s a pair), ours on the same rows.
   A sub-database's bullseye is higher than the full set's (fewer classes to confuse).

4. **All pairs, measured** (``--all``, hours): ``distance_matrix`` of all 1 300 shapes on
   ``--jobs`` processes, its wall time and the bullseye of all 1 300 rows (the set's
   standard retrieval score); ``--cache FILE`` keeps the solved pairs, so a stopped run
   (Ctrl-C, or a session's end) resumes. Each part's wall time, pairs and library version
   (the git tree of ``morph_app/``) go to the ledger ``FILE.parts.json`` beside the cache;
   the measured time is the sum of the parts, and a ledger whose parts ran different
   library code says so instead of summing. ``--all-only`` skips sections 1–3.
   ``--all-fda-rows K`` puts fdasrsf's bullseye on ``K`` random rows of the whole set
   beside ours on the same rows (each row is 1 299 fdasrsf pairs, about 20 min on two
   cores); with ``--cache FILE`` its distances are kept in ``FILE.fda_rows.npz``.

Run: ``python benchmarks/bench_database.py [--pairs 60] [--fda-pairs 60] [--classes 4]
[--fda-rows 4] [--jobs 2] [--all [--all-only] [--cache FILE] [--all-fda-rows K]]``. Needs
``../shared/data/mpeg7/mpeg7_65x20x100.npz`` (or ``--data PATH``); falls back to the test
subset ``tests/data/mpeg7_13x6x100.npz`` (6 shapes a class, so the bullseye there counts the
12 nearest). Timings need a quiet machine; say when it was not.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from datetime import UTC, datetime
from multiprocessing import get_context
from pathlib import Path

import numpy as np
from _common import machine, quiet, table

import morph_app as ma
from morph_app.collections import distance_matrix
from morph_app.io.atomic import atomic_target

ROOT = Path(__file__).resolve().parent.parent
FULL = [up / "shared" / "data" / "mpeg7" / "mpeg7_65x20x100.npz"
        for up in (ROOT.parent, ROOT.parent.parent)]  # beside the checkout or its worktrees
SUBSET = ROOT / "tests" / "data" / "mpeg7_13x6x100.npz"
ALL_PAIRS = 1300 * 1299 // 2
N = 100


def load(path: Path | None) -> np.ndarray:
    for p in ([path] if path else []) + FULL + [SUBSET]:
        if p is not None and p.exists():
            print(f"data: {p}")
            return np.load(p)["curves"]
    raise SystemExit("no MPEG-7 data found (give --data PATH)")


def fda_distance(pair) -> tuple[float, float]:
    """fdasrsf's closed elastic distance of one pair and its CPU seconds."""
    import fdasrsf.curve_functions as cf

    a, b = pair
    t0 = time.process_time()
    d = cf.elastic_distance_curve(np.array(a.T), np.array(b.T), closed=1)[0]
    return float(d), time.process_time() - t0


def ours(a, b):
    return ma.match(ma.Curve(a, closed=True), ma.Curve(b, closed=True), n_samples=N).distance


def bullseye(D: np.ndarray, labels: np.ndarray, rows, top: int) -> float:
    """Mean share of each row's class among its ``top`` nearest (itself included)."""
    per_class = np.sum(labels == labels[0])
    out = []
    for i in rows:
        near = np.argsort(D[i], kind="stable")[:top]
        out.append(np.sum(labels[near] == labels[i]) / per_class)
    return float(np.mean(out))


def main() -> None:
    quiet()
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", type=Path)
    ap.add_argument("--pairs", type=int, default=60)
    # fdasrsf on every pair by default: the ratio of 10 pairs moved with the pairs drawn
    ap.add_argument("--fda-pairs", type=int, default=60)
    ap.add_argument("--classes", type=int, default=4)
    ap.add_argument("--fda-rows", type=int, default=4)
    ap.add_argument("--jobs", type=int, default=os.cpu_count())
    ap.add_argument("--all", action="store_true", help="also all pairs of the set (hours)")
    ap.add_argument("--all-only", action="store_true", help="with --all: skip sections 1-3")
    ap.add_argument("--cache", type=Path, help="resumable store of --all's pairs")
    ap.add_argument("--all-fda-rows", type=int, default=0,
                    help="with --all: fdasrsf's bullseye on this many rows of the whole set")
    args = ap.parse_args()
    if (args.all_only or args.all_fda_rows) and not args.all:
        ap.error("--all-only and --all-fda-rows need --all")
    curves = load(args.data)
    # a stop saves the cache and the ledger (their finally blocks): SIGTERM exits, and SIGINT
    # interrupts even where the shell started the run in the background with it ignored
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    signal.signal(signal.SIGINT, signal.default_int_handler)
    print(machine(), f"load average at start {os.getloadavg()[0]:.1f}")
    if not args.all_only:
        side_by_side(args, curves)
    if args.all:
        D, labels = all_pairs(curves, args.jobs, args.cache)
        if args.all_fda_rows > 0:
            fda_rows_of_all(curves, D, labels, args.all_fda_rows, args.jobs, args.cache)
    print(f"\nload average at end {os.getloadavg()[0]:.1f}")


def fda_rows(sub: np.ndarray, sample, jobs: int) -> tuple[np.ndarray, float]:
    """fdasrsf's distances of the rows ``sample`` against every shape of ``sub`` (other
    rows ∞) and the wall seconds they took on ``jobs`` processes."""
    pairs = [(sub[i], sub[j]) for i in sample for j in range(len(sub)) if j != i]
    t0 = time.perf_counter()
    with get_context("spawn").Pool(jobs) as pool:
        got = iter(pool.map(fda_distance, pairs))
    F = np.full((len(sub), len(sub)), np.inf)
    for i in sample:
        F[i, i] = 0.0
        for j in range(len(sub)):
            if j != i:
                F[i, j] = next(got)[0]
    return F, time.perf_counter() - t0


def side_by_side(args, curves: np.ndarray) -> None:
    """Sections 1-3: a pair beside fdasrsf's, throughput, bullseye on a sub-database."""
    n_cls, per = curves.shape[:2]
    top = 2 * per
    rng = np.random.default_rng(34)
    # 1. a pair, side by side
    pairs = []
    for k in range(args.pairs):
        c0 = int(rng.integers(n_cls))
        c1 = c0 if k % 2 == 0 else int((c0 + rng.integers(1, n_cls)) % n_cls)
        i, j = rng.choice(per, 2, replace=False)
        pairs.append((curves[c0, i], curves[c1, j]))
    ours(*pairs[0])  # compiled kernels loaded
    fda_distance(pairs[0])  # fdasrsf imported and its kernels loaded
    wall, cpu, fda_wall, fda_cpu = [], [], [], []
    for k, (a, b) in enumerate(pairs):
        t0, c0 = time.perf_counter(), time.process_time()
        ours(a, b)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        if k < args.fda_pairs:  # interleaved: a change of load falls on both alike
            t0 = time.perf_counter()
            fda_cpu.append(fda_distance((a, b))[1])
            fda_wall.append(time.perf_counter() - t0)
    ours_pair = float(np.mean(wall))
    fda_pair = float(np.mean(fda_wall))
    rows = [["ours: match + distance (mean)", f"{1e3 * np.mean(wall):.1f}",
             f"{1e3 * np.mean(cpu):.1f}", f"{1e3 * np.median(wall):.1f}"],
            ["fdasrsf elastic_distance_curve(closed=1)", f"{1e3 * fda_pair:.0f}",
             f"{1e3 * np.mean(fda_cpu):.0f}", f"{1e3 * np.median(fda_wall):.0f}"],
            ["ratio (ours / fdasrsf, same pairs)",
             f"1/{np.mean(fda_wall) / np.mean(wall[:args.fda_pairs]):.0f}",
             f"1/{np.mean(fda_cpu) / np.mean(cpu[:args.fda_pairs]):.0f}", ""]]
    print(f"\n1. A pair at N = {N} ({args.pairs} pairs, fdasrsf on the first "
          f"{args.fda_pairs})")
    print(table(["", "wall ms", "CPU ms", "median wall ms"], rows))

    # 2. throughput and 3. retrieval on a sub-database
    classes = np.unique(np.linspace(0, n_cls - 1, args.classes).round().astype(int))
    sub = curves[classes].reshape(-1, curves.shape[2], 2)
    labels = np.repeat(classes, per)
    shapes = [ma.Curve(c, closed=True) for c in sub]
    t0 = time.perf_counter()
    D = distance_matrix(shapes, n_samples=N, jobs=args.jobs)
    matrix_s = time.perf_counter() - t0
    n_pairs = len(sub) * (len(sub) - 1) // 2
    rate_all = n_pairs / matrix_s
    rate_one = 1.0 / ours_pair
    print(f"\n2. Throughput (sub-database: {len(classes)} classes x {per} = {len(sub)} "
          f"shapes, {n_pairs} pairs)")
    print(table(["", "pairs/s", f"all {ALL_PAIRS} pairs (projected)"],
                [["one core, serial", f"{rate_one:.1f}", f"{ALL_PAIRS / rate_one / 3600:.1f} h"],
                 [f"{args.jobs} cores, distance_matrix", f"{rate_all:.1f}",
                  f"{ALL_PAIRS / rate_all / 3600:.1f} h"],
                 ["fdasrsf, one core", f"{1.0 / fda_pair:.2f}",
                  f"{ALL_PAIRS * fda_pair / 3600:.0f} h"]]))

    sample = rng.choice(len(sub), min(args.fda_rows, len(sub)), replace=False)
    F, fda_s = fda_rows(sub, sample, args.jobs)
    print(f"\n3. Bullseye ({top} nearest, itself included; fdasrsf: {len(sample)} rows, "
          f"{len(sample) * (len(sub) - 1)} pairs in {fda_s:.0f} s on {args.jobs} processes)")
    print(table(["distance", "rows", "bullseye"],
                [["ours (great-circle, match)", f"all {len(sub)}",
                  f"{100 * bullseye(D, labels, range(len(sub)), top):.1f} %"],
                 ["ours (great-circle, match)", f"sample of {len(sample)}",
                  f"{100 * bullseye(D, labels, sample, top):.1f} %"],
                 ["fdasrsf elastic_distance_curve", f"sample of {len(sample)}",
                  f"{100 * bullseye(F, labels, sample, top):.1f} %"]]))


def library_version() -> str:
    """The git tree of ``morph_app/`` (``+dirty`` with uncommitted changes there): parts of
    a run with the same version ran the same library code."""
    def git(*cmd):
        return subprocess.run(["git", *cmd], cwd=ROOT, capture_output=True, text=True,
                              check=False).stdout.strip()
    tree = git("rev-parse", "HEAD:morph_app") or "unknown"
    return tree + ("+dirty" if git("status", "--porcelain", "--", "morph_app") else "")


def read_ledger(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return json.loads(path.read_text())["parts"]


def write_ledger(path: Path, parts: list[dict]) -> None:
    """Atomically (a stopped run must not leave a half-written ledger)."""
    with atomic_target(path) as tmp:
        tmp.write_text(json.dumps({"parts": parts}, indent=1) + "\n")


def all_pairs(curves: np.ndarray, jobs: int, cache: Path | None) -> tuple[np.ndarray, np.ndarray]:
    """Section 4: the whole set's distance matrix, timed, and its bullseye; returns the
    matrix and the shapes' class labels."""
    n_cls, per = curves.shape[:2]
    shapes = [ma.Curve(c, closed=True) for c in curves.reshape(-1, curves.shape[2], 2)]
    labels = np.repeat(np.arange(n_cls), per)
    n_pairs = len(shapes) * (len(shapes) - 1) // 2
    ledger = cache.with_name(cache.name + ".parts.json") if cache is not None else None
    parts = read_ledger(ledger) if ledger is not None else []
    shown = [-1]
    done = {"first": None, "last": 0}

    def progress(n_done, total):
        if done["first"] is None:
            done["first"] = n_done  # the pairs the cache held already
        done["last"] = n_done
        step = int(20 * n_done / total)  # a line every 5 %
        if step > shown[0]:
            shown[0] = step
            print(f"  {n_done} of {total} pairs, {time.perf_counter() - t0:.0f} s", flush=True)

    part = {"library": library_version(), "machine": machine(), "jobs": jobs,
            "started": datetime.now(UTC).isoformat(timespec="seconds"),
            "load_at_start": round(os.getloadavg()[0], 2)}
    t0 = time.perf_counter()
    try:
        D = distance_matrix(shapes, n_samples=N, jobs=jobs, cache=cache, progress=progress)
    finally:  # a stopped part is recorded too: its pairs are in the cache
        seconds = time.perf_counter() - t0
        part.update(seconds=round(seconds, 1), pairs_before=done["first"] or 0,
                    pairs_after=done["last"], load_at_end=round(os.getloadavg()[0], 2))
        if ledger is not None and part["pairs_after"] > part["pairs_before"]:
            parts.append(part)
            write_ledger(ledger, parts)
            print(f"  part {len(parts)}: {part['pairs_after'] - part['pairs_before']} pairs in "
                  f"{seconds:.0f} s, ledger {ledger}", flush=True)
    if not parts:  # no cache, or every pair cached and nothing solved
        parts = [part]
    versions = {p["library"] for p in parts}
    total = sum(p["seconds"] for p in parts)
    solved = sum(p["pairs_after"] - p["pairs_before"] for p in parts)
    how = (f"{total:.0f} s ({total / 3600:.2f} h) measured in {len(parts)} part(s), "
           f"{solved} pairs solved ({solved / max(total, 1e-9):.1f} pairs/s)"
           if len(versions) == 1 else
           f"not summed: its {len(parts)} parts ran different library code ({sorted(versions)})")
    print(f"\n4. All {n_pairs} pairs of {len(shapes)} shapes on {jobs} processes: {how}; "
          f"bullseye of all rows ({2 * per} nearest, itself included): "
          f"{100 * bullseye(np.asarray(D), labels, range(len(shapes)), 2 * per):.1f} %")
    return np.asarray(D), labels


def fda_rows_of_all(curves: np.ndarray, D: np.ndarray, labels: np.ndarray, k: int, jobs: int,
                    cache: Path | None) -> None:
    """fdasrsf's bullseye on ``k`` random rows of the whole set beside ours on them."""
    per = curves.shape[1]
    shapes = curves.reshape(-1, curves.shape[2], 2)
    sample = np.sort(np.random.default_rng(1300).choice(len(shapes), k, replace=False))
    print(f"  fdasrsf on rows {sample.tolist()} "
          f"(classes {sorted(set(labels[sample].tolist()))}) ...", flush=True)
    F, fda_s = fda_rows(shapes, sample, jobs)
    if cache is not None:
        with atomic_target(cache.with_name(cache.name + ".fda_rows.npz")) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, rows=sample, distances=F[sample])
    top = 2 * per
    each = [f"{100 * bullseye(D, labels, [i], top):.0f}/{100 * bullseye(F, labels, [i], top):.0f}"
            for i in sample]
    print(f"  the same {k} rows of all {len(shapes)} shapes ({k * (len(shapes) - 1)} fdasrsf "
          f"pairs in {fda_s:.0f} s on {jobs} processes): bullseye ours "
          f"{100 * bullseye(D, labels, sample, top):.1f} %, fdasrsf "
          f"{100 * bullseye(F, labels, sample, top):.1f} % (each row, ours/fdasrsf: "
          f"{', '.join(each)} %)")


if __name__ == "__main__":
    main()
