"""Load the numba kernels of a first solve before the others.

:func:`morph_app.runtime.warmup.warm_up` loads every kernel; on an empty numba cache that is
tens of seconds of compiling, most of it for kernels the first solve never calls
(gradient descent, hard landmarks, point landmarks, the other kind of curve). The app's
solve process runs :func:`warm_first_solve` instead, for the kind of curves the document
holds, and is ready as soon as those are compiled; a second process compiles the rest
meanwhile: first what a first solve needs besides its DP (:func:`warm_crossings`: the frames'
crossing check; :func:`warm_closed_extras`: the closed geodesic and the rotation search's
path integrals, about 40 % of a closed first solve's compiling), then all of
:func:`~morph_app.runtime.warmup.warm_up`.
"""

from __future__ import annotations

import time

import numpy as np

from ..animation.crossings import in_between_crossings, self_crossings
from ..core.curve import Curve
from ..core.match import match

__all__ = ["warm_first_solve", "warm_band", "warm_crossings", "warm_closed_extras",
           "warm_ring", "FIRST_SOLVE_KINDS"]

FIRST_SOLVE_KINDS = ("open", "closed")


def _pair(kind: str) -> tuple[Curve, Curve]:
    if kind == "open":
        x = np.linspace(0.0, 1.0, 12)
        return Curve(np.c_[x, np.sin(3 * x)]), Curve(np.c_[x, np.cos(2 * x)])
    th = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
    return (Curve(np.c_[np.cos(th), 0.5 * np.sin(th)], closed=True),
            Curve(np.c_[0.7 * np.cos(th), np.sin(th)], closed=True))


def warm_first_solve(kind: str) -> float:
    """Run the solves of the app's first result on tiny curves of ``kind`` ("open" or
    "closed"): the default DP with one soft parameter landmark, its geodesic, and the
    landmark-free comparison. Returns the seconds it took.

    Raises
    ------
    ValueError
        ``kind`` is neither "open" nor "closed" (a caller's bug).
    """
    if kind not in FIRST_SOLVE_KINDS:
        raise ValueError(f"kind must be one of {FIRST_SOLVE_KINDS}, got {kind!r}")
    started = time.perf_counter()
    a, b = _pair(kind)
    match(a, b, landmarks=[(0.5, 0.5)], lam=1.0, method="dp", n_samples=12).path(3)
    match(a, b, landmarks=[], method="dp", n_samples=12).path(3)
    warm_band()
    return time.perf_counter() - started


def warm_band() -> None:
    """The band around a nearby solution and its edge check, which fine grids search first
    (the warm-ups' tiny solves never do)."""
    from ..core.dp.band import band_around, band_around_shifted, path_touches_band

    nodes = np.linspace(0.0, 1.0, 4)
    band = band_around(nodes, nodes, (nodes, nodes), 1)
    band_around_shifted(nodes, nodes, nodes, nodes, 0.25, 1)
    path_touches_band(np.arange(4), np.arange(4), band, 4)


def warm_crossings() -> float:
    """Run the frame crossing checks (open and closed) once; returns the seconds it took."""
    started = time.perf_counter()
    bow = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
    for closed in (False, True):
        self_crossings(bow, closed)
        in_between_crossings(np.stack([bow[[0, 2, 1, 3]], bow, bow[[0, 2, 1, 3]]]), closed)
    return time.perf_counter() - started


def warm_closed_extras() -> float:
    """Run the closed-curve kernels of a first solve that are not its DP: the rotation
    search's path integrals (one target and many) and the closed geodesic (projection and
    path straightening), on tiny curves. Returns the seconds it took."""
    from ..core.closed.geodesic import path_straighten, project_closed
    from ..core.rotation import path_rotation, path_rotations
    from ..core.sampling import matching_grid, sample_for_matching

    started = time.perf_counter()
    a, b = _pair("closed")
    grid = matching_grid(12, True)
    sa, sb = sample_for_matching(a, grid), sample_for_matching(b, grid)
    t, u = sa.params, sb.params  # the identity path, on grid nodes
    path_rotation(sa, sb, t, u)
    path_rotations(sa, [sb, sb], [(t, u), (t, u)])
    q0, q1 = project_closed(sa.q, t).q, project_closed(sb.q, u).q
    path_straighten(q0, q1, t, n_steps=3, max_iter=2)
    warm_ring()
    return time.perf_counter() - started


def warm_ring() -> None:
    """The closed search's rotation ring (its screen on grids above 50 samples, which the
    tiny warm-up solves never reach): about 4 s of compiling on an empty cache."""
    from ..core.closed.rotation_ring import ring_targets, ring_values
    from ..core.dp.lean import LeanDP
    from ..core.sampling import matching_grid, sample_for_matching

    a, b = _pair("closed")
    grid = matching_grid(12, True)
    sa, sb = sample_for_matching(a, grid), sample_for_matching(b, grid)
    lean = LeanDP(sa.params, sa.q, sa.points, grid, 4)
    targets = ring_targets(np.array([0.0, 0.5 / 12]), 12, lambda at: sb.q)
    ring_values(lean.q0, lean.a_sum, float(lean.du[0]), targets, lean.stencil)
