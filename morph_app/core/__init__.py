"""Pure numerics of landmark-guided elastic matching (no Qt, no files)."""

from .curve import Curve
from .errors import Cancelled, InputError
from .warp import Warp

__all__ = ["Curve", "Warp", "InputError", "Cancelled"]
