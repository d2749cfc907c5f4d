"""Curves prepared for matching: sampled on a grid, scaled to unit length, with SRVs."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .curve import Curve, uniform_params
from .errors import InternalError
from .srv import srv_transform

__all__ = ["SampledCurve", "sample_for_matching", "normalized_samples", "normalized_many",
           "matching_grid", "rolled_samples"]


@dataclass(frozen=True)
class SampledCurve:
    """A curve on a parameter grid, translated to start at the origin and scaled to length 1.

    Attributes
    ----------
    params : (M + 1,) array
        Grid from 0 to 1 (a closed curve's last node is its first point again, at 1).
    points : (M + 1, d) array
        Unit-length polyline through the grid points.
    q : (M, d) array
        Its piecewise-constant SRV (``∫ |q|² = 1``).
    scale : float
        Length of the grid polyline before scaling.
    offset : (d,) array
        Its first point before translation.
    closed : bool
    """

    params: np.ndarray
    points: np.ndarray
    q: np.ndarray
    scale: float
    offset: np.ndarray
    closed: bool

    def position(self, s) -> np.ndarray:
        """Unit-length points at parameters ``s`` (periodic when closed)."""
        s = np.asarray(s, dtype=float)
        s = np.mod(s, 1.0) if self.closed else np.clip(s, 0.0, 1.0)
        return np.stack([np.interp(s, self.params, self.points[:, k])
                         for k in range(self.points.shape[1])], axis=-1)


def matching_grid(n_samples: int, closed: bool, extra=()) -> np.ndarray:
    """Grid from 0 to 1: ``n_samples`` evenly spaced reference parameters plus ``extra``.

    A value of ``extra`` (a hard-landmark parameter) within a quarter spacing of an interior
    grid node replaces that node, so a landmark is always exactly a node and no piece is
    tiny; values within 1e-9 of the ends are the ends themselves.
    """
    base = uniform_params(n_samples, closed)
    grid = np.append(base, 1.0) if closed else base.copy()
    extra = np.asarray(extra, dtype=float).reshape(-1)
    if extra.size:
        extra = np.mod(extra, 1.0) if closed else extra
        extra = extra[(extra > 1e-9) & (extra < 1.0 - 1e-9)]
    if extra.size:
        h = 1.0 / (len(grid) - 1)
        keep = np.ones(len(grid), dtype=bool)
        for e in extra:
            near = np.abs(grid - e) < 0.25 * h
            near[0] = near[-1] = False  # the ends stay
            keep &= ~near
        grid = np.unique(np.concatenate([grid[keep], extra]))
    return grid


def sample_for_matching(curve: Curve, grid: np.ndarray) -> SampledCurve:
    """Sample ``curve`` at its reference parameters ``grid`` and normalize (docs/design.md §2)."""
    return normalized_samples(curve.sample(grid), grid, curve.closed)


def normalized_samples(pts: np.ndarray, grid: np.ndarray, closed: bool) -> SampledCurve:
    """Points on ``grid`` translated to start at the origin, scaled to length 1, with SRVs.

    ``pts`` is ``(len(grid), d)``; for a closed curve its last row is set to the first.
    """
    pts = np.array(pts, dtype=float)
    if closed:
        pts[-1] = pts[0]
    offset = pts[0].copy()
    pts = pts - offset
    scale = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
    if scale <= 0.0:
        scale = 1.0
    pts = pts / scale
    return SampledCurve(params=np.asarray(grid, dtype=float), points=pts,
                        q=srv_transform(pts, grid), scale=scale, offset=offset,
                        closed=closed)


def rolled_samples(base: SampledCurve, shift: int) -> SampledCurve:
    """The closed ``base`` (sampled on the uniform grid ``k / n``) started at its node
    ``shift`` instead: what :func:`normalized_samples` makes of the curve sampled at
    ``shift / n + k / n``, without sampling it again.

    The segments, their SRVs and the length are ``base``'s, cyclically shifted; only the
    translation to the new first point is new (equal to sampling afresh up to rounding).
    """
    n = len(base.q)
    shift = int(shift) % n
    start = base.points[shift]
    # nodes shift .. n - 1, then 0 .. shift (node n is node 0 again)
    points = np.concatenate((base.points[shift:n], base.points[:shift + 1])) - start
    return SampledCurve(params=base.params, points=points,
                        q=np.concatenate((base.q[shift:], base.q[:shift])), scale=base.scale,
                        offset=base.offset + base.scale * start, closed=True)


def normalized_many(pts: np.ndarray, grid: np.ndarray, closed: bool) -> list[SampledCurve]:
    """:func:`normalized_samples` of ``B`` point sets on one grid at once.

    ``pts`` is ``(B, len(grid), d)``; the same operations row by row, vectorized (the
    closed search samples dozens of rolls of one target per grid).
    """
    pts = np.array(pts, dtype=float)
    if pts.ndim != 3 or pts.shape[1] != len(grid):
        raise InternalError(f"points {pts.shape} do not fit a grid of {len(grid)} nodes")
    if closed:
        pts[:, -1] = pts[:, 0]
    offset = pts[:, 0].copy()
    pts = pts - offset[:, None, :]
    scale = np.linalg.norm(np.diff(pts, axis=1), axis=2).sum(axis=1)
    scale[scale <= 0.0] = 1.0
    pts = pts / scale[:, None, None]
    grid = np.asarray(grid, dtype=float)
    dt = np.diff(grid)
    v = np.diff(pts, axis=1) / dt[None, :, None]
    speed = np.linalg.norm(v, axis=2)
    root = np.zeros_like(speed)
    moving = speed > 0.0
    root[moving] = 1.0 / np.sqrt(speed[moving])
    q = v * root[:, :, None]
    return [SampledCurve(params=grid, points=pts[b], q=q[b], scale=float(scale[b]),
                         offset=offset[b], closed=closed) for b in range(len(pts))]
