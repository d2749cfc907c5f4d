"""Salient points of a curve: curvature extrema at a scale that ignores noise, and corners.

The curve is resampled uniformly in arc length and its coordinates are smoothed by a
Gaussian of width ``σ = scale × length`` before the curvature is taken (curvature scale
space, Mokhtarian & Mackworth): wiggles much shorter than σ average out, features longer
than σ survive. An extremum's *turning* — the angle the tangent turns within ``±3σ`` of it
beyond what its surroundings turn (the curvature above the foot of the peak's prominence) —
measures how salient it is, in radians, whatever the curve's size: a bump on a circle turns
little beyond the circle, a square's corner a quarter turn. A *corner* is an extremum that
turns by more than ``CORNER_TURNING``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.signal import find_peaks

from .curve import Curve
from .errors import InputError
from .options import check_int, check_nonnegative

__all__ = ["SalientPoint", "ScaleSpaceCurvature", "salient_points", "scale_space_curvature",
           "CORNER_TURNING", "MIN_TURNING", "DEFAULT_SCALE"]

DEFAULT_SCALE = 0.01        # σ as a fraction of the curve's length
MIN_TURNING = np.radians(20.0)    # weaker extrema are shading, not features
CORNER_TURNING = np.radians(60.0)
_WINDOW = 3.0               # turning and separation are measured within ±3σ
_BASE_WINDOW = 15.0         # a peak's prominence is measured against its ±15σ surroundings
_MIN_SAMPLES_PER_SIGMA = 4  # the arc-length grid resolves σ at least this finely
_MAX_SAMPLES = 20000


@dataclass(frozen=True)
class SalientPoint:
    """A curvature extremum of a curve.

    Attributes
    ----------
    s : float
        Its reference parameter on the curve as given.
    arc : float
        Its normalized arc length in [0, 1].
    point : (d,) array
        Its position (on the original curve).
    curvature : float
        Curvature of the unit-length curve smoothed at the scale (signed for 2-D curves,
        positive turning left; unsigned in other dimensions).
    turning : float
        Angle in radians the tangent turns within ±3σ of it beyond its surroundings (signed
        like ``curvature``).
    corner : bool
        ``|turning| > CORNER_TURNING``.
    """

    s: float
    arc: float
    point: np.ndarray
    curvature: float
    turning: float
    corner: bool

    @property
    def sign(self) -> int:
        """+1 (convex, turning left), −1 (concave) or 0 (unsigned, d ≠ 2)."""
        return int(np.sign(self.curvature)) if self.point.shape[0] == 2 else 0


@dataclass(frozen=True)
class ScaleSpaceCurvature:
    """Curvature of a curve smoothed at one scale, on a uniform arc-length grid.

    Attributes
    ----------
    arc : (M,) array
        Normalized arc length of the samples.
    curvature : (M,) array
        Curvature of the smoothed, unit-length curve at them.
    speed : (M,) array
        Speed of the smoothed curve (1 where smoothing changes nothing; small where it
        folds a narrow inlet onto itself), so that ``Σ curvature · speed · h`` is turning.
    sigma : float
        Smoothing width as a fraction of the length.
    """

    arc: np.ndarray
    curvature: np.ndarray
    speed: np.ndarray
    sigma: float


def _check_scale(scale) -> float:
    scale = check_nonnegative("scale", scale)
    if not 1e-4 <= scale <= 0.1:
        raise InputError(f"scale must be between 0.0001 and 0.1 of the curve's length, "
                         f"got {scale:g}")
    return scale


def scale_space_curvature(curve: Curve, scale: float = DEFAULT_SCALE) -> ScaleSpaceCurvature:
    """Curvature of ``curve`` smoothed by a Gaussian of width ``scale × length``.

    Parameters
    ----------
    curve : Curve
    scale : float
        σ as a fraction of the curve's length, in [1e-4, 0.1].

    Returns
    -------
    ScaleSpaceCurvature
        On ``M`` samples uniform in arc length (M resolves σ with at least 4 samples).
    """
    scale = _check_scale(scale)
    m = int(min(_MAX_SAMPLES, max(400, np.ceil(_MIN_SAMPLES_PER_SIGMA / scale))))
    uniform = curve.resampled(m)
    pts = uniform.points / curve.length()  # unit length: curvature is scale-free
    h = 1.0 / (m if curve.closed else m - 1)
    sig = scale / h
    mode = "wrap" if curve.closed else "nearest"
    smooth = gaussian_filter1d(pts, sig, axis=0, mode=mode)
    # differences of the smoothed points: scipy's order-2 Gaussian kernel is ~15 % off at
    # a few samples per σ, central differences are accurate to O(h²)
    if curve.closed:
        ahead, behind = np.roll(smooth, -1, axis=0), np.roll(smooth, 1, axis=0)
        d1 = (ahead - behind) / (2 * h)
        d2 = (ahead - 2 * smooth + behind) / h**2
    else:
        d1 = np.gradient(smooth, h, axis=0, edge_order=2)
        d2 = np.gradient(d1, h, axis=0, edge_order=2)
    speed2 = np.maximum(np.sum(d1 * d1, axis=1), 1e-300)
    if pts.shape[1] == 2:
        cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    else:
        dot = np.sum(d1 * d2, axis=1)
        cross = np.sqrt(np.maximum(speed2 * np.sum(d2 * d2, axis=1) - dot * dot, 0.0))
    kappa = cross / speed2**1.5
    arc = np.arange(m) * h
    return ScaleSpaceCurvature(arc=arc, curvature=kappa, speed=np.sqrt(speed2), sigma=scale)


def salient_points(curve: Curve, scale: float = DEFAULT_SCALE,
                   min_turning: float = MIN_TURNING, max_points: int = 64) -> list[SalientPoint]:
    """Curvature extrema of ``curve`` at a noise-robust scale, most salient first.

    An extremum is a peak of κ (or of −κ) at least 3σ from a higher one whose excess
    turning (module docstring) is at least ``min_turning``; on an open curve extrema within
    3σ of an end are left out (the ends are not features: φ fixes them).

    Parameters
    ----------
    curve : Curve
    scale : float
        σ as a fraction of the length, in [1e-4, 0.1] (default 0.01): noise much shorter
        than σ does not move or create extrema.
    min_turning : float
        Weakest turning kept, radians.
    max_points : int
        At most this many points (the most salient).

    Returns
    -------
    list of SalientPoint
        Ordered by ``|turning|``, largest first.

    Examples
    --------
    >>> import numpy as np
    >>> square = Curve([[0, 0], [1, 0], [1, 1], [0, 1]], closed=True)
    >>> pts = salient_points(square)
    >>> len(pts), all(p.corner for p in pts)
    (4, True)
    >>> sorted(round(p.s, 2) for p in pts)
    [0.0, 0.25, 0.5, 0.75]
    """
    if not isinstance(curve, Curve):
        raise InputError(f"salient_points needs a Curve, got {type(curve).__name__}")
    min_turning = check_nonnegative("min_turning", min_turning)
    max_points = check_int("max_points", max_points, 1, 10000)
    ssc = scale_space_curvature(curve, scale)
    kappa, arc = ssc.curvature, ssc.arc
    m = len(kappa)
    h = 1.0 / (m if curve.closed else m - 1)
    half = max(1, int(round(_WINDOW * ssc.sigma / h)))
    reach = max(half + 1, int(round(_BASE_WINDOW * ssc.sigma / h)))
    found: list[tuple[int, float]] = []  # (index, signed excess turning)
    for sign in (1.0, -1.0):
        found.extend((k, sign * t) for k, t in _peaks(sign * kappa, ssc.speed, h, half, reach,
                                                      curve.closed))
    found = [(k, t) for k, t in found if abs(t) >= min_turning]
    found.sort(key=lambda kt: -abs(kt[1]))
    to_param = curve.arclength_map().inverse()
    out = []
    for k, turn in found[:max_points]:
        s = float(to_param(arc[k]))
        if curve.closed:
            s %= 1.0
        out.append(SalientPoint(s=s, arc=float(arc[k]), point=curve.sample([s])[0],
                                curvature=float(kappa[k]), turning=float(turn),
                                corner=bool(abs(turn) > CORNER_TURNING)))
    return out


def _peaks(x: np.ndarray, speed: np.ndarray, h: float, half: int, reach: int,
           closed: bool) -> list[tuple[int, float]]:
    """Maxima of ``x`` (> 0) at least ``half`` samples apart, each with its excess turning.

    The excess turning of a peak is ``Σ max(x − base, 0) · speed · h`` over ``±half``
    samples, with ``base`` the foot of the peak's prominence within ``±reach`` samples
    (never below 0): a bump on a circle turns little beyond the circle itself.
    """
    m = len(x)
    pad = reach + half if closed else 0
    xp = np.concatenate([x[-pad:], x, x[:pad]]) if pad else x
    sp = np.concatenate([speed[-pad:], speed, speed[:pad]]) if pad else speed
    idx, props = find_peaks(xp, height=0.0, distance=half, prominence=0.0,
                            wlen=2 * reach + 1)
    out = []
    seen = set()
    for k, prom in zip(idx, props["prominences"], strict=True):
        if closed:
            if not pad <= k < pad + m:
                continue
        elif k < half or k >= m - half:
            continue  # an open curve's ends are not features
        if (k - pad) % m in seen:
            continue
        seen.add((k - pad) % m)
        base = max(xp[k] - prom, 0.0)
        lo, hi = max(k - half, 0), min(k + half + 1, len(xp))
        excess = float(np.sum(np.maximum(xp[lo:hi] - base, 0.0) * sp[lo:hi]) * h)
        out.append(((k - pad) % m, excess))
    return out
