"""Dynamic programming over the grid of both curves' parameters (paper §3.2, eqs. 27–30).

The driver is :mod:`.solve` (``solve_dp``: which table, band and pass a solve takes); the
arrays it needs are built and validated in :mod:`.prepare`; the numba kernels fill the
tables: :mod:`.kernels` (with :mod:`.kernels_block`'s fused rows and :mod:`.pieces`' exact
piece costs), :mod:`.fill` and :mod:`.parallel` (uniform grids, threads), :mod:`.band` and
:mod:`.band_fill` (banded tables), :mod:`.multires` (coarse to fine), :mod:`.cancel` (the
flag a kernel polls). A closed solve's many seeds use :mod:`.lean`, :mod:`.many`, and with
hard landmarks :mod:`.forced`, :mod:`.forced_fill`, :mod:`.forced_many`.
"""

from __future__ import annotations

from ..._lazy import LazyExports

# public name -> submodule that defines it (loaded on first use, as ``morph_app.core``'s)
_EXPORTS = {
    "DPResult": ".solve",
    "solve_dp": ".solve",
    "step_set": ".solve",
}

__all__ = list(_EXPORTS)

_LAZY = LazyExports(__name__, globals(), _EXPORTS, submodules=True)
__getattr__ = _LAZY.getattr
__dir__ = _LAZY.dir
