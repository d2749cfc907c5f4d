"""Worst-case SVG load times at the safety caps (a benchmark, not a test; run it by hand).

``python tests/io/bench_svg_load.py``: builds the largest drawings the caps accept —
straight lines, cubic Béziers, arcs, many small shapes — and prints how long
``load_curve`` takes for each. The caps (``morph_app.io.svg_safety``) are meant to keep
every accepted file under 30 s on a 2-core laptop.
"""

from __future__ import annotations

import sys
import tempfile
import time
import warnings
from pathlib import Path

from morph_app.io import load_curve
from morph_app.io.svg_safety import MAX_SVG_NUMBERS, SHAPE_COST


def _doc(body: str) -> bytes:
    return f'<svg xmlns="http://www.w3.org/2000/svg">{body}</svg>'.encode()


def drawings() -> dict[str, bytes]:
    budget = MAX_SVG_NUMBERS - SHAPE_COST - 10
    n_line, n_cubic, n_arc = budget // 2, budget // 6, budget // 7
    n_circles = MAX_SVG_NUMBERS // SHAPE_COST - 1
    return {
        f"{n_line} lines": _doc('<path d="M 0 0 ' + " ".join(
            f"L {k} {k % 7}" for k in range(1, n_line)) + '"/>'),
        f"{n_cubic} cubics": _doc('<path d="M 0 0 ' + " ".join(
            f"C {k} 1 {k + 0.3} 2 {k + 1} 0" for k in range(n_cubic)) + '"/>'),
        f"{n_arc} arcs": _doc('<path d="M 0 0 ' + " ".join(
            f"A 5 5 0 0 1 {k + 1} 0" for k in range(n_arc)) + '"/>'),
        f"{n_circles} circles": _doc("".join(
            f'<circle cx="{k}" cy="0" r="1"/>' for k in range(n_circles))),
    }


def main() -> int:
    with tempfile.TemporaryDirectory() as d:
        for name, data in drawings().items():
            path = Path(d) / "big.svg"
            path.write_bytes(data)
            started = time.perf_counter()
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # "resampled to 100000 points"
                    load_curve(path, svg_samples=2000)
                outcome = "loaded"
            except ValueError as exc:
                outcome = f"refused: {exc}"
            print(f"{name:>20}: {time.perf_counter() - started:6.1f} s, "
                  f"{len(data) / 2**20:5.1f} MiB, {outcome}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
