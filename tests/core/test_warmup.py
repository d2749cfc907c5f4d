"""The warm-up covers every kernel module: the app's "preparing solvers" note and its
solver processes rely on it (a kernel it misses compiles during the user's first solve)."""

import importlib
import pkgutil

from numba.core.registry import CPUDispatcher

import morph_app.core as core
from morph_app.core import warmup


def _kernels(module):
    return {k: v for k, v in vars(module).items()
            if isinstance(v, CPUDispatcher) and v.__module__ == module.__name__}


def test_every_core_module_with_kernels_is_warmed_up():
    missing = []
    for info in pkgutil.iter_modules(core.__path__):
        module = importlib.import_module(f"morph_app.core.{info.name}")
        if _kernels(module) and info.name not in warmup.KERNEL_MODULES:
            missing.append(info.name)
    assert missing == []


def test_the_warm_up_compiles_the_closed_hard_landmark_kernels():
    warmup.warm_up()
    for name, kernel in (("dp_forced", "forced_layout"), ("dp_forced_fill", "fill_forced_fast"),
                         ("dp_forced_many", "fill_forced_many"),
                         ("rotation_rolls", "path_cross_each")):
        module = importlib.import_module(f"morph_app.core.{name}")
        assert _kernels(module)[kernel].signatures, f"{name}.{kernel} was not compiled"


def test_the_landmark_row_kernel_is_warmed_with_the_fills_own_types():
    """warm_dp_rows compiles _row_segment alone, beside the first solve's process: useful only
    if a real fill with a landmark term then finds that very signature (no second one)."""
    import numpy as np

    import morph_app as ma
    from morph_app.core import dp_kernels
    from morph_app.core.warmup_first import warm_dp_rows

    warm_dp_rows()
    th = np.linspace(0.0, 2 * np.pi, 40, endpoint=False)
    a = ma.Curve(np.c_[np.cos(th), 0.5 * np.sin(th)], closed=True)
    b = ma.Curve(np.c_[0.7 * np.cos(th), np.sin(th) + 0.2 * np.cos(3 * th)], closed=True)
    ma.match(a, b, landmarks=[(0.3, 0.35)], lam=5.0, method="dp", n_samples=40)
    ma.match(a.points[:, ::-1], b.points[:, ::-1], landmarks=[(0.3, 0.35)], lam=5.0,
             method="dp", n_samples=30)  # and an open fill
    assert len(dp_kernels._row_segment.signatures) == 1
