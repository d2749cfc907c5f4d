"""Shared by the Lottie and animated-SVG tests: morphs with a known answer, a real one, and
independent evaluators of what a player does (cubic-Bézier timing, SVG path data)."""

from __future__ import annotations

import re
from functools import lru_cache

import numpy as np

import morph_app as ma
from morph_app.animation.timing import Timing
from morph_app.examples import load_example

N = 48
FPS = 20.0


def linear_morph(timing: Timing, n_frames: int = 9):
    """A circle into a wavy ellipse, each point on a straight line in t.

    A player interpolating two frames linearly, with the timing function continuing the
    easing, then shows exactly :func:`analytic_shape` at every time (for the quadratic
    easings). Returns ``(frames (F, N, 2), schedule, source, target)``.
    """
    s = np.arange(N) / N
    src = np.c_[np.cos(2 * np.pi * s), np.sin(2 * np.pi * s)]
    tgt = np.c_[2.5 * np.cos(2 * np.pi * s) + 1.0,
                0.7 * np.sin(2 * np.pi * s) + 0.2 * np.sin(6 * np.pi * s)]
    schedule = timing.schedule(n_frames, FPS)
    t = schedule.t[:, None, None]
    return (1 - t) * src + t * tgt, schedule, src, tgt


def analytic_t(timing: Timing, n_frames: int, seconds: float) -> float:
    """The geodesic time the linear morph shows at ``seconds`` (forward, no loop)."""
    periods = seconds * FPS - timing.hold_start
    u = min(max(periods / (n_frames - 1), 0.0), 1.0)
    return float(timing.easing(u))


def bezier_y(x1, y1, x2, y2, x: float) -> float:
    """A CSS/SMIL cubic-Bézier timing function at ``x`` (bisection on x(s), then y(s))."""
    def comp(a, b, s):
        return 3 * a * s * (1 - s) ** 2 + 3 * b * s * s * (1 - s) + s ** 3
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if comp(x1, x2, mid) < x else (lo, mid)
    return comp(y1, y2, 0.5 * (lo + hi))


_NUM = re.compile(r"-?\d+(?:\.\d*)?(?:e-?\d+)?")
_COMMAND = re.compile(r"([MLCZmlcz])([^MLCZmlcz]*)")


def path_points(d: str) -> np.ndarray:
    """The vertices of an absolute ``M``/``L``/``C`` path (each command's end point): (m, 2).

    ``Z`` adds nothing; a cubic ``C c1 c2 p`` contributes ``p``.
    """
    out = []
    for cmd, args in _COMMAND.findall(d):
        nums = [float(v) for v in _NUM.findall(args)]
        if cmd in "Cc":
            out.extend(zip(nums[4::6], nums[5::6], strict=True))
        elif cmd in "MLml":
            out.extend(zip(nums[0::2], nums[1::2], strict=True))
    return np.array(out, dtype=float).reshape(-1, 2)


@lru_cache(maxsize=1)
def hands_result():
    """The bundled hands example (fingertip landmarks) matched on a coarse grid."""
    project = load_example("hands-fingertips")
    return ma.match(project.source, project.target, landmarks=project.landmarks,
                    n_samples=60)
