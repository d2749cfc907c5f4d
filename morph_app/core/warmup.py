"""Load every numba kernel once on tiny problems.

numba compiles (first run) or loads from its cache (later runs) each kernel when it is first
called, holding the GIL meanwhile. The app calls :func:`warm_up` before its window shows, so
that the first solve of each kind never freezes the window (napari warms its kernels the
same way).
"""

from __future__ import annotations

import time

import numpy as np

from .curve import Curve
from .match import match

__all__ = ["warm_up"]


def warm_up() -> float:
    """Run one tiny solve of each kind; returns the seconds it took."""
    started = time.perf_counter()
    x = np.linspace(0.0, 1.0, 12)
    a = Curve(np.c_[x, np.sin(3 * x)])
    b = Curve(np.c_[x, np.cos(2 * x)])
    th = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
    c = Curve(np.c_[np.cos(th), 0.5 * np.sin(th)], closed=True)
    d = Curve(np.c_[0.7 * np.cos(th), np.sin(th)], closed=True)
    lm = [(0.5, 0.5)]
    for method in ("dp", "gradient", "dp+gradient"):
        match(a, b, landmarks=lm, lam=1.0, method=method, n_samples=12).path(3)
        match(c, d, landmarks=lm, lam=1.0, method=method, n_samples=12).path(3)
    match(a, b, landmarks=lm, landmark_mode="hard", n_samples=12)
    match(a, b, landmarks=lm, lam=1.0, landmark_kind="point", symmetric=True, n_samples=12)
    return time.perf_counter() - started
