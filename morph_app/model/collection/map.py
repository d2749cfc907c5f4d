"""Collection mode's map: classical MDS of the known distances, each new map turned and
shifted (never scaled) onto the last, and the thumbnails drawn at the points (Qt-free).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.curve import Curve
from ...core.errors import InputError
from ...core.rotation import kabsch

__all__ = ["MdsResult", "classical_mds", "align_coords", "thumbnail_parts",
           "thumbnail_points"]


# -- classical MDS --------------------------------------------------------------------------
@dataclass(frozen=True)
class MdsResult:
    """Classical (Torgerson) MDS of a distance matrix.

    Attributes
    ----------
    coords : (n, dims) array
        Centred at the origin, axes by decreasing eigenvalue.
    eigenvalues : (dims,) array
        Of the double-centred matrix ``B = -J D² J / 2``; negative ones (a matrix that is
        not Euclidean) are clipped to 0 in ``coords``.
    """

    coords: np.ndarray
    eigenvalues: np.ndarray


def classical_mds(D, dims: int = 2) -> MdsResult:
    """Points whose distances best match ``D``: double centring, top eigenvectors.

    Parameters
    ----------
    D : (n, n) array_like
        Symmetric, zero diagonal, finite.
    dims : int

    Returns
    -------
    MdsResult
        For a Euclidean ``D`` of points in ``dims`` dimensions, ``coords`` equal those
        points up to a rigid motion.

    Examples
    --------
    >>> import numpy as np
    >>> xy = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]])
    >>> D = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    >>> got = classical_mds(D).coords
    >>> bool(np.allclose(np.linalg.norm(got[:, None] - got[None], axis=-1), D))
    True
    """
    D = np.asarray(D, dtype=float)
    if D.ndim != 2 or D.shape[0] != D.shape[1]:
        raise InputError(f"a distance matrix must be square, got shape {D.shape}")
    if not np.all(np.isfinite(D)):
        raise InputError("the distance matrix has unknown (NaN) or infinite entries")
    if not np.allclose(D, D.T, rtol=1e-9, atol=1e-12):
        raise InputError("the distance matrix is not symmetric")
    n = D.shape[0]
    if n == 0:
        return MdsResult(np.zeros((0, dims)), np.zeros(dims))
    J = np.eye(n) - 1.0 / n
    B = -0.5 * J @ (D ** 2) @ J
    w, V = np.linalg.eigh(0.5 * (B + B.T))
    order = np.argsort(w)[::-1][:dims]
    w_top, V_top = w[order], V[:, order]
    if len(order) < dims:  # fewer points than axes
        w_top = np.r_[w_top, np.zeros(dims - len(order))]
        V_top = np.c_[V_top, np.zeros((n, dims - len(order)))]
    coords = V_top * np.sqrt(np.clip(w_top, 0.0, None))
    return MdsResult(coords=coords - coords.mean(axis=0), eigenvalues=w_top)


def align_coords(reference, coords) -> np.ndarray:
    """``coords`` turned (or mirrored) and shifted onto ``reference``, never scaled.

    Orthogonal Procrustes over the rows both give (rows of ``reference`` that are NaN are
    left out). Returns an array like ``coords``.
    """
    ref = np.asarray(reference, dtype=float)
    X = np.asarray(coords, dtype=float)
    rows = np.all(np.isfinite(ref), axis=1)
    if rows.sum() < 2:
        return X.copy()
    a, b = ref[rows], X[rows]
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    # the orthogonal R maximising trace(Rᵀ (b - cb)ᵀ (a - ca)): kabsch's O transposed
    turn = kabsch((b - cb).T @ (a - ca), proper=False).T
    return (X - cb) @ turn + ca


# -- what the map draws ------------------------------------------------------------------------
def thumbnail_parts(parts, center, size: float) -> list[np.ndarray]:
    """Every part's first two coordinates, the whole shape centred at ``center`` with
    largest extent ``size`` (one ``(N, 2)`` array per part, closed parts closed)."""
    pts = [c.nodes()[0][:, :2] if c.closed else c.points[:, :2] for c in parts]
    everything = np.vstack(pts)
    lo, hi = everything.min(axis=0), everything.max(axis=0)
    extent = float(np.max(hi - lo))
    scale = size / extent if extent > 0 else 0.0
    mid = 0.5 * (lo + hi)
    return [(p - mid) * scale + np.asarray(center, dtype=float)[:2] for p in pts]


def thumbnail_points(curve: Curve, center, size: float) -> np.ndarray:
    """``curve``'s first two coordinates, centred at ``center``, largest extent ``size``.

    Returns an ``(N, 2)`` array (closed curves repeat their first point).
    """
    pts = curve.nodes()[0][:, :2] if curve.closed else curve.points[:, :2]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    extent = float(np.max(hi - lo))
    scale = size / extent if extent > 0 else 0.0
    return (pts - 0.5 * (lo + hi)) * scale + np.asarray(center, dtype=float)[:2]
