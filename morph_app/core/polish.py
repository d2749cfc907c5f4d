"""The default open match's second stage: a short gradient polish of the DP warp.

The DP optimum is a path on the grid with slopes from the step set; on smooth pairs a
smooth warp off the grid is often a little lower (fdasrsf's RBFGS found up to 4 % lower
energies than the plain DP at N = 200, issue 27). Gradient descent from the DP warp itself
stalls on its kinks (every vertex of the path sits on a kink of the discrete functional,
``gradient.py``). The polish starts instead from the DP warp sampled at a few even nodes
(about one per ``POLISH_SPACING`` samples, within ``POLISH_NODES``) and joined linearly: the
large-scale shape of the DP's answer without its grid kinks, from which the descent (on the
source grid, as ``method="gradient"``) reaches the smooth basin nearby.
On 10 pairs (similar and distinct shapes, N = 200) that start reached a lower energy than
the best of fdasrsf's DP, DP2 and RBFGS on all 10, in a third of the time of descending
from the full DP warp (which reached it on 6). The polished warp is kept only where it is
lower than the DP's, so the default is never worse than ``method="dp"``.
"""

from __future__ import annotations

import numpy as np

from .energy import evaluate_energy
from .gradient import GradientResult, gradient_descent
from .landmarks import LandmarkTerm
from .sampling import SampledCurve
from .warp import Warp

__all__ = ["POLISH_NODES", "POLISH_SPACING", "polish_nodes", "polish"]

#: fewest and most segments of the polish's warp grid
POLISH_NODES = (16, 128)
#: source samples per polish segment (between those bounds)
POLISH_SPACING = 8


def polish_nodes(n_segments: int) -> int:
    """Segments of the polish's warp grid for a source of ``n_segments`` segments."""
    lo, hi = POLISH_NODES
    return int(min(n_segments, max(lo, min(hi, n_segments // POLISH_SPACING))))


def polish(source: SampledCurve, target: SampledCurve, warp: Warp, *, rotation=None,
           landmarks: LandmarkTerm | None = None, max_iter: int = 200, tol: float = 1e-6,
           callback=None, cancel=None) -> GradientResult:
    """Descend from ``warp`` (the DP's) sampled at a few even nodes; keep the better.

    Parameters
    ----------
    source, target : SampledCurve
        The problem's open unit-length curves.
    warp : Warp
        The DP warp.
    rotation, landmarks, max_iter, tol, callback, cancel
        As for :func:`~morph_app.core.gradient.gradient_descent`.

    Returns
    -------
    GradientResult
        The polished warp where its energy is lower than ``warp``'s, else ``warp`` itself
        (``iterations`` 0, ``history`` its energy alone).
    """
    k = polish_nodes(len(source.q))
    grid = np.linspace(0.0, 1.0, k + 1)
    start = Warp(grid, np.clip(warp(grid), 0.0, 1.0))
    out = gradient_descent(source, target, start, rotation=rotation, landmarks=landmarks,
                           max_iter=max_iter, tol=tol, callback=callback, cancel=cancel,
                           relax=False)
    before = evaluate_energy(source, target, warp, rotation=rotation, landmarks=landmarks)
    if out.energy.total < before.total:
        return out
    return GradientResult(warp=warp, energy=before, iterations=0, history=[before.total])
