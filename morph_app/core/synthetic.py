"""Random smooth curves for experiments, tests and benchmarks."""

from __future__ import annotations

import numpy as np

__all__ = ["random_smooth_curve", "random_smooth_function"]


def random_smooth_function(rng: np.random.Generator, d: int = 2, modes: int = 4,
                           closed: bool = False):
    """A random smooth curve as a function ``c(t)`` of its parameter (evaluable anywhere).

    A few Fourier modes with amplitudes decaying like ``k^-1.5``; open curves add a random
    drift. ``c(t)`` maps a ``(m,)`` array to ``(m, d)`` points.
    """
    k = np.arange(1, modes + 1)
    a = rng.normal(size=(modes, d)) / k[:, None] ** 1.5
    b = rng.normal(size=(modes, d)) / k[:, None] ** 1.5
    drift = rng.normal(size=d) * 2.0

    def curve(t):
        t = np.asarray(t, dtype=float)[:, None]
        pts = np.cos(2 * np.pi * k * t) @ a + np.sin(2 * np.pi * k * t) @ b
        return pts if closed else pts + t * drift

    return curve


def random_smooth_curve(rng: np.random.Generator, n: int = 200, d: int = 2, modes: int = 4,
                        closed: bool = False) -> np.ndarray:
    """A random smooth curve: a few Fourier modes with decaying amplitudes.

    Parameters
    ----------
    rng : numpy.random.Generator
    n : int
        Number of points.
    d : int
        Dimension.
    modes : int
        Highest Fourier mode.
    closed : bool
        Periodic (points at k/n) or open (points at k/(n-1), plus a random drift).

    Returns
    -------
    (n, d) array

    Examples
    --------
    >>> import numpy as np
    >>> random_smooth_curve(np.random.default_rng(0), n=50).shape
    (50, 2)
    """
    t = np.linspace(0.0, 1.0, n, endpoint=not closed)
    pts = np.zeros((n, d))
    for k in range(1, modes + 1):
        a = rng.normal(size=d) / k**1.5
        b = rng.normal(size=d) / k**1.5
        pts += np.outer(np.cos(2 * np.pi * k * t), a) + np.outer(np.sin(2 * np.pi * k * t), b)
    if not closed:
        pts += np.outer(t, rng.normal(size=d) * 2.0)
    return pts
