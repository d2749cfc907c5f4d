"""Shared fixtures. Qt runs offscreen: set before any QApplication can exist."""

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("MORPH_APP_NO_SETTINGS", "1")  # tests never read or write the user's QSettings

import numpy as np
import pytest


@pytest.fixture
def rng():
    """A fresh, seeded generator per test (no global seeds)."""
    return np.random.default_rng(12345)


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


@pytest.fixture
def make_curve(rng):
    """``make_curve(n=200, d=2, modes=4, closed=False)`` -> (n, d) smooth random points."""

    def _make(n=200, d=2, modes=4, closed=False):
        return smooth_random_curve(rng, n=n, d=d, modes=modes, closed=closed)

    return _make
