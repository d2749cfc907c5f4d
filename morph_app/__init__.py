"""morph_app: landmark-guided elastic morphing of curves and motions.

After Bauer, Eslitzbichler and Grasmair, *Landmark-Guided Elastic Shape Analysis of Human
Character Motions*. ``import morph_app as ma``; see DESIGN §4 for the contract.
"""

from .core import Cancelled, Curve, InputError, Warp

__version__ = "0.1.0"

__all__ = ["Curve", "Warp", "InputError", "Cancelled", "__version__"]
