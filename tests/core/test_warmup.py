"""The warm-up covers every kernel module: the app's "preparing solvers" note and its
solver processes rely on it (a kernel it misses compiles during the user's first solve)."""

import importlib
import pkgutil

from numba.core.registry import CPUDispatcher

import morph_app.animation as animation
import morph_app.core as core
from morph_app.runtime import warmup


def _kernels(module):
    return {k: v for k, v in vars(module).items()
            if isinstance(v, CPUDispatcher) and v.__module__ == module.__name__}


def test_every_core_module_with_kernels_is_warmed_up():
    missing = []
    for package in (core, animation):
        for info in pkgutil.walk_packages(package.__path__, f"{package.__name__}."):
            module = importlib.import_module(info.name)
            if _kernels(module) and info.name not in warmup.KERNEL_MODULES:
                missing.append(info.name)
    assert missing == []


def test_the_warm_up_compiles_the_closed_hard_landmark_kernels():
    warmup.warm_up()
    for name, kernel in (("dp.forced", "forced_layout"), ("dp.forced_fill", "fill_forced_fast"),
                         ("dp.forced_many", "fill_forced_many"),
                         ("closed.rotation_rolls", "path_cross_each")):
        module = importlib.import_module(f"morph_app.core.{name}")
        assert _kernels(module)[kernel].signatures, f"{name}.{kernel} was not compiled"



def test_the_warm_up_compiles_every_kernel_the_quick_tier_waits_for():
    # the app's solve process leaves the quick tier once these are cached
    from morph_app.core.dp import kernel_tier
    from morph_app.core.dp.kernels import fill_uniform
    from morph_app.core.dp.many import fill_many

    warmup.warm_up()
    for kernel in (fill_uniform, fill_many, *kernel_tier._linked):
        assert kernel.signatures, f"{kernel.__name__} was not compiled"
