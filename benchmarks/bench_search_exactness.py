"""The default closed search against the exhaustive one on real outlines (issue 34, item 1).

Each set is ``mpeg7_pairs(default_rng(SEED), COUNT)`` of ``tests/core/closed_families.py``:
MPEG-7 CE-Shape-1 outlines of the test subset (13 classes × 6 shapes × 100 points),
alternately of one class and of two. For every pair, at ``n_samples`` (100, the outlines'
own sampling), the exhaustive search's value — ``exact=True``: every seed at full
resolution, the DP from the seed's unwarped Procrustes rotation, alternated with Procrustes
to the end (``--reference plain``: the test suite's plain reference ``reference.closed``
instead, about 40× slower, the same values) — and the default match's. Printed per set and
in all: the worst excess of the default over the exhaustive value, how many pairs are within
0.5 % and how many above 2 % (the issue asks for at least 95 % and none), the worst pairs,
and the CPU time a pair of each.

``--data PATH`` draws the pairs, by the same rule, from the outlines of another file of
that layout: ``--data ../shared/data/mpeg7/mpeg7_65x20x100.npz``, the whole database (1 300
outlines, of which the search's constants met only the subset's 78), for pairs held out from
every tuning; its values are cached under the file's name.

``--variant NAME=EXPR[;NAME=EXPR...]`` (repeatable) runs the default match again with
constants of ``morph_app.core.closed.search`` set (Python literals), interleaved pair by
pair with the default, so that a change of the search is measured on the same pairs in the
same process: ``--variant PROXY_NEIGHBORHOOD=None``. ``--cache FILE`` keeps the exhaustive
values (JSON, written atomically) for the next run.

    python benchmarks/bench_search_exactness.py                  # the 770 pairs, about 6 min
    python benchmarks/bench_search_exactness.py --quick          # 40 pairs
    python benchmarks/bench_search_exactness.py --sets 781:100,782:100 --cache refs.json
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
import time
from pathlib import Path

import numpy as np
from _common import machine, quiet, table

import morph_app as ma
import morph_app.core.closed.search as search
from morph_app.io.atomic import atomic_target

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "core"))
sys.path.insert(0, str(ROOT / "tests"))

from closed_families import mpeg7_pairs  # noqa: E402

#: the sets the README quotes: the 70 the search's margins were set on (34, 7), 100 held out
#: (2026, 4242), and three sets of 200 drawn afresh as the search changed (777-782)
DEFAULT_SETS = "34:40,7:30,2026:50,4242:50,777:100,778:100,779:100,780:100,781:100,782:100"
QUICK_SETS = "781:20,782:20"


def parse_sets(text: str) -> list[tuple[int, int]]:
    sets = []
    for item in text.split(","):
        seed, _, count = item.partition(":")
        sets.append((int(seed), int(count)))
    return sets


def parse_variant(text: str) -> dict[str, object]:
    """``NAME=EXPR[;NAME=EXPR...]`` as a dict of the search's constants."""
    constants = {}
    for item in text.split(";"):
        name, _, expr = item.partition("=")
        if not hasattr(search, name):
            raise SystemExit(f"morph_app.core.closed.search has no constant {name}")
        constants[name] = ast.literal_eval(expr)
    return constants


def load_outlines(path: Path) -> np.ndarray:
    """The ``curves`` array (classes, shapes, points, 2) of an .npz file."""
    if not path.exists():
        raise SystemExit(f"no such file: {path}")
    shapes = np.load(path)["curves"]
    if shapes.ndim != 4 or shapes.shape[-1] != 2 or shapes.shape[1] < 2:
        raise SystemExit(f"{path}: 'curves' is {shapes.shape}, not (classes, shapes, points, 2)")
    return shapes


def exhaustive_value(src, tgt, n: int, reference: str) -> float:
    if reference == "plain":
        from reference.closed import exhaustive

        return float(exhaustive(src, tgt, n))
    return float(ma.match(src, tgt, n_samples=n, exact=True).energy)


def timed_match(src, tgt, n: int, constants: dict) -> tuple[float, float]:
    saved = {name: getattr(search, name) for name in constants}
    try:
        for name, value in constants.items():
            setattr(search, name, value)
        t0 = time.process_time()
        energy = ma.match(src, tgt, n_samples=n).energy
        return float(energy), time.process_time() - t0
    finally:
        for name, value in saved.items():
            setattr(search, name, value)


def summary(excess: np.ndarray, keys: list[str]) -> list:
    worst = [i for i in np.argsort(-excess)[:3] if excess[i] > 0.005]
    return [f"{100 * excess.max():+.2f} %", f"{int(np.sum(excess <= 0.005))}/{len(excess)}",
            int(np.sum(excess > 0.02)),
            ", ".join(f"{keys[i]} {100 * excess[i]:+.2f} %" for i in worst) or "none over 0.5 %"]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sets", default=DEFAULT_SETS, help="SEED:COUNT,... (mpeg7_pairs)")
    parser.add_argument("--quick", action="store_true", help=f"--sets {QUICK_SETS}")
    parser.add_argument("--n", type=int, default=100, help="n_samples (default 100)")
    parser.add_argument("--reference", choices=("exact", "plain"), default="exact")
    parser.add_argument("--variant", action="append", default=[],
                        metavar="NAME=EXPR[;NAME=EXPR...]")
    parser.add_argument("--cache", type=Path, help="JSON file of exhaustive values")
    parser.add_argument("--data", type=Path,
                        help="outlines (classes, shapes, points, 2) in an .npz 'curves' array "
                             "(default: the test subset)")
    args = parser.parse_args(argv)
    quiet()
    sets = parse_sets(QUICK_SETS if args.quick else args.sets)
    runs = {"default": {}} | {v: parse_variant(v) for v in args.variant}
    cache = json.loads(args.cache.read_text()) if args.cache and args.cache.exists() else {}
    shapes = None if args.data is None else load_outlines(args.data)
    prefix = "" if args.data is None else f"{args.data.stem}:"
    warm = mpeg7_pairs(np.random.default_rng(0), 1, shapes)[0]
    ma.match(warm[0], warm[1], n_samples=args.n)  # kernels loaded (compiled on a first run)
    drawn = "the test subset" if args.data is None else f"{args.data.name}"
    print(f"# The closed search against the exhaustive one ({machine()}, N = {args.n}, "
          f"reference: {args.reference}, pairs from {drawn})\n")
    rows_by_run = {name: [] for name in runs}
    every = {name: ([], []) for name in runs}
    ref_time: list[float] = []
    time_by_run: dict[str, list[float]] = {name: [] for name in runs}
    for seed, count in sets:
        got = {name: ([], []) for name in runs}
        for k, (src, tgt, _) in enumerate(mpeg7_pairs(np.random.default_rng(seed), count,
                                                      shapes)):
            key = f"{prefix}{seed}:{k}:{args.n}:{args.reference}"
            if key not in cache:
                t0 = time.process_time()
                cache[key] = exhaustive_value(src, tgt, args.n, args.reference)
                ref_time.append(time.process_time() - t0)
            for name, constants in runs.items():
                energy, seconds = timed_match(src, tgt, args.n, constants)
                got[name][0].append(energy / cache[key] - 1.0)
                got[name][1].append(f"({seed}, {k})")
                time_by_run[name].append(seconds)
        for name in runs:
            excess, keys = np.array(got[name][0]), got[name][1]
            rows_by_run[name].append([f"{seed} × {count}", *summary(excess, keys)])
            every[name][0].extend(excess)
            every[name][1].extend(keys)
        if args.cache:
            with atomic_target(args.cache) as tmp:
                Path(tmp).write_text(json.dumps(cache))
    header = ["set (seed × pairs)", "worst", "within 0.5 %", "above 2 %", "worst pairs (seed, k)"]
    for name in runs:
        rows = rows_by_run[name] + [["all", *summary(np.array(every[name][0]),
                                                     every[name][1])]]
        print(f"## {name}: {1e3 * np.mean(time_by_run[name]):.1f} ms of CPU a pair\n")
        print(table(header, rows) + "\n")
    if ref_time:
        print(f"The exhaustive search: {1e3 * np.mean(ref_time):.0f} ms of CPU a pair "
              f"({len(ref_time)} pairs computed, the others from the cache).")


if __name__ == "__main__":
    main()
