"""The validated matching problem and the result type, shared by both drivers.

``match.py`` builds a :class:`MatchProblem` (``build_problem``) and hands it to the
open-curve driver (``open_match.py``) or the closed-curve driver (``closed/match.py``); both return
a :class:`MatchResult`. Neither driver imports ``match.py``, so the core has no import loop.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .curve import Curve
from .display import result_html, strobe_png
from .errors import Cancelled, InputError
from .landmarks import LandmarkTerm, as_landmark_array, crossing_pairs
from .options import MAX_LANDMARKS, LandmarkKind, LandmarkMode, Method, SolveOptions
from .phase import phase_distance
from .warp import Warp

__all__ = ["MatchProblem", "MatchResult", "SeedCosts", "build_problem", "as_curve",
           "check_times"]


@dataclass(frozen=True)
class MatchProblem:
    """A validated matching problem, shared by the open- and closed-curve drivers."""

    source: Curve
    target: Curve
    pairs: np.ndarray             # (L, 2) landmark pairs in the curves' reference parameters
    lam: float
    method: Method
    landmark_mode: LandmarkMode
    landmark_kind: LandmarkKind
    symmetric: bool
    n_samples: int
    neighborhood: int
    rotation: bool
    allow_reversal: bool
    max_iter: int
    tol: float
    callback: Any = None
    cancel: Any = None
    exact: bool = False

    @property
    def closed(self) -> bool:
        return self.source.closed

    @property
    def hard(self) -> bool:
        return self.landmark_mode is LandmarkMode.HARD and len(self.pairs) > 0

    def check_cancel(self) -> None:
        if self.cancel is not None and self.cancel.is_set():
            raise Cancelled("the solve was cancelled")

    def report(self, step: int, energy: float) -> None:
        if self.callback is not None:
            self.callback(step, float(energy))

    def term(self, s1=None) -> LandmarkTerm | None:
        """The soft feature term (None when it contributes nothing)."""
        if len(self.pairs) == 0 or (self.lam == 0.0 and not self.hard):
            return None
        return LandmarkTerm(s0=self.pairs[:, 0].copy(),
                            s1=self.pairs[:, 1].copy() if s1 is None else np.asarray(s1),
                            lam=self.lam, kind=self.landmark_kind, symmetric=self.symmetric,
                            circular=self.closed)


def check_times(times) -> np.ndarray:
    """Geodesic parameters as a ``(K,)`` float array in [0, 1] (K >= 1), or an InputError."""
    try:
        taus = np.asarray(times, dtype=float)
    except (TypeError, ValueError):
        raise InputError("path times must be numbers in [0, 1]") from None
    if taus.ndim != 1 or taus.size == 0:
        raise InputError(f"path times must be a non-empty 1-D sequence, got shape {taus.shape}")
    if not np.all(np.isfinite(taus)) or np.any((taus < 0.0) | (taus > 1.0)):
        raise InputError("path times must be finite numbers in [0, 1]")
    return taus


@dataclass(frozen=True, eq=False)  # array fields: compare them, not the objects
class SeedCosts:
    """Why a closed match starts where it does: the seed search's own screen.

    A seed is the target point the source's start goes to, ``φ(0)``, in the target's
    reference parameters (of the reversed target when ``reversed``).

    Attributes
    ----------
    seeds : (k,) array
        The screened seeds, increasing, in [0, 1).
    costs : (k,) array
        The functional of the best match from each seed on the screening grid
        (``samples`` points; ``inf`` where hard landmarks rule a seed out).
    samples : int
        Points of the screening grid (the full grid for ``exact=True`` or small problems).
    rigid : (n,) array
        The unwarped cost at every seed of the full grid, ``rigid_seeds``: rotation
        only, no warp (the FFT score the search also starts from).
    rigid_seeds : (n,) array
        ``arange(n) / n``.
    refined : (r,) array
        Seeds the search refined on finer grids (the basins that survived the screen).
    chosen : float
        ``φ(0)`` of the result, in [0, 1).
    reversed : bool
        The seeds are on the reversed target (the reversed orientation won).
    """

    seeds: np.ndarray
    costs: np.ndarray
    samples: int
    rigid: np.ndarray
    rigid_seeds: np.ndarray
    refined: np.ndarray
    chosen: float
    reversed: bool = False

    def forced_pair(self, seed: float) -> tuple[float, float]:
        """The landmark pair ``(0, s1)`` that asks a match to start at ``seed``, ``s1`` in
        the (unreversed) target's parameters."""
        seed = float(np.mod(seed, 1.0))
        return 0.0, float(np.mod(1.0 - seed, 1.0)) if self.reversed else seed


@dataclass
class MatchResult:
    """What ``match`` returns (docs/design.md §4).

    Attributes
    ----------
    warp : Warp
        φ with ``target ∘ φ ≈ source``; landmark ``(s0, s1)`` asks ``φ(s0) ≈ s1``.
    energy, elastic_energy, landmark_energy : float
        The functional of docs/design.md §2 at ``warp`` (``core/energy.py``) and its two parts.
    distance : float
        Open curves: ``sqrt(elastic_energy)``; closed: the great-circle angle
        ``2·arcsin(sqrt(elastic_energy) / 2)`` (docs/design.md §2).
    seconds : float
        Wall time of the solve.
    rotation : (d, d) array
        ``O`` applied to the target's SRV (identity when rotation is not factored out).
    reversed : bool
        Whether the reversed target won (``allow_reversal``); ``warp`` then refers to it.
    frame_params : (n,) array
        Source reference parameters at which every frame of ``path`` is sampled.
    method : str
        The method that ran: ``"dp"`` whenever hard landmarks were given, whatever was
        asked (descent would leave the grid's forced nodes).
    seed_costs : SeedCosts or None
        Closed curves: the seed search's screen (cost per start point, the seeds it refined,
        the one chosen); None for open curves and where no search ran (gradient descent
        from the identity, a hard pair at the source's start).
    """

    source: Curve
    target: Curve
    warp: Warp
    energy: float
    elastic_energy: float
    landmark_energy: float
    distance: float
    seconds: float
    rotation: np.ndarray
    reversed: bool
    method: str
    closed: bool
    landmarks: np.ndarray
    frame_params: np.ndarray
    geodesic: Any = field(repr=False)
    iterations: int = 0
    history: list = field(default_factory=list, repr=False)
    seed_costs: SeedCosts | None = field(default=None, repr=False)

    def path(self, n_frames: int = 20) -> np.ndarray:
        """``(n_frames, n, d)`` frames: frame 0 is the source, the last ``target ∘ φ``."""
        return self.geodesic.frames(n_frames)

    def path_at(self, times) -> np.ndarray:
        """Frames at geodesic parameters ``times`` (eased playback, export).

        Parameters
        ----------
        times : (K,) array_like
            Path parameters in [0, 1]: 0 is the source, 1 is ``target ∘ φ``; any order,
            repeats allowed.

        Returns
        -------
        (K, n, d) array
            ``path(n)`` equals ``path_at(np.linspace(0, 1, n))``.
        """
        return self.geodesic.frames_at(check_times(times))

    def as_dict(self) -> dict:
        """JSON-ready summary (the CLI's ``--json``)."""
        return {
            "energy": self.energy, "elastic_energy": self.elastic_energy,
            "landmark_energy": self.landmark_energy, "distance": self.distance,
            "seconds": self.seconds, "method": self.method, "closed": self.closed,
            "rotation": np.asarray(self.rotation).tolist(), "reversed": self.reversed,
            "iterations": self.iterations,
            "warp": {"t": self.warp.t.tolist(), "values": self.warp.values.tolist()},
            "landmarks": np.asarray(self.landmarks).tolist(),
        }

    @property
    def amplitude_distance(self) -> float:
        """The shape part of the difference: ``distance``, what is left after alignment."""
        return self.distance

    @property
    def phase_distance(self) -> float:
        """The timing part: the warp's Fisher–Rao distance from the identity (radians,
        ``arccos ∫ √φ′``; ``core/phase.py``)."""
        return phase_distance(self.warp)

    def _repr_html_(self) -> str:  # Jupyter: summary and strobe (core/display.py)
        return result_html(self)

    def _repr_png_(self) -> bytes:
        return strobe_png(self)


def as_curve(c, name: str) -> Curve:
    """``c`` as a :class:`Curve`; a bad array is an InputError naming ``name``."""
    if isinstance(c, Curve):
        return c
    try:
        return Curve(c)
    except InputError as exc:
        raise InputError(f"{name}: {exc}") from None


def build_problem(source, target, landmarks, options: SolveOptions, callback=None,
                  cancel=None) -> MatchProblem:
    """Check the curves, landmarks and hooks against ``options``; the validated problem."""
    source = as_curve(source, "source")
    target = as_curve(target, "target")
    if source.dim != target.dim:
        raise InputError(f"the source is {source.dim}-D and the target {target.dim}-D")
    if source.closed != target.closed:
        raise InputError("one curve is closed and the other open; match like with like")
    if cancel is not None and not hasattr(cancel, "is_set"):
        raise InputError("cancel must have an is_set() method (e.g. threading.Event)")
    if callback is not None and not callable(callback):
        raise InputError("callback must be callable as f(step, energy)")
    pairs = as_landmark_array(landmarks)
    if len(pairs) > MAX_LANDMARKS:
        raise InputError(f"at most {MAX_LANDMARKS} landmark pairs, got {len(pairs)}")
    mode = options.landmark_mode
    if mode is LandmarkMode.HARD and len(pairs):
        crossed = crossing_pairs(pairs, closed=source.closed)
        if crossed:
            names = ", ".join(f"{i + 1} and {j + 1}" for i, j in crossed)
            raise InputError(f"hard landmarks cannot cross: pairs {names} are out of order")
    rotation = options.rotation
    # hard pairs are nodes of the DP grid (paper §3.2); descent would leave them: every
    # method is then a DP solve, and the result says so
    method = Method.DP if mode is LandmarkMode.HARD and len(pairs) else options.method
    if method is Method.AUTO and source.closed:
        method = Method.DP  # "auto" polishes open warps only (options.Method)
    return MatchProblem(
        source=source, target=target, pairs=pairs, lam=options.lam,
        method=method, landmark_mode=mode, landmark_kind=options.landmark_kind,
        symmetric=options.symmetric, n_samples=options.n_samples,
        neighborhood=options.neighborhood,
        rotation=bool(source.closed if rotation is None else rotation),
        allow_reversal=options.allow_reversal, max_iter=options.max_iter, tol=options.tol,
        callback=callback, cancel=cancel, exact=options.exact)


def identity_warp(closed: bool = False) -> Warp:
    """φ(t) = t (a circle map with seed 0 when ``closed``)."""
    return Warp(np.array([0.0, 1.0]), np.array([0.0, 1.0]), closed=closed)
