"""Load every numba kernel once on tiny problems.

numba compiles (first run) or loads from its cache (later runs) each kernel when it is first
called, holding the GIL meanwhile. The app runs :func:`warm_up` in the background as its
window shows (``morph_app.gui.common.solver_warmup``), so that the first solve of each kind never
freezes the window mid-interaction (napari warms its kernels the same way). On an empty
cache (:func:`cache_is_cold`) it first compiles in a child process, whose GIL is not the
window's.
"""

from __future__ import annotations

import importlib
import time

import numpy as np

from ..animation.crossings import in_between_crossings, self_crossings
from ..core.curve import Curve
from ..core.kernel_cache import is_cached
from ..core.landmarks import pairs_to_move
from ..core.match import match
from .warmup_first import warm_band, warm_ring

__all__ = ["warm_up", "cache_is_cold", "KERNEL_MODULES"]

# the modules whose kernels a solve, its frames and the crossing check call
KERNEL_MODULES = tuple(f"morph_app.{name}" for name in (
    "animation.crossings", "core.closed.alternation", "core.closed.geodesic", "core.closed.match",
    "core.closed.rotation_ring", "core.closed.rotation_rolls", "core.closed.search",
    "core.dp.band", "core.dp.band_fill",
    "core.dp.cancel", "core.dp.fill", "core.dp.forced", "core.dp.forced_fill",
    "core.dp.forced_many", "core.dp.kernels", "core.dp.kernels_block",
    "core.dp.kernels_narrow", "core.dp.lean",
    "core.dp.many", "core.dp.multires", "core.dp.parallel", "core.dp.pieces", "core.dp.prepare",
    "core.energy", "core.geodesic", "core.gradient.descent", "core.gradient.terms",
    "core.order_kernels", "core.rotation", "core.srv", "core.warp"))


def warm_up() -> float:
    """Run one tiny solve of each kind and a crossing check; returns the seconds it took."""
    started = time.perf_counter()
    x = np.linspace(0.0, 1.0, 12)
    a = Curve(np.c_[x, np.sin(3 * x)])
    b = Curve(np.c_[x, np.cos(2 * x)])
    th = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
    c = Curve(np.c_[np.cos(th), 0.5 * np.sin(th)], closed=True)
    d = Curve(np.c_[0.7 * np.cos(th), np.sin(th)], closed=True)
    lm = [(0.5, 0.5)]
    # closed, no landmark term: the compiled solve and alternation (core/closed/alternation),
    # which the quick tier of a first run waits for (kernel_tier.links_fused_fill)
    match(c, d, n_samples=12)
    for method in ("auto", "dp", "gradient", "dp+gradient"):
        match(a, b, landmarks=lm, lam=1.0, method=method, n_samples=12).path(3)
        match(c, d, landmarks=lm, lam=1.0, method=method, n_samples=12).path(3)
    match(a, b, landmarks=lm, landmark_mode="hard", n_samples=12)
    match(a, b, method="dp", n_samples=400)  # coarse to fine: the banded table's kernels
    match(c, d, landmarks=[(0.3, 0.35), (0.6, 0.62)], landmark_mode="hard", n_samples=12)
    match(a, b, landmarks=lm, lam=1.0, landmark_kind="point", symmetric=True, n_samples=12)
    warm_band()
    warm_ring()
    match(c, d, n_samples=12, rotation=False)  # the lean DP's compiled solve on its own
    bow = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
    for closed in (False, True):
        self_crossings(bow, closed)
        in_between_crossings(np.stack([bow[[0, 2, 1, 3]], bow, bow[[0, 2, 1, 3]]]), closed)
        pairs_to_move([(0.2, 0.5), (0.4, 0.3), (0.6, 0.7)], closed=closed)  # the app's flags
    return time.perf_counter() - started


def cache_is_cold() -> bool:
    """Whether some kernel has no numba cache index of this code yet (its first call would
    compile; :func:`~morph_app.core.kernel_cache.is_cached`)."""
    for name in KERNEL_MODULES:
        module = importlib.import_module(name)
        for value in vars(module).values():
            cache_file = getattr(getattr(value, "_cache", None), "_cache_file", None)
            if cache_file is not None and not is_cached(value):  # a kernel with cache=True
                return True
    return False
