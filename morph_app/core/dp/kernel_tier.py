"""Which uniform DP fill a solve calls: the fused kernels, or on a first run the buffered one.

On an empty numba cache a closed first solve compiles for tens of seconds, a third of it
:func:`~morph_app.core.dp.kernels_block.row_fused` and the layers that link it in
(:func:`~morph_app.core.dp.kernels.fill_uniform`, :func:`~morph_app.core.dp.many.fill_many`;
numba optimises and emits a callee's code again in every caller). The buffered fill
(:func:`~morph_app.core.dp.kernels.fill_uniform_buffered`) gives the same table and path bit
for bit and compiles without it. The app's solve process therefore calls :func:`enter_quick`
when it finds the cache empty: its solves use the buffered fill (one screen target at a
time, from Python) while the background process compiles the fused kernels into the cache,
and :func:`quick` turns back to those as soon as their cache index exists and is this
code's (an index of older code, :mod:`~morph_app.core.kernel_cache`, loads nothing). A
solve's result does not depend on the tier; only its speed does (the buffered fill runs at
about 0.5–0.7×).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

__all__ = ["enter_quick", "links_fused_fill", "quick", "quick_tier", "uniform_fill"]

_state = {"quick": False, "forced": False}
#: kernels beyond the fills that call the fused fill (numba compiles it into each of them):
#: the quick tier lasts until each of them is in the cache too
_linked: list = []


def links_fused_fill(kernel):
    """Register a kernel that calls the fused fill (a decorator; returns ``kernel``): a
    solve uses it only off the quick tier, which lasts until it is cached."""
    _linked.append(kernel)
    return kernel


def enter_quick() -> None:
    """Use the buffered fill until the fused kernels are in the numba cache."""
    _state["quick"] = True


@contextlib.contextmanager
def quick_tier() -> Iterator[None]:
    """The buffered fill inside the block whatever the cache holds (tests, the warm-up)."""
    before = _state["forced"]
    _state["forced"] = True
    try:
        yield
    finally:
        _state["forced"] = before


def quick() -> bool:
    """Whether this solve should use the buffered fill (see the module docstring)."""
    if _state["forced"]:
        return True
    if _state["quick"] and _fused_cached():
        _state["quick"] = False  # the fused kernels load from the cache from now on
    return _state["quick"]


def uniform_fill():
    """The uniform fill a solve calls now: ``fill_uniform_buffered`` on the quick tier, else
    ``fill_uniform`` (the same arguments, table and path)."""
    from .kernels import fill_uniform, fill_uniform_buffered

    return fill_uniform_buffered if quick() else fill_uniform


def _fused_cached() -> bool:
    from ..kernel_cache import is_cached
    from .kernels import fill_uniform
    from .many import fill_many

    return all(is_cached(kernel) for kernel in (fill_uniform, fill_many, *_linked))
