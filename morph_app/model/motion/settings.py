"""Motion mode's blend settings: one validated value the options panel edits.

The solver settings (``lam``, ``landmark_mode``, ``neighborhood``, ``n_samples``) go
through :class:`~morph_app.core.options.SolveOptions`, whose bounds and messages are the
only ones; the rest are the options of :func:`morph_app.motion.align_motions` and
:func:`morph_app.motion.blend_motions` (method, feet, free ends, cyclic, foot locking).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from ...core.errors import InputError
from ...core.options import SolveOptions
from ...motion.alignment import MIN_OVERLAP
from ...motion.methods import BlendMethod

__all__ = ["MotionSettings"]


@dataclass(frozen=True)
class MotionSettings:
    """How to align and blend the two clips.

    Attributes
    ----------
    method : BlendMethod
    t : float
        Blend weight in [0, 1] (0 gives clip A).
    feet : (left, right) joint names or None
        The ankle joints where the rig's feet are not named like ``LeftFoot`` (``--feet``).
    free_ends : bool
        The alignment may start and end inside the other clip (partial overlap).
    min_overlap : float
        With ``free_ends``: the least overlap, a fraction of the shorter clip
        (``align_motions`` checks its range).
    cyclic : bool
        Both clips are loops: align them as closed curves.
    landmark_mode : {"hard", "soft"}
        Feature times forced (hard) or weighed with ``lam`` (soft).
    lam : float
    neighborhood : int
        Largest DP step.
    n_samples : int or None
        Solver grid; None: the larger frame count, at most 240.
    lock_feet : bool
        Pin planted feet of the blend (two-bone IK).
    """

    method: BlendMethod = BlendMethod.FEATURES
    t: float = 0.5
    feet: tuple[str, str] | None = None
    free_ends: bool = False
    min_overlap: float = MIN_OVERLAP
    cyclic: bool = False
    landmark_mode: str = "hard"
    lam: float = 10.0
    neighborhood: int = 7
    n_samples: int | None = None
    lock_feet: bool = False

    def __post_init__(self):
        put = object.__setattr__
        try:
            put(self, "method", BlendMethod(self.method))
        except ValueError:
            names = ", ".join(m.value for m in BlendMethod)
            raise InputError(f"unknown blend method {self.method!r}; choose one of "
                             f"{names}") from None
        t = float(self.t)
        if not 0.0 <= t <= 1.0:  # also rejects NaN
            raise InputError(f"the blend weight t must lie in [0, 1], got {t}")
        put(self, "t", t)
        put(self, "feet", _feet(self.feet))
        if self.free_ends and self.cyclic:
            raise InputError("free ends and cyclic alignment exclude each other")
        solver = {"lam": self.lam, "landmark_mode": self.landmark_mode,
                  "neighborhood": self.neighborhood}
        if self.n_samples is not None:
            solver["n_samples"] = self.n_samples
        opts = SolveOptions(**solver)  # the one place these bounds live
        put(self, "lam", opts.lam)
        put(self, "landmark_mode", str(opts.landmark_mode.value))
        put(self, "neighborhood", opts.neighborhood)
        put(self, "n_samples", None if self.n_samples is None else opts.n_samples)
        for name in ("free_ends", "cyclic", "lock_feet"):
            put(self, name, bool(getattr(self, name)))
        put(self, "min_overlap", float(self.min_overlap))

    def replace(self, **changes) -> MotionSettings:
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise InputError(f"unknown motion setting(s): {', '.join(sorted(unknown))}")
        return replace(self, **changes)

    def align_kwargs(self) -> dict:
        """Keyword arguments of ``align_motions`` besides the clips, method and features."""
        return {"lam": self.lam, "landmark_mode": self.landmark_mode,
                "n_samples": self.n_samples, "neighborhood": self.neighborhood,
                "feet": self.feet, "free_ends": self.free_ends,
                "min_overlap": self.min_overlap, "cyclic": self.cyclic}

    @property
    def alignment_key(self) -> tuple:
        """What an alignment depends on besides the feature times (not ``t``, not
        ``lock_feet``)."""
        return (self.method, *sorted(self.align_kwargs().items()))

    @property
    def feet_spec(self) -> str:
        """``"LEFT,RIGHT"`` as ``--feet`` takes it, or ``""``."""
        return "" if self.feet is None else ",".join(self.feet)


def _feet(value) -> tuple[str, str] | None:
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    from ...motion.rig import parse_feet_spec

    if isinstance(value, str):
        return parse_feet_spec(value)
    return parse_feet_spec(",".join(str(v) for v in value))
