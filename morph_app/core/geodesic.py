"""Geodesics between matched open curves (paper eq. 9) with position, size and rotation.

The shape part is ``c(τ) = Q⁻¹((1 − τ) q0 + τ · O (q1 ⋆ φ))`` on the unit-length curves; each
frame is then rescaled to the interpolated length, rotated by the interpolated rotation and
placed at the interpolated centroid, so a morph between a small and a large shape grows
smoothly and the end frames are the inputs at their real positions and sizes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .curve import Sampled
from .errors import InputError
from .rotation import rotation_power
from .srv import srv_inverse, srv_transform
from .warp import Warp

__all__ = ["Placement", "placement_of", "place_frames", "OpenGeodesic"]


@dataclass(frozen=True)
class Placement:
    """Where a unit-length, centred shape sits in the user's coordinates."""

    centroid: np.ndarray
    length: float


def _polyline_length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def _centroid(points: np.ndarray) -> np.ndarray:
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    if seg.sum() <= 0:
        return points.mean(axis=0)
    mids = 0.5 * (points[1:] + points[:-1])
    return (mids * seg[:, None]).sum(axis=0) / seg.sum()


def placement_of(points: np.ndarray) -> Placement:
    """Arc-length centroid and length of a polyline (first to last node)."""
    return Placement(centroid=_centroid(points), length=_polyline_length(points))


def normalized_shape(points: np.ndarray) -> np.ndarray:
    """Centre at the arc-length centroid and scale to unit length."""
    length = _polyline_length(points)
    return (points - _centroid(points)) / (length if length > 0 else 1.0)


def place_frames(shapes: np.ndarray, taus: np.ndarray, start: Placement, end: Placement,
                 rotation_back: np.ndarray) -> np.ndarray:
    """Put normalized shapes ``(K, P, d)`` into user coordinates along ``taus``.

    ``rotation_back`` is the rotation taking the aligned target back to its real
    orientation (``Oᵀ``); it is reached along the geodesic of SO(d).
    """
    out = np.empty_like(shapes)
    for k, tau in enumerate(taus):
        rot = rotation_power(rotation_back, tau)
        length = (1.0 - tau) * start.length + tau * end.length
        centre = (1.0 - tau) * start.centroid + tau * end.centroid
        out[k] = normalized_shape(shapes[k]) @ rot.T * length + centre
    return out


class OpenGeodesic:
    """Frames of the geodesic between a source and the matched, aligned target.

    Parameters
    ----------
    source, target : Curve or Sampled
        The curves as the user gave them.
    warp : Warp
        φ with ``target ∘ φ ≈ source``.
    rotation : (d, d) array
        ``O`` applied to the target in the functional.
    frame_params : (n,) array
        Source reference parameters at which every frame is sampled.
    """

    def __init__(self, source: Sampled, target: Sampled, warp: Warp, rotation: np.ndarray,
                 frame_params: np.ndarray):
        self.frame_params = np.asarray(frame_params, dtype=float)
        p0 = source.sample(self.frame_params)
        p1 = target.sample(warp(self.frame_params))
        self._start = placement_of(p0)
        self._end = placement_of(p1)
        self._rotation = np.asarray(rotation, dtype=float)
        self._q0 = srv_transform(normalized_shape(p0), self.frame_params)
        aligned = normalized_shape(p1) @ self._rotation.T
        self._q1 = srv_transform(aligned, self.frame_params)

    @property
    def endpoint_srvs(self) -> tuple[np.ndarray, np.ndarray]:
        """SRVs of the unit-length source and aligned target on the frame grid."""
        return self._q0, self._q1

    def shapes(self, taus: np.ndarray) -> np.ndarray:
        """Unit-length shapes along eq. 9 at times ``taus``, (K, n, d)."""
        return np.stack([srv_inverse((1.0 - tau) * self._q0 + tau * self._q1,
                                     self.frame_params) for tau in taus])

    def frames(self, n_frames: int) -> np.ndarray:
        """``(n_frames, n, d)`` frames from the source to ``target ∘ φ``, in user coordinates."""
        n_frames = int(n_frames)
        if n_frames < 2:
            raise InputError(f"a path needs at least 2 frames, got {n_frames}")
        return self.frames_at(np.linspace(0.0, 1.0, n_frames))

    def frames_at(self, taus: np.ndarray) -> np.ndarray:
        """``(K, n, d)`` frames at path times ``taus`` in [0, 1], in user coordinates."""
        taus = np.asarray(taus, dtype=float).reshape(-1)
        return place_frames(self.shapes(taus), taus, self._start, self._end,
                            self._rotation.T)
