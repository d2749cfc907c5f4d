"""Pure numerics of landmark-guided elastic matching (no Qt, no files).

The public names load on first use (PEP 562), so ``import morph_app.core.errors`` or
``morph_app.core.options`` (the CLI's argument checks) never imports numba or scipy.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import types

# public name -> submodule that defines it
_EXPORTS = {
    "Curve": "curve",
    "Warp": "warp",
    "InputError": "errors",
    "InternalError": "errors",
    "Cancelled": "errors",
    "match": "match",
    "MatchResult": "problem",
    "Method": "options",
    "LandmarkMode": "options",
    "LandmarkKind": "options",
    "SolveOptions": "options",
    "EnergyParts": "energy",
    "evaluate_energy": "energy",
    "srv_transform": "srv",
    "srv_inverse": "srv",
}

__all__ = list(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        # a submodule (``morph_app.core.landmarks``) reached as an attribute
        if name.startswith("_") or importlib.util.find_spec(f"{__name__}.{name}") is None:
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
        return importlib.import_module(f".{name}", __name__)
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


class _Package(types.ModuleType):
    """``morph_app.core.match`` is both a submodule and the function it defines. Importing
    the submodule makes the import system set the package attribute to the module; keep
    the function there instead, as an eager ``from .match import match`` did."""

    def __setattr__(self, name, value):
        if name == "match" and isinstance(value, types.ModuleType):
            value = value.match
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
