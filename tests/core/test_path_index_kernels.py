"""The compiled path helpers of the closed search against plain numpy references:
:func:`rotation.path_nodes` (a DP path's vertices as grid indices) and
:func:`dp_band.path_touches_band` (a banded path on the band's edge)."""

import numpy as np
import pytest
from reference.paths import band_reference, path_nodes_reference, path_touches_band_reference

from morph_app.core.dp.band import VECTOR_CELLS, Band, band_around, path_touches_band
from morph_app.core.rotation import path_nodes


def _random_path(rng, m, n):
    """A strictly increasing path of node indices from (0, 0) to (m - 1, n - 1)."""
    k = int(rng.integers(2, min(m, n) + 1))
    rows = np.r_[0, np.sort(rng.choice(np.arange(1, m - 1), k - 2, replace=False)), m - 1]
    cols = np.r_[0, np.sort(rng.choice(np.arange(1, n - 1), k - 2, replace=False)), n - 1]
    return rows.astype(np.int64), cols.astype(np.int64)


@pytest.mark.parametrize("seed", range(40))
def test_path_nodes_matches_the_reference(seed):
    rng = np.random.default_rng(seed)
    m, n = int(rng.integers(4, 40)), int(rng.integers(4, 40))
    t_grid, u_grid = np.linspace(0, 1, m), np.sort(np.r_[0, rng.random(n - 2), 1])
    rows, cols = _random_path(rng, m, n)
    t, u = t_grid[rows].copy(), u_grid[cols].copy()
    case = seed % 4
    if case == 1:  # a vertex between nodes
        t[len(t) // 2] += 1e-9
    elif case == 2 and len(u) > 2:  # not increasing
        u[1] = u[2]
    elif case == 3:  # past the grid's end
        u[-1] = 1.5
    got, want = path_nodes(t_grid, u_grid, t, u), path_nodes_reference(t_grid, u_grid, t, u)
    if want is None:
        assert got is None
    else:
        assert got is not None
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])
    if case == 0:
        assert got is not None and np.array_equal(got[0], rows)


@pytest.mark.parametrize("seed", range(40))
def test_path_touches_band_matches_the_reference(seed):
    rng = np.random.default_rng(100 + seed)
    m, n = int(rng.integers(5, 40)), int(rng.integers(5, 40))
    t, u = np.linspace(0, 1, m), np.linspace(0, 1, n)
    rows, cols = _random_path(rng, m, n)
    guide = (t[rows], np.clip(u[cols] + rng.normal(0, 0.1, len(cols)), 0, 1))
    guide = (guide[0], np.maximum.accumulate(guide[1]))
    band = band_around(t, u, guide, int(rng.integers(0, 4)))
    expected = path_touches_band_reference(rows, cols, band, n)
    assert path_touches_band(rows, cols, band, n) == expected
    assert path_touches_band(rows[:0], cols[:0], band, n)  # no path: the full grid decides


def test_a_path_inside_the_band_does_not_touch_it():
    band = Band(np.zeros(5, dtype=np.int64), np.full(5, 4, dtype=np.int64))
    ii = np.arange(5)
    assert not path_touches_band(ii, ii, band, 5)  # the band is the whole grid
    narrow = Band(np.array([0, 1, 1, 2, 0]), np.array([4, 3, 3, 3, 4]))
    assert path_touches_band(ii, ii, narrow, 5)    # (1, 1) sits on row 1's lower edge


@pytest.mark.parametrize("seed", range(60))
def test_band_around_matches_the_reference(seed):
    rng = np.random.default_rng(300 + seed)
    m, n = int(rng.integers(3, 60)), int(rng.integers(3, 60))
    t = np.linspace(0, 1, m) if seed % 2 else np.sort(np.r_[0, rng.random(m - 2), 1])
    u = np.linspace(0, 1, n)
    if seed % 3 == 0:  # a guide on grid nodes (the DP's paths): centres on whole columns
        rows, cols = _random_path(rng, m, n)
        guide = (t[rows], u[cols])
    else:              # a coarser level's path, clipped and made monotone as the search does
        k = int(rng.integers(2, 12))
        gt = np.r_[0, np.sort(rng.random(k)), 1]
        gu = np.maximum.accumulate(np.clip(np.sort(rng.random(k + 2)) + rng.normal(0, .05),
                                           0, 1))
        guide = (gt, gu)
    width = int(rng.integers(0, 15))
    band = band_around(t, u, guide, width)
    lo, hi = band_reference(t, u, guide, width, VECTOR_CELLS)
    np.testing.assert_array_equal(band.lo, lo)
    np.testing.assert_array_equal(band.hi, hi)
