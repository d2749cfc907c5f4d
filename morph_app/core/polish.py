"""The default open match's second stage: a short gradient polish of the DP warp.

The DP optimum is a path on the grid with slopes from the step set; on smooth pairs a
smooth warp off the grid is often a little lower (fdasrsf's RBFGS found up to 4 % lower
energies than the plain DP at N = 200, issue 27). Gradient descent from the DP warp itself
stalls on its kinks (every vertex of the path sits on a kink of the discrete functional,
``gradient/descent.py``). The polish starts instead from the DP warp sampled at a few even nodes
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
from .gradient.descent import GradientResult, gradient_descent
from .landmarks import LandmarkTerm
from .sampling import SampledCurve
from .warp import Warp

__all__ = ["DENSE_MAX_NODES", "POLISH_NODES", "POLISH_SPACING", "polish_nodes", "polish"]

#: fewest and most segments of the polish's warp grid
POLISH_NODES = (16, 128)
#: source samples per polish segment (between those bounds)
POLISH_SPACING = 8
#: up to this many merged nodes the start keeps its own nodes (the smoother of the uneven
#: merged grid is a dense (K, K) basis, O(K²) a step: at N = 1000 it made the polish 10–40×
#: slower than the DCT's); above, it is read at the source nodes (an even grid).
#: Where the descent ends depends on the start: on one pair of
#: tests/core/test_match_default.py the polished energy moved by ±0.5 % over 16–40 segments
#: and between the two kinds of start.
DENSE_MAX_NODES = 400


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
        As for :func:`~morph_app.core.gradient.descent.gradient_descent`.

    Returns
    -------
    GradientResult
        The polished warp where its energy is lower than ``warp``'s, else ``warp`` itself
        (``iterations`` 0, ``history`` its energy alone).
    """
    k = polish_nodes(len(source.q))
    grid = np.linspace(0.0, 1.0, k + 1)
    values = np.clip(warp(grid), 0.0, 1.0)
    if len(source.params) + k <= DENSE_MAX_NODES:
        start = Warp(grid, values)   # its nodes merged into the source grid's
    else:
        # the coarse polyline read at the source nodes: the node grid stays the even source
        # grid, whose smoother is a DCT instead of a dense (K, K) basis (0.8 GB at 10 000)
        start = Warp(source.params, np.interp(source.params, grid, values))
    out = gradient_descent(source, target, start, rotation=rotation, landmarks=landmarks,
                           max_iter=max_iter, tol=tol, callback=callback, cancel=cancel,
                           relax=False)
    before = evaluate_energy(source, target, warp, rotation=rotation, landmarks=landmarks)
    if out.energy.total < before.total:
        return out
    return GradientResult(warp=warp, energy=before, iterations=0, history=[before.total])
