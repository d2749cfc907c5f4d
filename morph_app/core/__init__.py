"""Pure numerics of landmark-guided elastic matching (no Qt, no files)."""

from .curve import Curve
from .energy import EnergyParts, evaluate_energy
from .errors import Cancelled, InputError
from .match import LandmarkMode, MatchResult, Method, match
from .srv import srv_inverse, srv_transform
from .warp import Warp

__all__ = ["Curve", "Warp", "InputError", "Cancelled", "match", "MatchResult", "Method",
           "LandmarkMode", "EnergyParts", "evaluate_energy", "srv_transform", "srv_inverse"]
