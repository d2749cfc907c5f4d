"""Random smooth test curves (importable from any test folder)."""

import numpy as np


def smooth_random_curve(rng, n=200, d=2, modes=4, closed=False):
    """A random smooth curve: a few Fourier modes, (n, d) points."""
    t = np.linspace(0.0, 1.0, n, endpoint=not closed)
    pts = np.zeros((n, d))
    for k in range(1, modes + 1):
        a = rng.normal(size=d) / k**1.5
        b = rng.normal(size=d) / k**1.5
        pts += np.outer(np.cos(2 * np.pi * k * t), a) + np.outer(np.sin(2 * np.pi * k * t), b)
    if not closed:
        pts += np.outer(t, rng.normal(size=d) * 2.0)
    return pts
