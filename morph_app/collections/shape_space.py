"""The SRV shape space that means and modes live in (preshape sphere, closed submanifold).

A shape is the SRV ``q`` of a unit-length curve on a fixed grid (piecewise constant, one row
per segment), so ``<q, q> = ∫ |q|² = 1``: open curves form the unit sphere of L², closed
ones its intersection with ``M = {∫ q|q| = 0}`` (paper, Theorem 2). Distances are
great-circle angles ``θ = arccos <μ, q̃>`` to the *aligned* SRV ``q̃ = √φ' O (q ∘ φ)``,
and ``match`` finds that alignment: for unit vectors it minimises ``|μ − q̃|² = 2 − 2 cos θ``
(the elastic energy it reports), which is the same as minimising θ.

``q̃`` is piecewise constant on the merged breakpoints of ``core/energy.py``, not on the
mean's grid; :func:`aligned_srv` returns its exact L² projection ``P q̃`` onto the grid
(cell averages), for which ``<μ, P q̃> = <μ, q̃>`` exactly, so θ is exact and the
logarithm below is the exact projection of the sphere's logarithm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.curve import Curve
from ..core.energy import merged_breakpoints
from ..core.sampling import SampledCurve, matching_grid, sample_for_matching
from ..core.srv import srv_inverse
from ..core.warp import Warp

__all__ = ["Grid", "AlignedSRV", "aligned_srv", "inner", "norm", "log_map", "exp_map",
           "project_shape", "tangent_at", "shape_curve", "shape_srv"]

_TINY = 1e-14


@dataclass(frozen=True)
class Grid:
    """The mean's grid: ``n_samples`` reference parameters (closed: plus the closing 1)."""

    params: np.ndarray
    closed: bool

    @classmethod
    def of(cls, n_samples: int, closed: bool) -> Grid:
        return cls(params=matching_grid(n_samples, closed), closed=closed)

    @property
    def weights(self) -> np.ndarray:
        return np.diff(self.params)


def inner(a: np.ndarray, b: np.ndarray, grid: Grid) -> float:
    """L² inner product ``∫ a·b`` of two piecewise-constant SRVs ``(M, d)``."""
    return float(np.sum(np.sum(a * b, axis=1) * grid.weights))


def norm(a: np.ndarray, grid: Grid) -> float:
    return float(np.sqrt(max(inner(a, a, grid), 0.0)))


def shape_srv(curve: Curve, grid: Grid) -> np.ndarray:
    """SRV ``(M, d)`` of ``curve`` sampled on the grid at unit length (as ``match`` does)."""
    return sample_for_matching(curve, grid.params).q


def shape_curve(q: np.ndarray, grid: Grid) -> Curve:
    """The unit-length curve of SRV ``q``, centred at its arc-length centroid."""
    pts = srv_inverse(q, grid.params)
    curve = Curve(pts[:-1] if grid.closed else pts, closed=grid.closed,
                  params=grid.params[:-1] if grid.closed else grid.params)
    return curve.transformed(offset=-curve.centroid())


@dataclass(frozen=True)
class AlignedSRV:
    """A curve aligned to a shape: the projected SRV and the aligned points.

    Attributes
    ----------
    q : (M, d) array
        ``P q̃``: cell averages of ``√φ' O (q ∘ φ)`` on the grid.
    points : (M + 1, d) array
        ``O (c ∘ φ)`` at the grid parameters, unit length (c as ``match`` samples it).
    """

    q: np.ndarray
    points: np.ndarray


def aligned_srv(target: SampledCurve, warp: Warp, rotation: np.ndarray,
                grid: Grid) -> AlignedSRV:
    """``P(√φ' O (q ∘ φ))`` on ``grid`` for the target as ``match`` sampled it.

    Parameters
    ----------
    target : SampledCurve
        The target on its matching grid (unit length).
    warp : Warp
        φ from the grid's parameters to the target's (circle map for closed curves).
    rotation : (d, d) array
        ``O`` applied to the target's SRV.
    grid : Grid
    """
    src = SampledCurve(params=grid.params, points=np.zeros((len(grid.params), 1)),
                       q=np.zeros((len(grid.params) - 1, 1)), scale=1.0,
                       offset=np.zeros(1), closed=grid.closed)
    fine = merged_breakpoints(src, target, warp)
    phi = warp(fine)
    dt = np.diff(fine)
    ok = dt > 0
    mid = 0.5 * (fine[:-1] + fine[1:])
    u = warp(mid)
    if target.closed:
        u = np.mod(u, 1.0)
    seg = np.clip(np.searchsorted(target.params, u, side="right") - 1, 0, len(target.q) - 1)
    slope = np.where(ok, np.diff(phi) / np.where(ok, dt, 1.0), 0.0)
    pieces = np.sqrt(np.maximum(slope, 0.0))[:, None] * (target.q[seg] @ rotation.T)
    # cell averages: every fine piece lies in exactly one grid cell
    cell = np.clip(np.searchsorted(grid.params, mid, side="right") - 1, 0,
                   len(grid.params) - 2)
    q = np.zeros((len(grid.params) - 1, target.q.shape[1]))
    np.add.at(q, cell, pieces * dt[:, None])
    q /= grid.weights[:, None]
    points = target.position(warp(grid.params)) @ rotation.T
    return AlignedSRV(q=q, points=points)


def log_map(mu: np.ndarray, q: np.ndarray, grid: Grid) -> tuple[np.ndarray, float]:
    """Sphere logarithm at ``mu`` of the (projected) aligned SRV ``q`` and the angle θ.

    ``θ = arccos <μ, q>``; the vector is ``θ / sin θ · (q − cos θ · μ)`` (zero when θ = 0).
    """
    c = float(np.clip(inner(mu, q, grid), -1.0, 1.0))
    theta = float(np.arccos(c))
    u = q - c * mu
    s = np.sin(theta)
    if s < _TINY:
        return np.zeros_like(mu), theta
    return (theta / s) * u, theta


def exp_map(mu: np.ndarray, v: np.ndarray, grid: Grid) -> np.ndarray:
    """Sphere exponential: ``cos|v| μ + sin|v| v / |v|``."""
    r = norm(v, grid)
    if r < _TINY:
        return mu.copy()
    return np.cos(r) * mu + (np.sin(r) / r) * v


def tangent_at(mu: np.ndarray, v: np.ndarray, grid: Grid) -> np.ndarray:
    """``v`` made tangent to the shape space at ``mu``: off the sphere's normal ``μ`` and,
    for closed curves, off the normal space of Theorem 2 (``U_i(μ)``, orthogonal to μ)."""
    v = v - inner(mu, v, grid) * mu
    if grid.closed:
        from ..core.closed.geodesic import tangent_project

        v = tangent_project(mu, v, grid.params)
    return v


def project_shape(q: np.ndarray, grid: Grid) -> np.ndarray:
    """Back onto the shape space: closed curves onto ``M`` (Theorem 2), then unit norm
    (scaling keeps ``∫ q|q| = 0``)."""
    if grid.closed:
        from ..core.closed.geodesic import project_closed

        q = project_closed(q, grid.params).q
    r = norm(q, grid)
    return q / r if r > 0 else q


def sampled_like_match(curve: Curve, grid_size: int, extra=()) -> SampledCurve:
    """The target as ``match`` samples it (its matching grid, unit length)."""
    return sample_for_matching(curve, matching_grid(grid_size, curve.closed, extra))

