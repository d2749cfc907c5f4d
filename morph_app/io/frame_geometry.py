"""Geometry shared by every export: validation of a frame set, one view box, landmarks.

Used by the SVG frame writer here and by the gui's offscreen renderer, so both place the
morph identically (one view box fitted to the whole path: the morph never jumps).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError

__all__ = ["ViewBox", "fit_view_box", "landmark_points", "check_frames", "check_params",
           "check_size", "MIN_SIZE", "MAX_SIZE"]

MIN_SIZE, MAX_SIZE = 16, 8192


@dataclass(frozen=True)
class ViewBox:
    """An axis-aligned box in curve coordinates mapped onto a ``width × height`` image.

    The scale is uniform (shapes keep their aspect) and y points up in curve coordinates,
    down in the image.
    """

    center: tuple[float, float]
    scale: float          # image pixels per curve unit
    width: int
    height: int

    def to_pixels(self, pts: np.ndarray) -> np.ndarray:
        """``(m, 2)`` curve points → ``(m, 2)`` image coordinates (x right, y down)."""
        pts = np.asarray(pts, dtype=float)
        x = (pts[:, 0] - self.center[0]) * self.scale + 0.5 * self.width
        y = 0.5 * self.height - (pts[:, 1] - self.center[1]) * self.scale
        return np.stack([x, y], axis=1)


def fit_view_box(frames: np.ndarray, size: tuple[int, int], margin: float = 0.08) -> ViewBox:
    """The view box that fits every frame, with ``margin`` (a fraction of each side) free."""
    pts = np.asarray(frames, dtype=float)[..., :2].reshape(-1, 2)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    extent = np.maximum(hi - lo, 1e-12 * max(float(np.abs(pts).max()), 1.0))
    width, height = int(size[0]), int(size[1])
    usable = np.array([width, height]) * (1.0 - 2.0 * margin)
    scale = float(np.min(usable / extent))
    center = 0.5 * (lo + hi)
    return ViewBox((float(center[0]), float(center[1])), scale, width, height)


def landmark_points(frame: np.ndarray, params: np.ndarray, landmark_params,
                    closed: bool) -> np.ndarray:
    """Position in ``frame`` of each landmark's source parameter ``s0``.

    Parameters
    ----------
    frame : (n, d) array
        One frame of the path, point k at source parameter ``params[k]``.
    params : (n,) array
    landmark_params : sequence of float
        Source parameters ``s0`` of the landmarks.
    closed : bool
        Closed frames wrap: between the last point and the first, the parameter runs to 1.

    Returns
    -------
    (m, d) array
    """
    s = np.asarray(landmark_params, dtype=float).reshape(-1)
    if s.size == 0:
        return np.zeros((0, frame.shape[1]))
    par, pts = np.asarray(params, dtype=float), np.asarray(frame, dtype=float)
    if closed:
        par, pts = np.append(par, 1.0), np.vstack([pts, pts[:1]])
        s = np.mod(s, 1.0)
    return np.stack([np.interp(s, par, pts[:, k]) for k in range(pts.shape[1])], axis=1)


def check_frames(frames, *, need_2d: bool) -> np.ndarray:
    """Validate a ``(K, n, d)`` frame set; returns it as a float array."""
    try:
        arr = np.asarray(frames, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"frames must be a numeric (K, n, d) array: {exc}") from None
    if arr.ndim != 3:
        raise InputError(f"frames must be a (K, n, d) array, got shape {arr.shape}")
    k, n, d = arr.shape
    if k < 1:
        raise InputError("there are no frames to export (K = 0)")
    if n < 2:
        raise InputError(f"each frame needs at least 2 points, got {n}")
    if need_2d and d != 2:
        raise InputError(f"images and SVG need 2-D frames; these are {d}-D "
                         "(export .npy or .csv instead)")
    if not np.all(np.isfinite(arr)):
        raise InputError("frames contain NaN or infinite values")
    return arr


def check_params(params, n: int) -> np.ndarray:
    """Validate the ``(n,)`` frame parameters (increasing, in [0, 1])."""
    par = np.asarray(params, dtype=float).reshape(-1)
    if par.shape != (n,):
        raise InputError(f"params must have one value per frame point ({n}), got {par.size}")
    if not np.all(np.isfinite(par)) or np.any(np.diff(par) <= 0) or par[0] < 0 or par[-1] > 1:
        raise InputError("params must increase strictly within [0, 1]")
    return par


def check_size(size) -> tuple[int, int]:
    """Validate an image ``(width, height)`` in pixels."""
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        raise InputError(f"size must be (width, height), got {size!r}") from None
    if not (MIN_SIZE <= w <= MAX_SIZE and MIN_SIZE <= h <= MAX_SIZE):
        raise InputError(f"size must be between {MIN_SIZE} and {MAX_SIZE} pixels a side, "
                         f"got {w}x{h}")
    return w, h
