"""What the app asks a solver and what it shows: requests, outputs, the comparison cache.

A :class:`SolveRequest` is an immutable snapshot of the document, so a worker thread can
read it freely; :func:`compute_output` turns it into a :class:`SolveOutput` (the match,
its geodesic frames, the naive linear blend and the landmark-free comparison). The Qt
side only decides *when* to run it (:mod:`morph_app.gui.curves.scheduler`).
"""

from __future__ import annotations

import hashlib
import threading
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.curve import Curve
from ...core.errors import Cancelled, InputError, InternalError
from ...core.options import LandmarkMode, Method, SolveOptions
from .frame_overlays import crossing_report

if TYPE_CHECKING:
    from ...runtime.cancel import CancelToken

__all__ = [
    "SolveRequest",
    "SolveOutput",
    "ComparisonCache",
    "compute_output",
    "curve_digest",
    "solve_in_process",
    "default_solve",
    "describe_error",
    "linear_blend",
    "method_run",
    "preview_request",
    "PREVIEW_FRAMES",
    "request_options",
]


@dataclass(frozen=True)
class SolveRequest:
    """A snapshot of what to solve.

    Attributes
    ----------
    revision : int
        The document revision it was taken at.
    source, target : Curve
    landmarks : tuple of (s0, s1)
        Matched pairs only (an unmatched pair does not constrain the solve).
    settings : SolveOptions
        As the user set them (see :func:`request_options` for what ``match`` gets).
    n_frames : int
        Frames of the geodesic to compute.
    with_baseline : bool
        Also solve without landmarks (the comparison view).
    preview : bool
        A coarse solve while the user drags (see :func:`preview_request`).
    full_samples : int or None
        A preview's grid as the user set it (the solve after the release uses it).
    """

    revision: int
    source: Curve
    target: Curve
    landmarks: tuple[tuple[float, float], ...]
    settings: SolveOptions
    n_frames: int = 41
    with_baseline: bool = True
    preview: bool = False
    full_samples: int | None = None


def request_options(request: SolveRequest) -> SolveOptions:
    """The options ``match`` runs with: rotation and reversal are closed-curve settings."""
    opts = request.settings
    if not request.source.closed:
        opts = opts.replace(rotation=None, allow_reversal=False)
    return opts


def method_run(settings: SolveOptions, has_landmarks: bool) -> Method:
    """The method the solver actually runs.

    Hard landmarks are honoured by the DP's constrained grid (paper §3.2); the gradient
    refinement does not apply to them, so with matched pairs in hard mode every method is
    a DP solve (λ has no effect either).
    """
    if settings.landmark_mode is LandmarkMode.HARD and has_landmarks:
        return Method.DP
    return settings.method


PREVIEW_FRAMES = 11  # geodesic frames of a drag preview (the view interpolates between)


def preview_request(request: SolveRequest, samples: int,
                    frames: int = PREVIEW_FRAMES) -> SolveRequest:
    """``request`` on at most ``samples`` grid points and ``frames`` geodesic frames, without
    the comparison solve.

    While a landmark is dragged the results must keep up with the mouse: on 80 samples the
    match takes a few ms, and the frames and their crossing check (Python per frame) would
    cost more than the match; the request after the release uses the full grid and frames.
    """
    if request.settings.n_samples <= samples and request.n_frames <= frames:
        return request
    # "auto"'s polish costs a preview 10-40 ms for a difference the release solve shows
    method = Method.DP if request.settings.method is Method.AUTO else request.settings.method
    return replace(request, settings=request.settings.replace(
                       n_samples=min(samples, request.settings.n_samples), method=method),
                   n_frames=min(frames, request.n_frames), with_baseline=False, preview=True,
                   full_samples=request.settings.n_samples)


@dataclass
class SolveOutput:
    """What a solve hands back: the match result and everything the views draw.

    Attributes
    ----------
    request_id : int
    request : SolveRequest
    result : MatchResult
    frames : (n_frames, n, d) array
        The geodesic, frame 0 = source, last = target ∘ φ.
    frame_params : (n,) array
        Source reference parameters of the frames' points.
    linear_frames : (n_frames, n, d) array
        The naive point-to-point linear blend at the same parameters.
    baseline_frames : (n_frames, n, d) array or None
        The morph without landmarks (λ = 0), when requested and there are landmarks.
    baseline_result : MatchResult or None
    crossings : CrossingReport or None
        In-between frames that cross themselves while neither key does, found in the
        worker (None: not checked; the view checks then).
    """

    request_id: int
    request: SolveRequest
    result: Any
    frames: np.ndarray
    frame_params: np.ndarray
    linear_frames: np.ndarray
    baseline_frames: np.ndarray | None = None
    baseline_result: Any = None
    crossings: Any = None

    def partner_param(self, s0: float) -> float:
        """Target parameter (of the target as given) that the match pairs with ``s0``."""
        res = self.result
        v = float(res.warp(s0))
        if self.request.target.closed:
            v %= 1.0
            if res.reversed:
                v = (1.0 - v) % 1.0
        return min(max(v, 0.0), 1.0)


def default_solve(*args, **kwargs):
    """``morph_app.match``, looked up at call time (so tests may swap it)."""
    from ...core.match import match

    return match(*args, **kwargs)


def linear_blend(request: SolveRequest, params: np.ndarray, n_frames: int) -> np.ndarray:
    """The naive blend: point k of the source to the target point at the same parameter.

    Returns
    -------
    (n_frames, n, d) array
    """
    a = request.source.sample(params)
    b = request.target.sample(params)
    t = np.linspace(0.0, 1.0, n_frames)[:, None, None]
    return (1.0 - t) * a[None] + t * b[None]


@dataclass(frozen=True)
class _Comparison:
    result: Any
    frames: np.ndarray


class ComparisonCache:
    """The last landmark-free comparison solve, reused while only landmarks change.

    It does not depend on the landmarks, so while one is dragged it is solved once. Keyed
    by the curves' content (points, parameters, closedness), not their identity: in the
    solver process (:mod:`morph_app.model.solver_process`) every request arrives with
    fresh copies of the same curves. Thread-safe (the worker fills it).
    """

    def __init__(self):
        self._lock = threading.Lock()
        self._key: tuple | None = None
        self._value: _Comparison | None = None

    @staticmethod
    def _make_key(request, options, solve_fn, params) -> tuple:
        return (curve_digest(request.source), curve_digest(request.target), solve_fn,
                request.n_frames, options, params.tobytes())

    def get(self, request, options, solve_fn, params) -> _Comparison | None:
        key = self._make_key(request, options, solve_fn, params)
        with self._lock:
            if self._key == key:
                return self._value
        return None

    def put(self, request, options, solve_fn, params, value: _Comparison) -> None:
        key = self._make_key(request, options, solve_fn, params)
        with self._lock:
            self._key, self._value = key, value


def curve_digest(curve: Curve) -> bytes:
    """A digest of what defines ``curve``: equal for equal curves, whatever their identity."""
    h = hashlib.blake2b(digest_size=16)
    h.update(b"closed" if curve.closed else b"open")
    for a in (curve.points, curve.params):
        a = np.ascontiguousarray(a, dtype=float)
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.digest()


def compute_output(request_id: int, request: SolveRequest, solve_fn: Callable = default_solve,
                   callback: Callable | None = None,
                   cancel: threading.Event | CancelToken | None = None,
                   cache: ComparisonCache | None = None) -> SolveOutput:
    """Solve ``request`` and build everything the views draw (runs in the worker thread).

    ``solve_fn`` is called like :func:`morph_app.match` with ``options=``; ``cache``
    keeps the landmark-free comparison between calls (a fresh one when None).

    Raises
    ------
    Cancelled
        ``cancel`` was set.
    InputError
        The solver refused the request (e.g. crossing hard landmarks).
    """
    options = request_options(request)
    res = solve_fn(request.source, request.target, landmarks=list(request.landmarks),
                   callback=callback, cancel=cancel, options=options)
    frames = np.asarray(res.path(request.n_frames), dtype=float)
    params = np.asarray(res.frame_params, dtype=float)
    out = SolveOutput(request_id=request_id, request=request, result=res, frames=frames,
                      frame_params=params,
                      linear_frames=linear_blend(request, params, request.n_frames))
    # here, not in the UI thread: checking every frame is the costliest part of showing one
    out.crossings = crossing_report(frames, request.source.closed)
    if not (request.with_baseline and request.landmarks):
        return out
    if cancel is not None and cancel.is_set():
        raise Cancelled("the solve was cancelled")
    # the comparison without landmarks: a DP solve (fast) on the same grid
    base_opts = options.replace(lam=0.0, landmark_mode=LandmarkMode.SOFT, method=Method.DP)
    cache = cache if cache is not None else ComparisonCache()
    hit = cache.get(request, base_opts, solve_fn, params)
    if hit is None:
        base = solve_fn(request.source, request.target, landmarks=[], cancel=cancel,
                        options=base_opts)
        hit = _Comparison(base, _frames_at(base, params, request.n_frames))
        cache.put(request, base_opts, solve_fn, params, hit)
    out.baseline_result, out.baseline_frames = hit.result, hit.frames
    return out


_PROCESS_CACHE = ComparisonCache()  # the comparison cache of the process it runs in


def solve_in_process(request_id: int, request: SolveRequest, callback: Callable | None = None,
                     cancel=None) -> SolveOutput:
    """:func:`compute_output` with the default solver and this process's comparison cache:
    what the app's solver process runs (a module-level function, so it can be sent there)."""
    return compute_output(request_id, request, callback=callback, cancel=cancel,
                          cache=_PROCESS_CACHE)


def _frames_at(res, params: np.ndarray, n_frames: int) -> np.ndarray:
    """``res.path`` resampled at ``params`` if its grid differs (both are source params)."""
    frames = np.asarray(res.path(n_frames), dtype=float)
    own = np.asarray(res.frame_params, dtype=float)
    if own.shape == params.shape and np.allclose(own, params):
        return frames
    out = np.empty((n_frames, len(params), frames.shape[2]))
    for k in range(frames.shape[2]):
        for f in range(n_frames):
            out[f, :, k] = np.interp(params, own, frames[f, :, k])
    return out


def describe_error(exc: BaseException) -> str:
    """A message for the status bar or a dialog: the user's mistake in words, else the type."""
    if isinstance(exc, InputError):
        return str(exc)
    from ..solver_process import SolverStopped

    if isinstance(exc, SolverStopped):
        return str(exc)  # "the solver stopped (restarted; ...)": no bug to report
    if isinstance(exc, InternalError):
        return f"internal error (please report it): {exc}"
    if isinstance(exc, NotImplementedError):
        return f"not available yet: {exc}" if str(exc) else "not available yet"
    if isinstance(exc, ImportError):
        return f"this solver is not installed yet ({exc})"
    return f"the solver failed: {type(exc).__name__}: {exc}"
