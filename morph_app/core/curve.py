"""The Curve type: a polyline in R^d with a reference parameter in [0, 1]."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from .errors import InputError
from .warp import Warp

__all__ = ["Curve", "Sampled", "uniform_params", "MIN_EXTENT", "MAX_EXTENT"]


def uniform_params(n: int, closed: bool) -> np.ndarray:
    """Reference parameters of ``n`` evenly spaced points (docs/design.md §2).

    Open curves: ``k / (n - 1)``; closed curves: ``k / n`` (the closing segment runs from
    ``(n - 1) / n`` to 1 ≡ 0).
    """
    return np.arange(n) / (n if closed else n - 1)


class Sampled(Protocol):
    """What a geodesic reads of its ends: the points at parameters ``s`` (a :class:`Curve`,
    or a keyframe chain's key seen through the chain's correspondence)."""

    def sample(self, s) -> np.ndarray:
        """(len(s), d) array: the points at parameters ``s``."""
        ...


class Curve:
    """A parametrized polyline in R^d, open or closed.

    Parameters
    ----------
    points : (N, d) array_like
        One row per point, any dimension ``d >= 1``.
    closed : bool
        Whether the last point connects back to the first. A closed curve whose last point
        repeats the first has that repeat dropped.
    params : (N,) array_like, optional
        Reference parameter of each point, strictly increasing in [0, 1]; open curves start
        at 0 and end at 1, closed curves start at 0 and stay below 1. Defaults to evenly
        spaced parameters (docs/design.md §2).

    Raises
    ------
    InputError
        Wrong shape, non-finite values, fewer than 2 distinct points, or an extent
        (largest side of the bounding box) outside [``MIN_EXTENT``, ``MAX_EXTENT``] =
        [1e-100, 1e100], where squared coordinates would underflow or overflow.

    Notes
    -----
    Consecutive duplicate points are dropped (zero-length segments carry no shape); the
    remaining points keep their reference parameters, so landmarks given against the
    original points stay valid.

    Examples
    --------
    >>> c = Curve([[0, 0], [1, 0], [1, 1]])
    >>> c.length()
    2.0
    >>> float(c.project([1.2, 0.5]))
    0.75
    """

    __slots__ = ("_points", "_params", "_closed", "_polyline")

    def __init__(self, points, closed: bool = False, params=None):
        try:
            pts = np.array(points, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(f"curve points must be numbers: {exc}") from None
        if pts.ndim != 2:
            raise InputError(
                f"curve points must be an (N, d) array, one row per point; got shape {pts.shape}"
            )
        if pts.shape[1] < 1:
            raise InputError("curve points need at least one coordinate column")
        if not np.all(np.isfinite(pts)):
            bad = int(np.argwhere(~np.isfinite(pts))[0, 0])
            raise InputError(f"curve point {bad} is not finite (NaN or infinity)")
        closed = bool(closed)
        if closed and params is None and len(pts) > 2 and np.array_equal(pts[-1], pts[0]):
            pts = pts[:-1]  # a closed outline written with its first point repeated
        n = len(pts)
        if params is None:
            par = uniform_params(max(n, 2), closed)[:n]
        else:
            par = np.array(params, dtype=float).reshape(-1)
            if len(par) != n:
                raise InputError(f"{len(par)} parameters given for {n} points")
            if n and (not np.all(np.isfinite(par)) or np.any(np.diff(par) <= 0)
                      or par[0] != 0.0
                      or (closed and par[-1] >= 1.0) or (not closed and par[-1] != 1.0)):
                raise InputError(
                    "curve parameters must increase strictly from 0 to 1 (below 1 when closed)"
                )
        if n < 2:
            raise InputError(f"a curve needs at least 2 points, got {n}")
        pts, par = _drop_duplicates(pts, par, closed)
        if len(pts) < 2:
            raise InputError("a curve needs at least 2 distinct points; all points coincide")
        _check_extent(pts)
        self._points = pts
        self._params = par
        self._closed = closed
        self._points.setflags(write=False)
        self._params.setflags(write=False)
        self._polyline: tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...]] | None = None
        if not self.length() > 0.0:
            raise InputError("the curve has zero length (all points coincide)")

    def __getstate__(self) -> tuple[np.ndarray, np.ndarray, bool]:
        # without the polyline made for sampling: a pickled curve (a Dask task's) stays small
        return self._points, self._params, self._closed

    def __setstate__(self, state: tuple[np.ndarray, np.ndarray, bool]) -> None:
        self._points, self._params, self._closed = state
        self._points.setflags(write=False)
        self._params.setflags(write=False)
        self._polyline = None

    # -- basic properties -------------------------------------------------------------
    @property
    def points(self) -> np.ndarray:
        """(N, d) array of points (read-only)."""
        return self._points

    @property
    def params(self) -> np.ndarray:
        """(N,) array of reference parameters in [0, 1] (read-only)."""
        return self._params

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def dim(self) -> int:
        return self._points.shape[1]

    def __len__(self) -> int:
        return len(self._points)

    def __repr__(self) -> str:
        kind = "closed" if self._closed else "open"
        return f"Curve({len(self)} points in R^{self.dim}, {kind})"

    def nodes(self) -> tuple[np.ndarray, np.ndarray]:
        """Points and parameters as a polyline from parameter 0 to 1.

        For a closed curve the first point is repeated at parameter 1.
        """
        pts, par, _ = self._nodes_once()
        return pts, par

    def _nodes_once(self) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...]]:
        """:meth:`nodes` and the points' columns (contiguous), made once: the curve is
        immutable, and the closed search samples each curve a dozen times a match."""
        if self._polyline is None:
            if self._closed:
                pts = np.vstack([self._points, self._points[:1]])
                par = np.append(self._params, 1.0)
            else:
                pts, par = self._points, self._params
            pts.setflags(write=False)
            par.setflags(write=False)
            columns = tuple(np.ascontiguousarray(pts[:, k]) for k in range(pts.shape[1]))
            self._polyline = (pts, par, columns)
        return self._polyline

    def segment_lengths(self) -> np.ndarray:
        """(M,) lengths of the polyline's segments (M = N, or N - 1 when open)."""
        pts, _ = self.nodes()
        return np.linalg.norm(np.diff(pts, axis=0), axis=1)

    def length(self) -> float:
        """Total arc length (including the closing segment of a closed curve)."""
        return float(self.segment_lengths().sum())

    def centroid(self) -> np.ndarray:
        """Arc-length weighted centre of the polyline, (d,) array."""
        pts, _ = self.nodes()
        seg = self.segment_lengths()
        mids = 0.5 * (pts[1:] + pts[:-1])
        return (mids * seg[:, None]).sum(axis=0) / seg.sum()

    # -- sampling ---------------------------------------------------------------------
    def sample(self, s) -> np.ndarray:
        """Points at reference parameters ``s`` (linear between nodes).

        Closed curves take ``s`` modulo 1. Returns an ``(len(s), d)`` array.
        """
        s = np.asarray(s, dtype=float)
        _, par, columns = self._nodes_once()
        if self._closed:
            s = np.mod(s, 1.0)
        else:
            s = np.clip(s, 0.0, 1.0)
        return np.stack([np.interp(s, par, col) for col in columns], axis=-1)

    def resampled_at(self, s) -> Curve:
        """A new curve through the points at parameters ``s``, with those parameters."""
        s = np.asarray(s, dtype=float)
        return Curve(self.sample(s), closed=self._closed, params=s)

    def arclength_map(self) -> Warp:
        """The map from this curve's reference parameter to normalized arc length."""
        pts, par = self.nodes()
        cum = np.concatenate([[0.0], np.cumsum(self.segment_lengths())])
        return Warp(par, cum / cum[-1])

    def resampled(self, n: int) -> Curve:
        """``n`` points evenly spaced in arc length, with evenly spaced reference parameters.

        The new reference parameter is normalized arc length; ``arclength_map()`` of the
        original curve maps old parameters to new ones (its ``inverse()`` maps back).
        """
        n = int(n)
        if n < 2:
            raise InputError(f"cannot resample to {n} points; need at least 2")
        s_new = uniform_params(n, self._closed)
        old = self.arclength_map().inverse()(s_new)
        return Curve(self.sample(old), closed=self._closed)

    def project(self, point) -> float:
        """Reference parameter of the point of the curve nearest to ``point``."""
        p = np.asarray(point, dtype=float).reshape(-1)
        if p.shape != (self.dim,):
            raise InputError(f"point must have {self.dim} coordinates, got {p.shape[0]}")
        pts, par = self.nodes()
        a, b = pts[:-1], pts[1:]
        ab = b - a
        den = np.einsum("ij,ij->i", ab, ab)
        u = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.where(den > 0, den, 1.0), 0.0, 1.0)
        d2 = np.sum((a + u[:, None] * ab - p) ** 2, axis=1)
        k = int(np.argmin(d2))
        s = par[k] + u[k] * (par[k + 1] - par[k])
        return float(s % 1.0) if self._closed else float(s)

    # -- rigid edits (used by the app) ------------------------------------------------
    def transformed(self, matrix=None, offset=None) -> Curve:
        """``points @ matrix.T + offset``; parameters kept."""
        pts = self._points
        if matrix is not None:
            pts = pts @ np.asarray(matrix, dtype=float).T
        if offset is not None:
            pts = pts + np.asarray(offset, dtype=float)
        return Curve(pts, closed=self._closed, params=self._params)

    def reversed(self) -> Curve:
        """The same shape traversed backwards; parameter ``t`` becomes ``1 - t``."""
        if self._closed:
            # start point stays, the rest is visited in the opposite order
            pts = np.vstack([self._points[:1], self._points[:0:-1]])
            par = np.concatenate([[0.0], 1.0 - self._params[:0:-1]])
        else:
            pts = self._points[::-1]
            par = 1.0 - self._params[::-1]
        return Curve(pts, closed=self._closed, params=par)

    def with_start(self, s: float) -> Curve:
        """A closed curve rolled so that parameter ``s`` becomes its start (parameter 0)."""
        if not self._closed:
            raise InputError("only a closed curve can change its start point")
        s = float(s) % 1.0
        par = np.mod(self._params - s, 1.0)
        order = np.argsort(par, kind="stable")
        par, pts = par[order], self._points[order]
        if par[0] > 0.0:
            pts = np.vstack([self.sample([s]), pts])
            par = np.concatenate([[0.0], par])
        return Curve(pts, closed=True, params=par)


# The extent (largest side of the bounding box) a curve may have: squares of its
# coordinates, which lengths, energies and the solver's geometry take, stay far from
# underflow and overflow, so distinct points are never measured as coinciding.
MIN_EXTENT, MAX_EXTENT = 1e-100, 1e100


def _check_extent(pts: np.ndarray) -> None:
    with np.errstate(over="ignore", invalid="ignore"):
        extent = float(np.max(np.ptp(pts, axis=0)))
    if extent > MAX_EXTENT or not np.isfinite(extent):
        raise InputError(f"the curve's coordinates are too large to measure (extent "
                         f"{extent:.3g}, at most {MAX_EXTENT:g}); scale it down")
    if extent == 0.0:
        raise InputError("the curve has zero length (all points coincide)")
    if extent < MIN_EXTENT:
        raise InputError(f"the curve's coordinates are too small to measure (extent "
                         f"{extent:.3g}, at least {MIN_EXTENT:g}); scale it up")


def _drop_duplicates(pts: np.ndarray, par: np.ndarray, closed: bool):
    """Remove consecutive repeated points, keeping the parameters of the others."""
    if closed and len(pts) > 2 and np.array_equal(pts[-1], pts[0]):
        pts, par = pts[:-1], par[:-1]
    same = np.all(pts[1:] == pts[:-1], axis=1)
    if not same.any():
        return pts, par
    keep = np.concatenate([[True], ~same])
    if not closed and same[-1]:
        # a repeated end point keeps parameter 1: drop the earlier copy instead
        last_run = len(pts) - 1
        while last_run > 0 and same[last_run - 1]:
            last_run -= 1
        keep[last_run] = False
        keep[-1] = True
        if last_run == 0:
            keep[0] = True
    return pts[keep].copy(), par[keep].copy()
