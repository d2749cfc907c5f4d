"""The one entry point: ``match(source, target, ...)`` (DESIGN §4)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .curve import Curve
from .dp import solve_dp
from .energy import EnergyParts, evaluate_energy
from .errors import Cancelled, InputError
from .geodesic import OpenGeodesic
from .landmarks import LandmarkTerm, as_landmark_array, crossing_pairs
from .options import MAX_LANDMARKS, LandmarkKind, LandmarkMode, Method, SolveOptions
from .rotation import optimal_rotation
from .sampling import SampledCurve, matching_grid, sample_for_matching
from .warp import Warp

__all__ = ["match", "MatchResult", "Method", "LandmarkMode", "MatchProblem"]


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


@dataclass
class MatchResult:
    """What ``match`` returns (DESIGN §4).

    Attributes
    ----------
    warp : Warp
        φ with ``target ∘ φ ≈ source``; landmark ``(s0, s1)`` asks ``φ(s0) ≈ s1``.
    energy, elastic_energy, landmark_energy : float
        The functional of DESIGN §2 at ``warp`` (``core/energy.py``) and its two parts.
    distance : float
        Open curves: ``sqrt(elastic_energy)``; closed: the length of the geodesic.
    seconds : float
        Wall time of the solve.
    rotation : (d, d) array
        ``O`` applied to the target's SRV (identity when rotation is not factored out).
    reversed : bool
        Whether the reversed target won (``allow_reversal``); ``warp`` then refers to it.
    frame_params : (n,) array
        Source reference parameters at which every frame of ``path`` is sampled.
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

    def path(self, n_frames: int = 20) -> np.ndarray:
        """``(n_frames, n, d)`` frames: frame 0 is the source, the last ``target ∘ φ``."""
        return self.geodesic.frames(n_frames)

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


def _as_curve(c, name) -> Curve:
    if isinstance(c, Curve):
        return c
    try:
        return Curve(c)
    except InputError as exc:
        raise InputError(f"{name}: {exc}") from None


def _problem(source, target, landmarks, options: SolveOptions, callback,
             cancel) -> MatchProblem:
    source = _as_curve(source, "source")
    target = _as_curve(target, "target")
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
    return MatchProblem(
        source=source, target=target, pairs=pairs, lam=options.lam,
        method=options.method, landmark_mode=mode, landmark_kind=options.landmark_kind,
        symmetric=options.symmetric, n_samples=options.n_samples,
        neighborhood=options.neighborhood,
        rotation=bool(source.closed if rotation is None else rotation),
        allow_reversal=options.allow_reversal, max_iter=options.max_iter, tol=options.tol,
        callback=callback, cancel=cancel, exact=options.exact)


def match(source, target, landmarks=None, lam: float = 0.0, method: str = "dp",
          landmark_mode: str = "soft", *, n_samples: int = 200, neighborhood: int = 7,
          rotation: bool | None = None, allow_reversal: bool = False,
          landmark_kind: str = "parameter", symmetric: bool = False, max_iter: int = 200,
          tol: float = 1e-6, exact: bool = False, callback=None, cancel=None,
          options: SolveOptions | None = None) -> MatchResult:
    """Elastically match ``target`` to ``source`` with landmark guidance.

    Minimises ``E(φ) = ∫ |q0 − √φ' O (q1 ∘ φ)|² + λ Σ dist(φ(s0), s1)²`` over warps φ
    (paper eq. 21; eq. 22 for closed curves) on the curves resampled to ``n_samples``
    points uniformly in their reference parameter and scaled to unit length.

    Parameters
    ----------
    source, target : Curve or (N, d) array_like
        Both open or both closed, same dimension.
    landmarks : (L, 2) array_like, optional
        Pairs ``(s0, s1)`` of reference parameters in [0, 1]: φ(s0) should be s1.
    lam : float
        Landmark weight λ ≥ 0 (meaningful for any input size: curves are unit length).
    method : {"dp", "gradient", "dp+gradient"}
    landmark_mode : {"soft", "hard"}
        Hard landmarks are honoured exactly (DP grid nodes, Remark 17 with bound 0).
    n_samples : int
        Grid size on each curve.
    neighborhood : int
        Largest DP step; slopes are the coprime pairs up to it (paper Fig. 1).
    rotation : bool, optional
        Factor out rotation (default: on for closed curves, off for open ones).
    allow_reversal : bool
        Also try the target traversed backwards and keep the better.
    landmark_kind : {"parameter", "point"}
        Parameter distance (Remark 9) or point distance on the target (Remark 17).
    symmetric : bool
        Add the symmetric feature term of §2.4.
    max_iter, tol : int, float
        Gradient descent: iteration limit and relative-decrease stopping tolerance.
    exact : bool
        Force the full DP grid (no coarse-to-fine band).
    callback : callable, optional
        ``callback(step, energy)`` after each accepted step (DP: once, at the end).
    cancel : object with ``is_set()``, optional
        Once set, the solve raises :class:`Cancelled` within one iteration.
    options : SolveOptions, optional
        All the settings above at once; when given, the keyword settings are ignored.
        Bounds and messages of every setting are those of :class:`SolveOptions`.

    Returns
    -------
    MatchResult

    Examples
    --------
    >>> import numpy as np, morph_app as ma
    >>> t = np.linspace(0, 1, 100)
    >>> a = ma.Curve(np.c_[t, np.sin(2 * np.pi * t)])
    >>> b = ma.Curve(np.c_[t, np.sin(2 * np.pi * t**2)])
    >>> res = ma.match(a, b, n_samples=100)
    >>> bool(abs(res.warp(0.5) - np.sqrt(0.5)) < 0.02)
    True
    """
    started = time.perf_counter()
    if options is None:
        options = SolveOptions(
            method=method, lam=lam, landmark_mode=landmark_mode, landmark_kind=landmark_kind,
            symmetric=symmetric, n_samples=n_samples, neighborhood=neighborhood,
            rotation=rotation, allow_reversal=allow_reversal, max_iter=max_iter, tol=tol,
            exact=exact)
    elif not isinstance(options, SolveOptions):
        raise InputError(f"options must be a SolveOptions, got {type(options).__name__}")
    problem = _problem(source, target, landmarks, options, callback, cancel)
    problem.check_cancel()
    if problem.closed:
        from .closed import match_closed  # the closed-curve driver (seed, rotation, geodesic)

        result = match_closed(problem)
    else:
        result = _match_open_best(problem)
    result.seconds = time.perf_counter() - started
    return result


# -- open curves -----------------------------------------------------------------------------
def _match_open_best(problem: MatchProblem) -> MatchResult:
    result = _match_open(problem, reversed_target=False)
    if problem.allow_reversal:
        backwards = np.column_stack([problem.pairs[:, 0], 1.0 - problem.pairs[:, 1]])
        # hard pairs reversed run against the source's order: then only forwards can hold
        if not (problem.hard and crossing_pairs(backwards)):
            other = _match_open(problem, reversed_target=True)
            if other.energy < result.energy:
                result = other
    if result.iterations == 0:
        problem.report(0, result.energy)  # DP reports once, at the end
    return result


def _grids(problem: MatchProblem, s1: np.ndarray):
    hard0 = problem.pairs[:, 0] if problem.hard else ()
    hard1 = s1 if problem.hard else ()
    return (matching_grid(problem.n_samples, False, hard0),
            matching_grid(problem.n_samples, False, hard1))


@dataclass
class _WarpSolve:
    warp: Warp
    iterations: int = 0
    history: list = field(default_factory=list)


def _solve_warp(problem: MatchProblem, src: SampledCurve, tgt: SampledCurve,
                rot: np.ndarray, term: LandmarkTerm | None, hard_pairs) -> _WarpSolve:
    """One DP solve (and gradient refinement, where asked) for a fixed rotation.

    Hard landmarks are constraints only the DP can hold exactly, so with them every method
    is the DP (gradient descent would move the warp off the landmark nodes).
    """
    q1 = tgt.q @ rot.T
    if problem.method is Method.GRADIENT and not problem.hard:
        warp = Warp.identity()
    else:
        dp = solve_dp(src.params, tgt.params, src.q, q1, neighborhood=problem.neighborhood,
                      landmarks=term, hard_pairs=hard_pairs, p0=src.points, p1=tgt.points)
        warp = Warp(dp.t, dp.u)
    if problem.method is not Method.DP and not problem.hard:
        from .gradient import gradient_descent

        out = gradient_descent(src, tgt, warp, rotation=rot, landmarks=term,
                               max_iter=problem.max_iter, tol=problem.tol,
                               callback=problem.callback, cancel=problem.cancel)
        return _WarpSolve(out.warp, out.iterations, list(out.history))
    return _WarpSolve(warp)


def _match_open(problem: MatchProblem, reversed_target: bool) -> MatchResult:
    target = problem.target.reversed() if reversed_target else problem.target
    pairs = problem.pairs
    s1 = 1.0 - pairs[:, 1] if reversed_target else pairs[:, 1]
    t_grid, u_grid = _grids(problem, s1)
    src = sample_for_matching(problem.source, t_grid)
    tgt = sample_for_matching(target, u_grid)
    term = problem.term(s1)
    hard_pairs = np.column_stack([pairs[:, 0], s1]) if problem.hard else None
    d = src.q.shape[1]
    rot = np.eye(d)
    if problem.rotation and d > 1:
        # start from the best rotation for the unwarped curves: from the identity, a large
        # rotation gives a poor first warp whose Procrustes step never recovers
        rot = optimal_rotation(src, tgt, Warp.identity())
    solve = _solve_warp(problem, src, tgt, rot, term, hard_pairs)
    parts = evaluate_energy(src, tgt, solve.warp, rotation=rot, landmarks=term)
    iterations, history = solve.iterations, solve.history
    if problem.rotation and d > 1:
        # alternate Procrustes and warp until the energy settles
        for _ in range(8):
            problem.check_cancel()
            new_rot = optimal_rotation(src, tgt, solve.warp)
            new_solve = _solve_warp(problem, src, tgt, new_rot, term, hard_pairs)
            new_parts = evaluate_energy(src, tgt, new_solve.warp, rotation=new_rot,
                                        landmarks=term)
            if new_parts.total >= parts.total - 1e-12:
                break
            improved = parts.total - new_parts.total
            rot, solve, parts = new_rot, new_solve, new_parts
            iterations += solve.iterations
            history.extend(solve.history)
            if improved < 1e-9 * max(parts.total, 1e-12):
                break
    result = _open_result(problem, target, reversed_target, solve.warp, rot, parts, t_grid)
    result.iterations, result.history = iterations, history
    return result


def _open_result(problem: MatchProblem, target: Curve, reversed_target: bool, warp: Warp,
                 rot: np.ndarray, parts: EnergyParts, t_grid: np.ndarray) -> MatchResult:
    geo = OpenGeodesic(problem.source, target, warp, rot, t_grid)
    return MatchResult(
        source=problem.source, target=problem.target, warp=warp, energy=parts.total,
        elastic_energy=parts.elastic, landmark_energy=parts.landmark,
        distance=float(np.sqrt(max(parts.elastic, 0.0))), seconds=0.0, rotation=rot,
        reversed=reversed_target, method=problem.method.value, closed=False,
        landmarks=problem.pairs.copy(), frame_params=t_grid, geodesic=geo)
