"""The banded DP table (``dp_band_fill.py``): the dense fill's table within the band, bit
for bit; memory that follows the band; a full grid that would not fit is refused."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import morph_app as ma
from morph_app.core.dp import band_fill as dp_band_fill
from morph_app.core.dp.band import Band, band_around
from morph_app.core.dp.band_fill import CELL_BYTES, fill_band_table
from morph_app.core.dp.fill import fill_band
from morph_app.core.dp.kernels import backtrack
from morph_app.core.dp.prepare import (
    new_tables,
    prepare_grids,
    prepare_landmarks,
    stencils,
    step_set,
)
from morph_app.core.dp.solve import solve_dp
from morph_app.core.errors import InputError
from morph_app.core.landmarks import LandmarkKind, LandmarkTerm
from morph_app.core.sampling import matching_grid, sample_for_matching
from morph_app.core.synthetic import random_smooth_curve

TERMS = {
    "none": None,
    "parameter": LandmarkTerm(np.array([0.3, 0.6]), np.array([0.35, 0.5]), lam=2.0),
    "point, symmetric": LandmarkTerm(np.array([0.3]), np.array([0.4]), lam=2.0,
                                     kind=LandmarkKind.POINT, symmetric=True),
}


def _grids(rng, m, n):
    s = sample_for_matching(ma.Curve(random_smooth_curve(rng, m)), matching_grid(m, False))
    t = sample_for_matching(ma.Curve(random_smooth_curve(rng, n)), matching_grid(n, False))
    return prepare_grids(s.params, t.params, s.q, t.q, s.points, t.points)


@pytest.mark.parametrize("term", list(TERMS), ids=list(TERMS))
@pytest.mark.parametrize("shape", [(50, 70), (300, 300), (257, 190)])
@pytest.mark.parametrize("parallel", [False, True])
def test_banded_table_is_the_dense_fill_within_the_band(term, shape, parallel):
    g = _grids(np.random.default_rng(sum(shape)), *shape)
    st = stencils(7, float(g.t[1] - g.t[0]), float(g.u[1] - g.u[0]))
    lm = prepare_landmarks(TERMS[term], g, step_set(7), True)
    guide = (np.array([0.0, 0.5, 1.0]), np.array([0.0, 0.4, 1.0]))
    for band in (Band.full(len(g.t), len(g.u)), band_around(g.t, g.u, guide, 9)):
        H, pred = new_tables(g)
        fill_band(g, st, lm, band, parallel, None, H, pred)
        table = fill_band_table(g, st, lm, band, parallel, None)
        assert np.array_equal(table.dense(), H)       # ∞ outside the band in both
        assert table.cost == H[-1, -1]
        for got, want in zip(table.path(st[0]), backtrack(pred, st[0]), strict=True):
            np.testing.assert_array_equal(got, want)


def test_banded_storage_holds_only_the_band():
    g = _grids(np.random.default_rng(3), 200, 200)
    st = stencils(7, float(g.t[1] - g.t[0]), float(g.u[1] - g.u[0]))
    lm = prepare_landmarks(None, g, step_set(7), True)
    band = band_around(g.t, g.u, (np.array([0.0, 1.0]), np.array([0.0, 1.0])), 10)
    table = fill_band_table(g, st, lm, band, False, None)
    assert table.H.nbytes + table.pred.nbytes == band.cells() * CELL_BYTES
    assert band.cells() < 0.15 * len(g.t) * len(g.u)


def test_the_full_grid_that_would_not_fit_is_refused_in_words(monkeypatch):
    rng = np.random.default_rng(4)
    grid = matching_grid(300, False)
    s = sample_for_matching(ma.Curve(random_smooth_curve(rng, 300)), grid)
    t = sample_for_matching(ma.Curve(random_smooth_curve(rng, 300)), grid)
    monkeypatch.setattr(dp_band_fill, "available_bytes", lambda: 100_000)
    with pytest.raises(InputError, match=r"full DP grid \(exact=True\) needs .* GB"):
        solve_dp(s.params, t.params, s.q, t.q, exact=True)
    monkeypatch.setattr(dp_band_fill, "available_bytes", lambda: None)  # unknown: try
    assert np.isfinite(solve_dp(s.params, t.params, s.q, t.q, exact=True).cost)


_PEAK = """
import json, sys, tracemalloc
import numpy as np
import morph_app as ma
from morph_app.core.synthetic import random_smooth_curve
n = int(sys.argv[1])
rng = np.random.default_rng(5)
a, b = random_smooth_curve(rng, n), random_smooth_curve(rng, n)
ma.match(a[:50], b[:50], n_samples=50)          # kernels loaded before the count starts
tracemalloc.start()
res = ma.match(a, b, n_samples=n)
peak = tracemalloc.get_traced_memory()[1]
print(json.dumps({"peak": peak, "energy": res.energy}))
"""


def test_an_open_match_at_the_largest_size_stays_under_600_mb():
    # NumPy's arrays are traced by tracemalloc: the peak of everything the solve allocated
    out = subprocess.run([sys.executable, "-c", _PEAK, "10000"], capture_output=True,
                         text=True, timeout=900)
    assert out.returncode == 0, out.stderr
    peak = json.loads(out.stdout)["peak"]
    dense = 10_001 ** 2 * CELL_BYTES + 10_000 ** 2 * 8   # the full tables and Gram matrix
    assert peak < 600e6, f"peak {peak / 1e6:.0f} MB"
    assert peak < 0.35 * dense
