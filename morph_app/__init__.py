"""morph_app: landmark-guided elastic morphing of curves and motions.

After Bauer, Eslitzbichler and Grasmair, *Landmark-Guided Elastic Shape Analysis of Human
Character Motions*. ``import morph_app as ma``; docs/design.md §4 is the contract.

Every public name loads on first use (PEP 562): ``import morph_app`` itself costs next to
nothing, and the command line prints its help and its argument errors without importing
numba or scipy.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import sys

from ._lazy import LazyExports

__version__ = "0.2.0"

# public name -> module that defines it (relative to this package)
_CORE_NAMES = ("Curve", "Warp", "InputError", "InternalError", "Cancelled", "match",
               "MatchResult", "SeedCosts", "SolveOptions")
_OPTIONAL = {
    "audit_landmarks": ".core.audit",
    "match_shapes": ".core.parts",
    "audit_shape_landmarks": ".core.parts_audit",
    "match_chain": ".core.chain",
    "match_shape_chain": ".core.shape_chain",
    "suggest_landmarks": ".core.suggest",
    "self_crossings": ".animation.crossings",
    "distance_matrix": ".collections",
    "nearest": ".collections",
    "elastic_mean": ".collections",
    "shape_modes": ".collections",
    "cluster": ".collections",
    "elastic_depth": ".collections",
}


def _module_available(name: str) -> bool:
    """Whether the module ``name`` (absolute, or relative to this package) exists.

    Found on disk without importing it or its parent packages, whose ``__init__`` may be
    costly (``morph_app.motion`` loads numba).
    """
    if name.startswith("."):
        name = __name__ + name
    if name in sys.modules:
        return True
    parts = name.split(".")
    spec = importlib.util.find_spec(parts[0])
    for k in range(2, len(parts) + 1):
        if spec is None or spec.submodule_search_locations is None:
            return False
        spec = importlib.machinery.PathFinder.find_spec(
            ".".join(parts[:k]), list(spec.submodule_search_locations))
    return spec is not None


# core names resolve through morph_app.core (itself lazy), wherever it keeps them
_EXPORTS = {name: ".core" for name in _CORE_NAMES}
_EXPORTS.update({name: mod for name, mod in _OPTIONAL.items() if _module_available(mod)})

__all__ = [*_EXPORTS, "io", "__version__"]


# a subpackage may be reached as an attribute too: ``ma.io``, ``ma.core``, ``ma.motion``
_LAZY = LazyExports(__name__, globals(), _EXPORTS, submodules=True)
__getattr__ = _LAZY.getattr
__dir__ = _LAZY.dir
