"""Pure numerics of landmark-guided elastic matching (no Qt, no files).

The public names load on first use (PEP 562), so ``import morph_app.core.errors`` or
``morph_app.core.options`` (the CLI's argument checks) never imports numba or scipy.
"""

from __future__ import annotations

import sys
import types

from .._lazy import LazyExports

# public name -> submodule that defines it
_EXPORTS = {
    "Curve": ".curve",
    "Warp": ".warp",
    "InputError": ".errors",
    "InternalError": ".errors",
    "Cancelled": ".errors",
    "match": ".match",
    "MatchResult": ".problem",
    "SeedCosts": ".problem",
    "Method": ".options",
    "LandmarkMode": ".options",
    "LandmarkKind": ".options",
    "SolveOptions": ".options",
    "EnergyParts": ".energy",
    "evaluate_energy": ".energy",
    "srv_transform": ".srv",
    "srv_inverse": ".srv",
}

__all__ = list(_EXPORTS)


# a submodule (``morph_app.core.landmarks``) may be reached as an attribute too
_LAZY = LazyExports(__name__, globals(), _EXPORTS, submodules=True)
__getattr__ = _LAZY.getattr
__dir__ = _LAZY.dir


class _Package(types.ModuleType):
    """``morph_app.core.match`` is both a submodule and the function it defines. Importing
    the submodule makes the import system set the package attribute to the module; keep
    the function there instead, as an eager ``from .match import match`` did."""

    def __setattr__(self, name, value):
        if name == "match" and isinstance(value, types.ModuleType):
            value = value.match
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
