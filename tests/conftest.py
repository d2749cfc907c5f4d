"""Shared fixtures. Qt runs offscreen: set before any QApplication can exist."""

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
# tests never read or write the user's QSettings
os.environ.setdefault("MORPH_APP_NO_SETTINGS", "1")

import numpy as np
import pytest
from curve_factory import smooth_random_curve


@pytest.fixture
def rng():
    """A fresh, seeded generator per test (no global seeds)."""
    return np.random.default_rng(12345)


@pytest.fixture
def make_curve(rng):
    """``make_curve(n=200, d=2, modes=4, closed=False)`` -> (n, d) smooth random points."""

    def _make(n=200, d=2, modes=4, closed=False):
        return smooth_random_curve(rng, n=n, d=d, modes=modes, closed=closed)

    return _make
