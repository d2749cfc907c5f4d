"""The guided band in one compiled pass against the numpy construction it replaces."""

import numpy as np
import pytest

from morph_app.core.dp.band import band_around, band_around_shifted


@pytest.mark.parametrize("shift", [-0.3, -0.02, 0.0, 0.013, 0.25, 0.49])
@pytest.mark.parametrize("width", [1, 5, 12])
def test_shifted_band_is_the_band_around_the_shifted_guide(shift, width):
    rng = np.random.default_rng(int(1000 * abs(shift)) + width)
    t = np.linspace(0.0, 1.0, 101)
    u = np.linspace(0.0, 1.0, 101)
    gt = np.unique(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 30)]))
    gu = np.unique(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 30)]))
    # the closed search's re-expression of a neighbouring seed's warp: shifted, clipped to
    # the grid and made non-decreasing again
    ref = band_around(t, u, (gt, np.maximum.accumulate(np.clip(gu + shift, 0.0, 1.0))), width)
    got = band_around_shifted(t, u, gt, gu, shift, width)
    np.testing.assert_array_equal(got.lo, ref.lo)
    np.testing.assert_array_equal(got.hi, ref.hi)
    # and the shift moved the band where it is not clipped: the test can fail
    if shift != 0.0:
        plain = band_around(t, u, (gt, gu), width)
        assert not np.array_equal(plain.lo, got.lo)
