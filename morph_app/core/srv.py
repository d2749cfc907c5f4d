"""The square-root velocity transform (paper eqs. 6–7) for polylines.

A polyline with nodes ``p_k`` at parameters ``t_k`` has constant velocity
``v_k = (p_{k+1} - p_k) / (t_{k+1} - t_k)`` on each segment, so its SRV
``q = v / sqrt(|v|)`` is piecewise constant: one row per segment.
"""

from __future__ import annotations

import numpy as np

__all__ = ["srv_transform", "srv_inverse", "srv_norm2"]


def srv_transform(points: np.ndarray, params: np.ndarray) -> np.ndarray:
    """SRV of a polyline, one constant value per segment.

    Parameters
    ----------
    points : (M + 1, d) array
        Polyline nodes (for a closed curve, the first node repeated at the end).
    params : (M + 1,) array
        Strictly increasing parameters of the nodes.

    Returns
    -------
    q : (M, d) array
        ``v / sqrt(|v|)`` on each segment; a zero-speed segment gives ``q = 0``, never NaN.
    """
    points = np.asarray(points, dtype=float)
    dt = np.diff(np.asarray(params, dtype=float))
    v = np.diff(points, axis=0) / dt[:, None]
    speed = np.linalg.norm(v, axis=1)
    scale = np.zeros_like(speed)
    moving = speed > 0.0
    scale[moving] = 1.0 / np.sqrt(speed[moving])
    return v * scale[:, None]


def srv_inverse(q: np.ndarray, params: np.ndarray, start=None) -> np.ndarray:
    """Inverse SRV (eq. 7): integrate ``|q| q`` along the segments.

    Parameters
    ----------
    q : (M, d) array
        Piecewise-constant SRV, one row per segment.
    params : (M + 1,) array
        Node parameters.
    start : (d,) array_like, optional
        Position of the first node (default: the origin).

    Returns
    -------
    points : (M + 1, d) array
    """
    q = np.asarray(q, dtype=float)
    dt = np.diff(np.asarray(params, dtype=float))
    steps = q * np.linalg.norm(q, axis=1)[:, None] * dt[:, None]
    pts = np.vstack([np.zeros((1, q.shape[1])), np.cumsum(steps, axis=0)])
    if start is not None:
        pts += np.asarray(start, dtype=float)
    return pts


def srv_norm2(q: np.ndarray, params: np.ndarray) -> float:
    """``∫ |q|² dt`` for a piecewise-constant SRV: the length of the curve it encodes."""
    return float(np.sum(np.sum(q * q, axis=1) * np.diff(params)))
