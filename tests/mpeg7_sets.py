"""Real MPEG-7 outlines for the collection tests (../shared/data/mpeg7, see its README).

The distance matrices are computed once per test session (``functools.cache``): several test
modules use the same small subsets.
"""

from __future__ import annotations

import os
from functools import cache
from math import comb
from pathlib import Path

import numpy as np
import pytest

_ROOT = Path(__file__).resolve().parents[1]
_FILE = Path("data") / "mpeg7" / "mpeg7_65x20x100.npz"
#: where the data set is looked for: $MORPH_APP_SHARED, then shared/ in or beside the checkout
_PLACES = [Path(os.environ["MORPH_APP_SHARED"])] if "MORPH_APP_SHARED" in os.environ else []
_PLACES += [_ROOT / "shared", _ROOT.parent / "shared", _ROOT.parent.parent / "shared"]
MPEG7 = next((p / _FILE for p in _PLACES if (p / _FILE).is_file()), _PLACES[-1] / _FILE)
#: grid of the matches: the classes separate already at 32 samples
N_SAMPLES = 32


def outlines() -> np.ndarray:
    """``(65, 20, 100, 2)`` closed outlines (class, shape, point, xy); skips without data."""
    if not MPEG7.is_file():
        pytest.skip(f"MPEG-7 data not found at {MPEG7}")
    return np.load(MPEG7)["curves"]


@cache
def five_by_six():
    """The first 6 shapes of classes 0–4 (30 outlines), their classes and elastic matrix."""
    from morph_app.collections import distance_matrix

    curves = outlines()
    items = [curves[c, s] for c in range(5) for s in range(6)]
    names = [f"class{c}-{s}" for c in range(5) for s in range(6)]
    D = distance_matrix(items, closed=True, n_samples=N_SAMPLES, jobs=2, names=names)
    return items, np.repeat(np.arange(5), 6), D


def adjusted_rand(a, b) -> float:
    """Hubert–Arabie adjusted Rand index of two labellings (contingency-table formula)."""
    a, b = np.asarray(a), np.asarray(b)
    _, ia = np.unique(a, return_inverse=True)
    _, ib = np.unique(b, return_inverse=True)
    table = np.zeros((ia.max() + 1, ib.max() + 1), dtype=int)
    np.add.at(table, (ia, ib), 1)
    index = sum(comb(int(x), 2) for x in table.ravel())
    rows = sum(comb(int(x), 2) for x in table.sum(axis=1))
    cols = sum(comb(int(x), 2) for x in table.sum(axis=0))
    expected = rows * cols / comb(len(a), 2)
    top = 0.5 * (rows + cols)
    return float((index - expected) / (top - expected))
