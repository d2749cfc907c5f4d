"""morph_app: landmark-guided elastic morphing of curves and motions.

After Bauer, Eslitzbichler and Grasmair, *Landmark-Guided Elastic Shape Analysis of Human
Character Motions*. ``import morph_app as ma``; DESIGN §4 is the contract.
"""

from .core import (
    Cancelled,
    Curve,
    InputError,
    InternalError,
    MatchResult,
    SolveOptions,
    Warp,
    match,
)

__version__ = "0.1.0"

__all__ = ["Curve", "Warp", "InputError", "InternalError", "Cancelled", "match", "MatchResult",
           "SolveOptions", "io", "__version__"]


def __getattr__(name):
    # ``ma.io`` without importing file formats (svgelements, Pillow) for every core user
    if name == "io":
        import importlib

        return importlib.import_module(".io", __name__)
    raise AttributeError(f"module 'morph_app' has no attribute {name!r}")
