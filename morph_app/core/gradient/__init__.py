"""Gradient descent on the warp (paper §3.3).

:mod:`.descent` is the driver (``gradient_descent``, the node-grid descent); the energy's
gradients and the update of the warp are :mod:`.terms`' kernels; :mod:`.start` descends from
the identity coarse to fine; :mod:`.dct` holds the cosine transforms of the smoothing.
"""

from __future__ import annotations

from ..._lazy import LazyExports

# public name -> submodule that defines it (loaded on first use, as ``morph_app.core``'s)
_EXPORTS = {
    "GradientResult": ".descent",
    "WarpGradient": ".descent",
    "PsiGradient": ".descent",
    "gradient_descent": ".descent",
    "NodeGridDescent": ".descent",
    "NodeGridResult": ".descent",
    "warp_gradient": ".descent",
    "psi_gradient": ".descent",
    "warp_from_psi": ".descent",
}

__all__ = list(_EXPORTS)

_LAZY = LazyExports(__name__, globals(), _EXPORTS, submodules=True)
__getattr__ = _LAZY.getattr
__dir__ = _LAZY.dir
