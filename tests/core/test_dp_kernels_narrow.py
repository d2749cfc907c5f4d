"""The straight-line narrow fill (dp.kernels_narrow.fill_narrow, the closed search's lean
solves) against the fused fill and the buffered fill it must equal bit for bit, and against
a plain-Python DP.

Real MPEG-7 outlines (the target turned and re-seeded, as the closed search solves it) and
random curves; the unrolled neighbourhoods (4, 6, 7) and others (the looped and fused
fallbacks); full grids, bands around the optimal path, around a neighbouring seed's shifted
path and around the diagonal, every half-width 0-16 (both block widths, 16 and 32 columns,
the masked stores at the band's edges, blocks pushed left at the grid's right edge); a fill split
over row and column ranges; and the fallbacks to ``fill_uniform`` (a landmark term,
uncontracted sums).
"""

import numpy as np
import pytest
from closed_families import mpeg7_outlines
from test_dp_kernels_block import _fill, _problem, assert_near_reference

import morph_app as ma
from morph_app.core.dp import prepare as dp_prepare
from morph_app.core.dp.band import Band, band_around, band_around_shifted
from morph_app.core.dp.kernels import backtrack, fill_uniform, fill_uniform_buffered
from morph_app.core.dp.kernels_narrow import BLOCK, fill_narrow
from morph_app.core.landmarks import LandmarkTerm
from morph_app.core.sampling import matching_grid, sample_for_matching


def _outline_problem(rng, n, nbhd):
    shapes = mpeg7_outlines()
    c0, c1 = rng.integers(len(shapes), size=2)
    s0, s1 = rng.integers(shapes.shape[1], size=2)
    turn = rng.uniform(0, 2 * np.pi)
    rot = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    target = np.roll(shapes[c1, s1] @ rot.T, int(rng.integers(0, 100)), axis=0)
    grid = matching_grid(n, True)
    src = sample_for_matching(ma.Curve(shapes[c0, s0], closed=True), grid)
    tgt = sample_for_matching(ma.Curve(target, closed=True), grid)
    g = dp_prepare.prepare_grids(src.params, tgt.params, src.q, tgt.q, src.points, tgt.points)
    st = dp_prepare.stencils(nbhd, float(g.t[1] - g.t[0]), float(g.u[1] - g.u[0]))
    return g, st, dp_prepare.prepare_landmarks(None, g, st[0], True)


def _same(g, st, lm, band):
    narrow = _fill(fill_narrow, g, st, lm, band)
    fused = _fill(fill_uniform, g, st, lm, band)
    np.testing.assert_array_equal(narrow[0], fused[0])
    np.testing.assert_array_equal(narrow[1], fused[1])
    buffered = _fill(fill_uniform_buffered, g, st, lm, band)
    np.testing.assert_array_equal(narrow[0], buffered[0])
    np.testing.assert_array_equal(narrow[1], buffered[1])
    return narrow


@pytest.mark.parametrize(("n", "nbhd"), [(50, 4), (100, 6), (100, 7), (200, 7), (64, 5)])
def test_narrow_fill_equals_the_fused_fill_on_real_outlines(n, nbhd):
    rng = np.random.default_rng(10 * n + nbhd)
    for _ in range(2):
        g, st, lm = _outline_problem(rng, n, nbhd)
        full = Band.full(len(g.t), len(g.u))
        H, pred = _same(g, st, lm, full)
        ii, jj = backtrack(pred, st[0])
        path = (g.t[ii], g.u[jj])
        for half in (4, 12, 25):
            _same(g, st, lm, band_around(g.t, g.u, path, half))
            shifted = band_around_shifted(g.t, g.u, path[0], path[1], rng.uniform(-0.1, 0.1),
                                          half)
            _same(g, st, lm, shifted)
            _same(g, st, lm, band_around(g.t, g.u, (np.array([0.0, 1.0]),) * 2, half))
        assert np.isfinite(H[-1, -1])


@pytest.mark.parametrize("nbhd", [6, 7])
def test_narrow_fill_for_every_band_width(nbhd):
    """Straight bands of every half-width 0-16 (runs of 1 to 33 columns: every block of
    16 or 32 columns, the masked stores on either side, a block pushed left at the
    grid's right edge) and a band of more than one block a row."""
    rng = np.random.default_rng(nbhd)
    g, st, lm = _outline_problem(rng, 100, nbhd)
    m, n_cols = len(g.t), len(g.u)
    centre = np.round(np.arange(m) * (n_cols - 1) / (m - 1)).astype(np.int64)
    for half in [*range(17), BLOCK]:
        band = Band(lo=np.maximum(centre - half, 0), hi=np.minimum(centre + half, n_cols - 1))
        H, _ = _same(g, st, lm, band)
        assert np.isfinite(H[-1, -1])


def test_narrow_fill_over_row_and_column_ranges():
    """Filled as rectangles (rows, then the columns of a row range in two parts, as a
    pipelined fill does): the table of one fill."""
    rng = np.random.default_rng(5)
    g, st, lm = _outline_problem(rng, 100, 7)
    band = Band.full(len(g.t), len(g.u))
    ref = _fill(fill_uniform, g, st, lm, band)
    H, pred = dp_prepare.new_tables(g)
    flag = np.zeros(1, dtype=np.uint8)
    args = (g.t, g.u, g.gram, g.a_sum, g.b_sum, st, lm.marks, lm.flags, band.lo, band.hi, True,
            flag, H, pred)
    fill_narrow(*args, 1, 40, 0, len(g.u))
    fill_narrow(*args, 40, len(g.t), 0, 57)
    fill_narrow(*args, 40, len(g.t), 57, len(g.u))
    np.testing.assert_array_equal(H, ref[0])
    np.testing.assert_array_equal(pred, ref[1])


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize(("n", "nbhd", "width"), [(40, 4, 0), (40, 6, 6), (36, 7, 0),
                                                  (30, 3, 0)])
def test_narrow_fill_matches_a_plain_python_dp(closed, n, nbhd, width):
    rng = np.random.default_rng(7 * n + nbhd + closed)
    _, _, g, st, lm = _problem(rng, n, nbhd, closed)
    if width:
        band = band_around(g.t, g.u, (np.linspace(0, 1, 5), np.array([0, .1, .5, .7, 1.])),
                           width)
    else:
        band = Band.full(len(g.t), len(g.u))
    H, pred = _same(g, st, lm, band)
    clear, _ = assert_near_reference(H, pred, g, st, band)
    assert clear.sum() > 0.9 * np.isfinite(H[1:]).sum()


def test_narrow_fill_hands_a_landmark_term_and_exact_sums_to_the_uniform_fill():
    rng = np.random.default_rng(3)
    _, _, g, st, _ = _problem(rng, 60, 6, True)
    term = LandmarkTerm(s0=np.array([0.3]), s1=np.array([0.55]), lam=2.0, circular=True)
    lm = dp_prepare.prepare_landmarks(term, g, st[0], True)
    band = Band.full(len(g.t), len(g.u))
    np.testing.assert_array_equal(_fill(fill_narrow, g, st, lm, band)[0],
                                  _fill(fill_uniform, g, st, lm, band)[0])
    plain = dp_prepare.prepare_landmarks(None, g, st[0], True)
    np.testing.assert_array_equal(_fill(fill_narrow, g, st, plain, band, contract=False)[0],
                                  _fill(fill_uniform, g, st, plain, band, contract=False)[0])
