"""A drawn stroke as a curve: smoothed, then resampled evenly in arc length."""

from __future__ import annotations

import numpy as np

from ...core.curve import Curve

__all__ = ["stroke_to_curve"]


def stroke_to_curve(points, closed: bool, n: int, smoothing: float = 0.01) -> Curve:
    """A drawn stroke as a curve of ``n`` points evenly spaced in arc length.

    Arc length becomes the reference parameter of drawn curves (docs/design.md,
    "Conventions").

    Parameters
    ----------
    points : (M, 2) array_like
        The raw stroke (mouse positions in data coordinates).
    closed : bool
    n : int
        Number of points of the result.
    smoothing : float
        Width of the Gaussian smoothing as a fraction of the stroke length (0: none).

    Returns
    -------
    Curve
        ``n`` points; an open stroke keeps its two end points.

    Raises
    ------
    InputError
        Fewer than two distinct points, or zero length.

    Examples
    --------
    >>> c = stroke_to_curve([(0, 0), (1, 0), (3, 0)], closed=False, n=4, smoothing=0)
    >>> c.points[:, 0].round(6).tolist()
    [0.0, 1.0, 2.0, 3.0]
    """
    from scipy.ndimage import gaussian_filter1d

    raw = Curve(np.asarray(points, dtype=float), closed=closed)
    m = max(4 * int(n), 400)
    dense = raw.resampled(m).points.copy()
    if smoothing > 0:
        sigma = float(smoothing) * m
        mode = "wrap" if closed else "nearest"
        smooth = gaussian_filter1d(dense, sigma, axis=0, mode=mode)
        if not closed:
            smooth[0], smooth[-1] = dense[0], dense[-1]  # a stroke keeps its end points
        dense = smooth
    return Curve(dense, closed=closed).resampled(int(n))
