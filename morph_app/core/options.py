"""The solver settings, validated in one place (``SolveOptions``).

Every front end — ``match``, the app's model, project files and the CLI — builds a
``SolveOptions``; its bounds and messages are defined here once, so a setting that the
library refuses is refused everywhere with the same words (docs/design.md, "Options").
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from enum import StrEnum
from typing import TypeVar

import numpy as np

from .errors import InputError

__all__ = ["SolveOptions", "Method", "LandmarkMode", "LandmarkKind", "BOUNDS",
           "MAX_LANDMARKS", "check_nonnegative", "check_int", "check_flag", "choose",
           "resolve_options"]


class Method(StrEnum):
    """The solver: ``"auto"`` (the default) is the DP and, for open curves, a short
    gradient polish of its warp kept where it is lower (``polish.py``; closed curves: the
    DP); ``"dp"`` the plain DP."""

    AUTO = "auto"
    DP = "dp"
    GRADIENT = "gradient"
    DP_GRADIENT = "dp+gradient"


class LandmarkMode(StrEnum):
    SOFT = "soft"
    HARD = "hard"


class LandmarkKind(StrEnum):
    PARAMETER = "parameter"   # |φ(s0) − s1|², Remark 9
    POINT = "point"           # |c1(φ(s0)) − c1(s1)|², Remark 17


# Integer settings: (lowest, highest). The upper bounds keep one solve within minutes on a
# laptop (the DP is O(n_samples² · neighbourhood²)); they are documented in docs/design.md.
BOUNDS: dict[str, tuple[int, int]] = {
    "n_samples": (4, 10000),
    "neighborhood": (1, 30),
    "max_iter": (0, 100000),
}
# More landmark pairs than this are refused before any work (each pair adds a term to every
# DP edge; no real drawing has this many corresponding points).
MAX_LANDMARKS = 1000


def check_nonnegative(name: str, value) -> float:
    """A finite number >= 0 (λ, a tolerance); anything else said in words."""
    if isinstance(value, bool | np.bool_ | str | bytes):
        raise InputError(f"{name} must be a number, got {value!r}")
    try:
        value = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(value) or value < 0:
        raise InputError(f"{name} must be a finite number >= 0, got {value}")
    return value


def check_int(name: str, value, lo: int | None = None, hi: int | None = None) -> int:
    """A whole number in [lo, hi] (default: the bounds in ``BOUNDS`` for ``name``)."""
    if lo is None or hi is None:
        lo, hi = BOUNDS[name]
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.number):
        raise InputError(f"{name} must be a whole number, got {value!r}")
    try:
        as_float = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{name} must be a whole number, got {value!r}") from None
    if not math.isfinite(as_float) or as_float != int(as_float):
        raise InputError(f"{name} must be a whole number, got {value!r}")
    value = int(as_float)
    if not lo <= value <= hi:
        raise InputError(f"{name} must be between {lo} and {hi}, got {value}")
    return value


def check_flag(name: str, value) -> bool:
    """True or False (numpy booleans too); anything else is a mistake, said in words."""
    if isinstance(value, bool | np.bool_):
        return bool(value)
    raise InputError(f"{name} must be True or False, got {value!r}")


_Choice = TypeVar("_Choice", bound=StrEnum)


def choose(kind: type[_Choice], value, what: str) -> _Choice:
    """``kind(value)``, or an InputError listing the choices."""
    try:
        return kind(value)
    except ValueError:
        allowed = ", ".join(repr(m.value) for m in kind)
        raise InputError(f"unknown {what} {value!r}; choose one of {allowed}") from None


@dataclass(frozen=True)
class SolveOptions:
    """Validated solver settings (everything of ``match`` but the curves and landmarks).

    Construct with keywords; every field is checked in ``__post_init__`` and stored in its
    canonical type (enums for the choices, ``int``/``float``/``bool`` for the rest), so two
    equal settings compare equal whatever types they came in.

    Attributes
    ----------
    method : {"auto", "dp", "gradient", "dp+gradient"}
        ``"auto"``: the DP, then for open curves a gradient polish kept where it is lower.
    lam : float
        Landmark weight λ >= 0.
    landmark_mode : {"soft", "hard"}
    landmark_kind : {"parameter", "point"}
    symmetric : bool
        Add the symmetric feature term (paper §2.4).
    n_samples : int
        Grid size per curve, ``BOUNDS["n_samples"]``.
    neighborhood : int
        Largest DP step, ``BOUNDS["neighborhood"]``.
    rotation : bool or None
        Factor out rotation; None: on for closed curves, off for open ones.
    allow_reversal : bool
    max_iter : int
        Gradient descent iteration limit, ``BOUNDS["max_iter"]``.
    tol : float
        Gradient descent relative-decrease tolerance >= 0.
    exact : bool
        Force the full DP grid (no coarse-to-fine band).
    """

    method: Method = Method.AUTO
    lam: float = 0.0
    landmark_mode: LandmarkMode = LandmarkMode.SOFT
    landmark_kind: LandmarkKind = LandmarkKind.PARAMETER
    symmetric: bool = False
    n_samples: int = 200
    neighborhood: int = 7
    rotation: bool | None = None
    allow_reversal: bool = False
    max_iter: int = 200
    tol: float = 1e-6
    exact: bool = False

    def __post_init__(self):
        put = object.__setattr__  # frozen: canonicalise in place once
        put(self, "method", choose(Method, self.method, "method"))
        put(self, "landmark_mode", choose(LandmarkMode, self.landmark_mode, "landmark_mode"))
        put(self, "landmark_kind", choose(LandmarkKind, self.landmark_kind, "landmark_kind"))
        put(self, "lam", check_nonnegative("lam", self.lam))
        put(self, "tol", check_nonnegative("tol", self.tol))
        for name in BOUNDS:
            put(self, name, check_int(name, getattr(self, name)))
        for name in ("symmetric", "allow_reversal", "exact"):
            put(self, name, check_flag(name, getattr(self, name)))
        if self.rotation is not None:
            put(self, "rotation", check_flag("rotation", self.rotation))

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    @classmethod
    def from_mapping(cls, values: dict, *, strict: bool = True) -> SolveOptions:
        """Options from a mapping (a project file's settings, CLI arguments).

        With ``strict`` an unknown key is an InputError naming it; otherwise it is ignored.
        """
        known = set(cls.names())
        unknown = sorted(set(values) - known)
        if strict and unknown:
            raise InputError(f"unknown solver setting(s): {', '.join(unknown)}")
        return cls(**{k: v for k, v in values.items() if k in known})

    def replace(self, **changes) -> SolveOptions:
        """A copy with ``changes`` applied (and validated)."""
        return replace(self, **changes)

    def as_dict(self) -> dict:
        """JSON scalars (enums as their strings)."""
        out = asdict(self)
        for k, v in out.items():
            if isinstance(v, StrEnum):
                out[k] = v.value
        return out


def resolve_options(options: SolveOptions | None, settings: dict) -> SolveOptions:
    """``options`` as given, or ``SolveOptions`` from solver keyword ``settings``; not both.

    For functions taking ``options=SolveOptions(...)`` or ``**settings``: a wrong type, both
    at once or an unknown keyword is an InputError.
    """
    if options is None:
        return SolveOptions.from_mapping(settings)
    if not isinstance(options, SolveOptions):
        raise InputError(f"options must be a SolveOptions, got {type(options).__name__}")
    if settings:
        raise InputError("give either options=SolveOptions(...) or solver keywords, not both")
    return options
