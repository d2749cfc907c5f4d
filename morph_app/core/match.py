"""The one entry point: ``match(source, target, ...)`` (docs/design.md §4).

``match`` validates its settings (:class:`~morph_app.core.options.SolveOptions`) and the
inputs (:func:`~morph_app.core.problem.build_problem`), then hands the problem to the
open-curve driver (``open_match.py``) or the closed-curve one (``closed/match.py``).
"""

from __future__ import annotations

import importlib
import time

from .errors import InputError
from .open_match import match_open
from .options import LandmarkKind, LandmarkMode, Method, SolveOptions, choose
from .problem import MatchProblem, MatchResult, build_problem

__all__ = ["match", "MatchResult", "Method", "LandmarkMode", "MatchProblem"]


def match(source, target, landmarks=None, lam: float = 0.0, method: str = "auto",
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
    method : {"auto", "dp", "gradient", "dp+gradient"}
        ``"auto"`` (default): the DP, then for open curves a short gradient polish of its
        warp on a coarse node grid, kept where it is lower (``polish.py``), so never worse
        than ``"dp"``; for closed curves the DP. ``"dp"``: the plain DP.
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
        Force the full DP grid (no coarse-to-fine band); for closed curves also the
        exhaustive seed search (every seed of the grid at full resolution) instead of the
        screened one of ``closed/search.py``.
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
            # named choices checked as SolveOptions checks them, in its order
            method=choose(Method, method, "method"), lam=lam,
            landmark_mode=choose(LandmarkMode, landmark_mode, "landmark_mode"),
            landmark_kind=choose(LandmarkKind, landmark_kind, "landmark_kind"),
            symmetric=symmetric, n_samples=n_samples, neighborhood=neighborhood,
            rotation=rotation, allow_reversal=allow_reversal, max_iter=max_iter, tol=tol,
            exact=exact)
    elif not isinstance(options, SolveOptions):
        raise InputError(f"options must be a SolveOptions, got {type(options).__name__}")
    problem = build_problem(source, target, landmarks, options, callback, cancel)
    problem.check_cancel()
    result = _closed_driver()(problem) if problem.closed else match_open(problem)
    result.seconds = time.perf_counter() - started
    return result


def _closed_driver():
    """``closed.match_closed``, imported on the first closed match: an open match never loads
    the closed-curve search, its kernels or ``scipy.special`` (issue 27, a cheap first call;
    ``tests/test_imports.py`` holds it)."""
    return importlib.import_module(".closed.match", __package__).match_closed
