"""The fused row kernel (dp_kernels_block.row_fused, the default uniform fill without a
landmark term) against the buffered kernel it replaces and against a plain-Python DP.

Random curves, open and closed (closed targets re-seeded, as the closed search rolls them),
full grids and bands, neighbourhoods whose steps have 1 to 19 pieces (every pass of the
kernel: one pass, start + group, middle groups, each remainder count), grids wider than a
tile (a row split over two tile columns) and bands that start inside a tile.
"""

import numpy as np
import pytest
from reference.dp import reference_dp

import morph_app as ma
from morph_app.core.dp import fill as dp_fill
from morph_app.core.dp import prepare as dp_prepare
from morph_app.core.dp.band import Band, band_around
from morph_app.core.dp.kernels import backtrack, fill_uniform, fill_uniform_buffered
from morph_app.core.dp.parallel import fill_uniform_pipelined
from morph_app.core.energy import evaluate_energy
from morph_app.core.sampling import matching_grid, sample_for_matching


def _problem(rng, n, nbhd, closed):
    grid = matching_grid(n, closed)
    p0, p1 = (rng.normal(size=(30, 2)).cumsum(axis=0) for _ in range(2))
    if closed:  # a re-seeded target, as the closed search rolls it
        p1 = np.roll(p1, int(rng.integers(1, 29)), axis=0)
    src = sample_for_matching(ma.Curve(p0, closed=closed), grid)
    tgt = sample_for_matching(ma.Curve(p1, closed=closed), grid)
    g = dp_prepare.prepare_grids(src.params, tgt.params, src.q, tgt.q, src.points, tgt.points)
    st = dp_prepare.stencils(nbhd, float(g.t[1] - g.t[0]), float(g.u[1] - g.u[0]))
    lm = dp_prepare.prepare_landmarks(None, g, st[0], True)
    return src, tgt, g, st, lm


def _fill(kernel, g, st, lm, band, contract=True):
    H, pred = dp_prepare.new_tables(g)
    kernel(g.t, g.u, g.gram, g.a_sum, g.b_sum, st, lm.marks, lm.flags, band.lo, band.hi,
           contract, np.zeros(1, dtype=np.uint8), H, pred, 1, len(g.t), 0, len(g.u))
    return H, pred


def _band(g, rng, width):
    """A band around a wavy monotone guide (rows start and end inside tiles)."""
    gt = np.linspace(0, 1, 9)
    gu = np.concatenate([[0.0], np.sort(rng.uniform(0, 1, 7)), [1.0]])
    return band_around(g.t, g.u, (gt, gu), width)


def reference_fill(g, st, band):
    """The uniform DP in plain Python over the kernel's own inputs: for every cell in the
    band and every step, ``H[k, l] + Δa_sum + Δb_sum + Σ_p w_p · gram[k + α_p, l + β_p]``;
    the least value and its first step (strict ``<``), and the second least value."""
    steps, start, alpha, beta, w = st
    m, n = len(g.t), len(g.u)
    H = np.full((m, n), np.inf)
    H[0, 0] = 0.0
    pred = np.full((m, n), -1)
    gap = np.full((m, n), np.inf)
    for i in range(1, m):
        for j in range(max(band.lo[i], 1), band.hi[i] + 1):
            costs = []
            for s, (a, b) in enumerate(steps):
                k, l = i - a, j - b
                if k < 0 or l < 0 or not np.isfinite(H[k, l]):
                    continue
                piece = sum(w[p] * g.gram[k + alpha[p], l + beta[p]]
                            for p in range(start[s], start[s + 1]))
                costs.append((H[k, l] + (g.a_sum[i] - g.a_sum[k]) + (g.b_sum[j] - g.b_sum[l])
                              + piece, s))
            if costs:
                best = min(c for c, _ in costs)
                H[i, j] = best
                pred[i, j] = next(s for c, s in costs if c == best)
                rest = sorted(c for c, _ in costs)
                gap[i, j] = rest[1] - rest[0] if len(rest) > 1 else np.inf
    return H, pred, gap


def assert_near_reference(H, pred, g, st, band):
    """``H`` within 1e-12 of :func:`reference_fill`'s values (relative to the cells' terms)
    and ``pred`` its steps wherever the two least values are not within rounding of each
    other; returns those cells and the reference's steps."""
    H_ref, pred_ref, gap = reference_fill(g, st, band)
    finite = np.isfinite(H_ref)
    np.testing.assert_array_equal(np.isfinite(H), finite)
    terms = g.a_sum[:, None] + g.b_sum[None, :]
    finite[0, 0] = False
    scale = np.maximum(np.abs(H_ref), terms)[finite]
    assert np.max(np.abs(H[finite] - H_ref[finite]) / scale) < 1e-12
    clear = finite & (gap > 1e-9 * np.maximum(terms, 1.0))
    np.testing.assert_array_equal(pred[clear], pred_ref[clear])
    return clear, pred_ref


def _assert_bitwise(a, b):
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


# -- against the buffered kernel: the same table bit for bit --------------------------------
@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize(("n", "nbhd"), [(40, 2), (60, 7), (300, 7), (140, 10), (90, 13)])
def test_fused_fill_equals_buffered_fill_bit_for_bit(closed, n, nbhd):
    rng = np.random.default_rng(n * nbhd + closed)
    _, _, g, st, lm = _problem(rng, n, nbhd, closed)
    pieces = np.diff(st[1])
    if nbhd >= 10:  # the middle groups' pass and every remainder count are exercised
        assert pieces.max() >= 12 and set(pieces % 4) == {0, 1, 2, 3}
    for band in (Band.full(len(g.t), len(g.u)), _band(g, rng, 4), _band(g, rng, 11)):
        fused = _fill(fill_uniform, g, st, lm, band)
        _assert_bitwise(fused, _fill(fill_uniform_buffered, g, st, lm, band))
        assert np.isfinite(fused[0][-1, -1])


@pytest.mark.parametrize(("n", "nbhd"), [(100, 6), (300, 7)])
def test_fused_fill_equals_buffered_fill_for_every_run_width(n, nbhd):
    """Straight bands of every half-width 0-12: every tail length of the vector loop, run
    as a padded vector (tails over ``LANE_TAIL``) or scalar, padding refused at the grid's
    right edge and (N = 300, a tile column of ``RUN_CELLS``) at the tile's end."""
    rng = np.random.default_rng(n + nbhd)
    _, _, g, st, lm = _problem(rng, n, nbhd, closed=True)
    m, n_cols = len(g.t), len(g.u)
    centre = np.round(np.arange(m) * (n_cols - 1) / (m - 1)).astype(np.int64)
    for half in range(13):
        band = Band(lo=np.maximum(centre - half, 0), hi=np.minimum(centre + half, n_cols - 1))
        fused = _fill(fill_uniform, g, st, lm, band)
        _assert_bitwise(fused, _fill(fill_uniform_buffered, g, st, lm, band))
        assert np.isfinite(fused[0][-1, -1])


def test_fused_fill_on_column_blocks_equals_buffered_fill(monkeypatch):
    """Pipelined over column blocks (three threads, even on one core): blocks start and end
    inside tiles, rows that a step reaches only in part."""
    rng = np.random.default_rng(7)
    _, _, g, st, lm = _problem(rng, 300, 7, True)
    band = Band.full(len(g.t), len(g.u))
    ref = _fill(fill_uniform_buffered, g, st, lm, band)
    H, pred = dp_prepare.new_tables(g)
    args = (g.t, g.u, g.gram, g.a_sum, g.b_sum, st, lm.marks, lm.flags, band.lo, band.hi, True,
            np.zeros(1, dtype=np.uint8), H, pred)
    fill_uniform_pipelined(args, len(g.t), len(g.u), 3)
    _assert_bitwise((H, pred), ref)


@pytest.mark.parametrize("nbhd", [7, 20])
def test_fused_sums_are_the_uncontracted_sums_to_1e_12(nbhd):
    rng = np.random.default_rng(nbhd)
    _, _, g, st, lm = _problem(rng, 260, nbhd, True)
    band = Band.full(len(g.t), len(g.u))
    h_fma, p_fma = _fill(fill_uniform, g, st, lm, band)
    h_ref, p_ref = _fill(fill_uniform, g, st, lm, band, contract=False)  # the buffered path
    finite = np.isfinite(h_ref)
    np.testing.assert_array_equal(finite, np.isfinite(h_fma))
    terms = g.a_sum[:, None] + g.b_sum[None, :]
    finite[0, 0] = False
    scale = np.maximum(np.abs(h_ref), terms)[finite]
    assert np.max(np.abs(h_fma[finite] - h_ref[finite]) / scale) < 1e-12
    steps = st[0]
    np.testing.assert_array_equal(backtrack(p_fma, steps)[0], backtrack(p_ref, steps)[0])
    np.testing.assert_array_equal(backtrack(p_fma, steps)[1], backtrack(p_ref, steps)[1])


# -- against plain Python --------------------------------------------------------------------
@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize(("n", "nbhd", "width"), [(24, 3, 0), (30, 7, 0), (36, 5, 3),
                                                  (28, 10, 5)])
def test_fused_fill_matches_a_plain_python_dp(closed, n, nbhd, width):
    rng = np.random.default_rng(100 * n + nbhd + closed)
    _, _, g, st, lm = _problem(rng, n, nbhd, closed)
    band = Band.full(len(g.t), len(g.u)) if width == 0 else _band(g, rng, width)
    H, pred = _fill(fill_uniform, g, st, lm, band)
    clear, pred_ref = assert_near_reference(H, pred, g, st, band)
    assert clear.sum() > 0.9 * np.isfinite(H[1:]).sum()
    ii, jj = backtrack(pred, st[0])
    assert clear[ii[1:], jj[1:]].all()  # no near-tie on the optimal path: the same path
    ii_ref, jj_ref = backtrack(pred_ref.astype(np.int16), st[0])
    np.testing.assert_array_equal(ii, ii_ref)
    np.testing.assert_array_equal(jj, jj_ref)


@pytest.mark.parametrize("closed", [False, True])
def test_fused_fill_reaches_the_merged_reference_energy(closed):
    """Against the independent reference (pieces integrated by merging the grids,
    reference/dp.py) and the energy evaluator on the path found."""
    rng = np.random.default_rng(3 + closed)
    src, tgt, g, st, lm = _problem(rng, 14, 4, closed)
    H, pred = _fill(fill_uniform, g, st, lm, Band.full(len(g.t), len(g.u)))
    cost, t_ref, u_ref = reference_dp(src, tgt, 4)
    assert H[-1, -1] == pytest.approx(cost, rel=1e-12)
    ii, jj = backtrack(pred, st[0])
    np.testing.assert_array_equal(g.t[ii], t_ref)
    np.testing.assert_array_equal(g.u[jj], u_ref)
    parts = evaluate_energy(src, tgt, ma.Warp(g.t[ii], g.u[jj]))
    assert parts.total == pytest.approx(H[-1, -1], rel=1e-10)


def test_fill_band_runs_the_fused_kernel_without_landmarks():
    """dp_fill.fill_band (the serial entry of solve_dp's dense fills) gives the fused table."""
    rng = np.random.default_rng(11)
    _, _, g, st, lm = _problem(rng, 80, 7, True)
    band = Band.full(len(g.t), len(g.u))
    H, pred = dp_prepare.new_tables(g)
    dp_fill.fill_band(g, st, lm, band, False, None, H, pred)
    _assert_bitwise((H, pred), _fill(fill_uniform_buffered, g, st, lm, band))
