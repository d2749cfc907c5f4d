"""Pure numerics of landmark-guided elastic matching (no Qt, no files)."""

from .curve import Curve
from .energy import EnergyParts, evaluate_energy
from .errors import Cancelled, InputError, InternalError
from .match import MatchResult, match
from .options import LandmarkKind, LandmarkMode, Method, SolveOptions
from .srv import srv_inverse, srv_transform
from .warp import Warp

__all__ = ["Curve", "Warp", "InputError", "InternalError", "Cancelled", "match", "MatchResult",
           "Method", "LandmarkMode", "LandmarkKind", "SolveOptions", "EnergyParts",
           "evaluate_energy", "srv_transform", "srv_inverse"]
