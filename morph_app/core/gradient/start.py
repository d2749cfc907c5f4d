"""Gradient descent without a DP start: several smooth starts, coarse to fine.

From the identity, descent on the full curves stops in the first basin it meets: on
distinct shapes the functional has local minima a third above the DP's optimum. The
strategy here is global in two ways:

* **coarse to fine** over the sampling of the curves: descent first on the polylines
  resampled to a few segments (``COARSEST``, where only the large features exist), each
  level's warp the start of the next finer one (twice the segments), up to
  ``FINEST_COARSE`` segments, then the problem itself (from that warp interpolated on the
  problem's grid);
* **several starts** on the coarsest level: the identity (or the given start) and smooth
  increasing warps bending towards either end (``START_BENDS``); every start is descended
  there and the ``KEEP`` best by the *full* functional go on to the finer levels. One such
  schedule starts at each sampling of ``COARSEST``; the best warp of their last coarse
  levels (again by the full functional) starts the descent on the problem itself.

A coarse descent only provides the next level's start, so it stops early (``COARSE_ITER``
steps, relative decrease ``COARSE_TOL``); the levels above ``FINEST_COARSE`` and the full
iteration budget on every level took most of the time and found nothing the final descent
does not (benchmarks/bench_gradient.py, worst ratio to the DP's energy).

The result is a local minimum of the real functional, never worse than the start itself.
"""

from __future__ import annotations

import numpy as np

from ..errors import Cancelled
from ..landmarks import LandmarkTerm
from ..sampling import SampledCurve, normalized_samples
from ..warp import Warp
from .descent import GradientResult, NodeGridDescent, gradient_descent

__all__ = ["descend_from_identity", "coarse_levels", "start_warps", "resampled", "on_grid"]

#: coarsest samplings (segments per curve): one schedule starts at each (which coarse
#: sampling sees the large features best depends on the shapes)
COARSEST = (8, 16)
#: each level has this many times the segments of the one before
LEVEL_FACTOR = 2
#: starts kept after the coarsest level
KEEP = 2
#: the smooth starts besides the given one: ("power", a) is t**a; ("sine", k, amp) adds
#: amp * sin(k π t) (increasing: k π amp < 1)
START_BENDS: tuple[tuple, ...] = (("power", 0.5), ("power", 2.0), ("sine", 1, 0.12),
                                  ("sine", 1, -0.12), ("sine", 2, 0.08), ("sine", 2, -0.08))
#: nodes of a start warp
_START_NODES = 65
#: finest coarse level (segments): finer ones cost more than they find, the descent on the
#: problem itself does the rest
FINEST_COARSE = 64
#: step limit and relative stopping tolerance of a coarse descent (only a start for the next
#: level: it need not converge)
COARSE_ITER = 15
COARSE_TOL = 1e-3


def coarse_levels(n_segments: int, coarsest: int = COARSEST[-1]) -> list[int]:
    """Segment counts of the coarse levels below ``n_segments``, coarsest first."""
    out = []
    k = coarsest
    while k * LEVEL_FACTOR <= n_segments and k <= FINEST_COARSE:
        out.append(k)
        k *= LEVEL_FACTOR
    return out


def resampled(curve: SampledCurve, n_segments: int) -> SampledCurve:
    """``curve``'s polyline sampled at ``n_segments`` even parameters (unit length again)."""
    grid = np.linspace(0.0, 1.0, n_segments + 1)
    return normalized_samples(curve.position(grid), grid, curve.closed)


def on_grid(warp: Warp, grid: np.ndarray) -> Warp:
    """``warp`` interpolated at the nodes ``grid`` (shape ``(K + 1,)``, from 0 to 1)."""
    return Warp(grid, warp(grid), closed=warp.closed)


def start_warps(base: Warp) -> list[Warp]:
    """``base`` and ``base`` composed after each bend of ``START_BENDS`` (same seed)."""
    t = np.linspace(0.0, 1.0, _START_NODES)
    out = [base]
    for bend in START_BENDS:
        if bend[0] == "power":
            g = t ** bend[1]
        else:
            _, k, amp = bend
            g = t + amp * np.sin(k * np.pi * t)
        # φ = base ∘ g keeps φ(0), φ(1) and (for circle maps) φ(1) = φ(0) + 1
        out.append(Warp(t, base(g), closed=base.closed))
    return out


def descend_from_identity(source: SampledCurve, target: SampledCurve, *,
                          init: Warp | None = None, rotation=None,
                          landmarks: LandmarkTerm | None = None, max_iter: int = 200,
                          tol: float = 1e-6, callback=None, cancel=None,
                          free_seed: bool | None = None) -> GradientResult:
    """Gradient descent from ``init`` (default: the identity) with several starts, coarse
    to fine (module notes).

    Parameters
    ----------
    source, target : SampledCurve
        The problem's unit-length curves.
    init : Warp, optional
        The main start (a circle map with a seed for closed curves).
    rotation, landmarks, max_iter, tol, cancel, free_seed
        As for :func:`~morph_app.core.gradient.descent.gradient_descent`, on the full problem; the
        coarse levels use at most ``COARSE_ITER`` steps and at least ``COARSE_TOL``.
    callback : callable, optional
        ``callback(step, energy)`` on the full problem only (the coarse levels minimise
        other functionals, whose values would not be comparable).

    Returns
    -------
    GradientResult
        Of the full problem; ``iterations`` counts every level's steps.
    """
    closed = source.closed
    base = init if init is not None else Warp.identity(closed=closed)
    seed_free = closed if free_seed is None else bool(free_seed)
    options = dict(rotation=rotation, landmarks=landmarks, free_seed=seed_free, closed=closed)
    coarse_iter, coarse_tol = min(max_iter, COARSE_ITER), max(tol, COARSE_TOL)
    # the full functional on the problem's own grid ranks the starts (exact for the warps
    # read on that grid, which is what the last descent starts from)
    full = NodeGridDescent(source, target, source.params, **options)
    grids: dict[tuple[int, bytes], NodeGridDescent] = {}
    curves: dict[int, tuple[SampledCurve, SampledCurve]] = {}

    def level_grid(k: int, warp: Warp) -> NodeGridDescent:
        """The descent on the curves resampled to ``k`` segments, on their grid merged with
        ``warp``'s nodes (built once per level and node set)."""
        if k not in curves:
            curves[k] = (resampled(source, k), resampled(target, k))
        src_k, tgt_k = curves[k]
        tau = np.unique(np.concatenate([src_k.params, warp.t]))
        tau = tau[np.concatenate([[True], np.diff(tau) > 1e-12])]
        tau[-1] = 1.0
        key = (k, tau.tobytes())
        if key not in grids:
            grids[key] = NodeGridDescent(src_k, tgt_k, tau, **options)
        return grids[key]

    n_segments = min(len(source.q), len(target.q))
    finals = [base]          # the given start itself stays a candidate: never worse than it
    steps = 0
    for coarsest in COARSEST:
        levels = coarse_levels(n_segments, coarsest)
        warps = start_warps(base)
        for depth, k in enumerate(levels):
            descended = []
            for warp in warps:
                _check(cancel)
                grid = level_grid(k, warp)
                coarse = grid.run(np.ascontiguousarray(warp(grid.tau)), max_iter=coarse_iter,
                                  tol=coarse_tol, cancel=cancel)
                steps += coarse.iterations
                descended.append(coarse.warp)
            if depth == 0:
                descended.sort(key=full.energy)
                descended = descended[:KEEP]
            warps = descended
        if levels:
            # on the problem's own grid: merged with the coarse nodes it would be uneven, and
            # the descent's smoother would fall back from the FFT to a dense basis
            finals += [on_grid(warp, source.params) for warp in warps]
    # the full problem from the best start of the coarse schedules (by the full functional)
    out = gradient_descent(source, target, min(finals, key=full.energy), callback=callback,
                           max_iter=max_iter, tol=tol, rotation=rotation, landmarks=landmarks,
                           cancel=cancel, free_seed=free_seed, relax=False)
    return GradientResult(warp=out.warp, energy=out.energy, iterations=steps + out.iterations,
                          history=out.history)


def _check(cancel) -> None:
    if cancel is not None and cancel.is_set():
        raise Cancelled("the solve was cancelled")
