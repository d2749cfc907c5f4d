"""Shared fixtures. Qt runs offscreen: set before any QApplication can exist."""

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
# tests never read or write the user's QSettings
os.environ.setdefault("MORPH_APP_NO_SETTINGS", "1")

import sys

import numpy as np
import pytest
from curve_factory import smooth_random_curve


def pytest_xdist_auto_num_workers(config):
    """``-n auto``: one worker a core, at most four (each takes up to about 1.7 GB, and the
    kernels each worker compiles on a cold cache are compiled once per worker at worst)."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # macOS, Windows
        cores = os.cpu_count() or 1
    return max(1, min(cores, 4))


@pytest.fixture(autouse=True)
def _collect_on_the_main_thread():
    """Once a window exists, Python collects only on the UI thread, from its timer (see
    morph_app/gui/common/heap.py); tests that run no event loop get the same collections here."""
    yield
    heap = sys.modules.get("morph_app.gui.common.heap")
    if heap is not None:
        heap.collect_if_due()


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
