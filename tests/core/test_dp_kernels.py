"""Every DP kernel path against a plain-Python reference DP and a brute force.

Paths: uniform grids (serial, pipelined over column blocks, banded), the general kernel
(non-uniform grids, hard landmarks), each with parameter- and point-kind landmark terms, one-
sided and symmetric; and the contracted (FMA) piece sums against the uncontracted ones.
"""


import numpy as np
import pytest
from reference.dp import all_paths, reference_dp

import morph_app as ma
from morph_app.core.dp import fill as dp_fill
from morph_app.core.dp import parallel as dp_parallel
from morph_app.core.dp import prepare as dp_prepare
from morph_app.core.dp.band import Band
from morph_app.core.dp.kernels import backtrack
from morph_app.core.dp.solve import solve_dp, step_set
from morph_app.core.energy import evaluate_energy
from morph_app.core.landmarks import LandmarkKind, LandmarkTerm
from morph_app.core.sampling import matching_grid, sample_for_matching


# -- problems --------------------------------------------------------------------------------
def _uniform(make_curve, n):
    g = matching_grid(n, False)
    return (sample_for_matching(ma.Curve(make_curve(n=40)), g),
            sample_for_matching(ma.Curve(make_curve(n=40)), g))


def _nonuniform(make_curve, rng, n):
    def grid():
        h = rng.uniform(0.4, 1.6, n - 1)
        return np.concatenate([[0.0], np.cumsum(h) / np.sum(h)])

    return (sample_for_matching(ma.Curve(make_curve(n=40)), grid()),
            sample_for_matching(ma.Curve(make_curve(n=40)), grid()))


TERMS = {
    "none": None,
    "parameter": dict(kind=LandmarkKind.PARAMETER, symmetric=False),
    "parameter-symmetric": dict(kind=LandmarkKind.PARAMETER, symmetric=True),
    "point": dict(kind=LandmarkKind.POINT, symmetric=False),
    "point-symmetric": dict(kind=LandmarkKind.POINT, symmetric=True),
}


def _term(name, s0=(0.3, 0.71), s1=(0.55, 0.8), lam=5.0):
    spec = TERMS[name]
    if spec is None:
        return None
    return LandmarkTerm(s0=np.array(s0), s1=np.array(s1), lam=lam, **spec)


def _solve(src, tgt, nbhd, term, **kw):
    return solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=nbhd, landmarks=term,
                    p0=src.points, p1=tgt.points, **kw)


def _assert_same(res, ref, src, tgt, term):
    cost, t_ref, u_ref = ref
    assert res.cost == pytest.approx(cost, rel=1e-10, abs=1e-12)
    np.testing.assert_allclose(res.t, t_ref, rtol=0, atol=1e-15)
    np.testing.assert_allclose(res.u, u_ref, rtol=0, atol=1e-15)
    parts = evaluate_energy(src, tgt, ma.Warp(res.t, res.u), landmarks=term)
    assert parts.total == pytest.approx(res.cost, rel=1e-10)


# -- uniform grids ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", list(TERMS))
def test_uniform_kernel_matches_reference(make_curve, name):
    src, tgt = _uniform(make_curve, 15)
    term = _term(name)
    ref = reference_dp(src, tgt, 4, term)
    _assert_same(_solve(src, tgt, 4, term, parallel=False), ref, src, tgt, term)
    _assert_same(_solve(src, tgt, 4, term, parallel=True), ref, src, tgt, term)


@pytest.mark.parametrize("name", ["none", "point-symmetric"])
def test_banded_uniform_kernel_matches_reference(make_curve, name):
    src, tgt = _uniform(make_curve, 17)
    term = _term(name)
    ref = reference_dp(src, tgt, 3, term)
    res = _solve(src, tgt, 3, term, guide=(ref[1], ref[2]), band=2)
    _assert_same(res, ref, src, tgt, term)


def test_landmark_at_the_start_is_taken_by_the_first_piece(make_curve):
    src, tgt = _uniform(make_curve, 13)
    term = LandmarkTerm(s0=np.array([0.0, 0.5]), s1=np.array([0.2, 0.0]), lam=3.0,
                        symmetric=True)
    _assert_same(_solve(src, tgt, 3, term), reference_dp(src, tgt, 3, term), src, tgt, term)


@pytest.mark.parametrize("name", ["none", "point-symmetric"])
def test_pipelined_fill_matches_reference(make_curve, monkeypatch, name):
    monkeypatch.setattr(dp_fill, "workers", lambda: 3)
    monkeypatch.setattr(dp_parallel, "MIN_BLOCK_COLS", 4)
    src, tgt = _uniform(make_curve, 15)
    term = _term(name)
    _assert_same(_solve(src, tgt, 4, term, parallel=True), reference_dp(src, tgt, 4, term),
                 src, tgt, term)


@pytest.mark.parametrize("name", ["none", "parameter-symmetric", "point"])
def test_pipelined_fill_equals_serial_fill(make_curve, monkeypatch, name):
    """Three column blocks on threads (even on one core) give the serial tables exactly."""
    src, tgt = _uniform(make_curve, 300)
    term = _term(name)
    serial = _solve(src, tgt, 5, term, parallel=False, exact=True)
    monkeypatch.setattr(dp_fill, "workers", lambda: 3)
    piped = _solve(src, tgt, 5, term, parallel=True, exact=True)
    assert piped.cost == serial.cost
    np.testing.assert_array_equal(piped.u, serial.u)
    np.testing.assert_array_equal(piped.t, serial.t)


# -- general kernel: non-uniform grids, hard landmarks ---------------------------------------
@pytest.mark.parametrize("name", ["none", "parameter", "point-symmetric"])
def test_nonuniform_kernel_matches_reference(make_curve, rng, name):
    src, tgt = _nonuniform(make_curve, rng, 14)
    term = _term(name)
    _assert_same(_solve(src, tgt, 4, term), reference_dp(src, tgt, 4, term), src, tgt, term)


@pytest.mark.parametrize("name", ["none", "parameter-symmetric", "point"])
def test_hard_landmark_kernel_matches_reference(make_curve, name):
    hard = np.array([[0.33, 0.61], [0.7, 0.77]])
    src = sample_for_matching(ma.Curve(make_curve(n=40)), matching_grid(14, False, hard[:, 0]))
    tgt = sample_for_matching(ma.Curve(make_curve(n=40)), matching_grid(14, False, hard[:, 1]))
    forced = [(int(np.argmin(abs(src.params - a))), int(np.argmin(abs(tgt.params - b))))
              for a, b in hard]
    term = _term(name, s0=(0.5,), s1=(0.2,))
    ref = reference_dp(src, tgt, 4, term, forced)
    res = _solve(src, tgt, 4, term, hard_pairs=hard)
    _assert_same(res, ref, src, tgt, term)
    assert set(zip(res.t, res.u, strict=True)) >= {tuple(p) for p in hard}


@pytest.mark.parametrize("grids", ["uniform", "nonuniform"])
def test_dp_equals_brute_force_with_point_symmetric_term(make_curve, rng, grids):
    src, tgt = (_uniform(make_curve, 8) if grids == "uniform"
                else _nonuniform(make_curve, rng, 8))
    term = _term("point-symmetric", s0=(0.5,), s1=(0.35,), lam=2.0)
    best = min(evaluate_energy(src, tgt, ma.Warp(src.params[p[:, 0]], tgt.params[p[:, 1]]),
                               landmarks=term).total
               for p in all_paths(8, 8, [tuple(s) for s in step_set(3)]))
    assert _solve(src, tgt, 3, term).cost == pytest.approx(best, rel=1e-10)


# -- contraction -----------------------------------------------------------------------------
@pytest.mark.parametrize("nbhd", [7, 20])
def test_contracted_sums_change_the_table_by_less_than_1e_12(make_curve, nbhd):
    src, tgt = _uniform(make_curve, 260)
    g = dp_prepare.prepare_grids(src.params, tgt.params, src.q, tgt.q, src.points, tgt.points)
    steps = step_set(nbhd)
    stencil = dp_prepare.stencils(nbhd, float(g.t[1] - g.t[0]), float(g.u[1] - g.u[0]))
    lm = dp_prepare.prepare_landmarks(_term("parameter-symmetric"), g, steps, True)
    tables = []
    for contract in (True, False):
        H, pred = dp_prepare.new_tables(g)
        dp_fill.fill_band(g, stencil, lm, Band.full(len(g.t), len(g.u)), False, None, H, pred,
                          contract=contract)
        tables.append((H, pred))
    (h_fma, p_fma), (h_ref, p_ref) = tables
    finite = np.isfinite(h_ref)
    np.testing.assert_array_equal(finite, np.isfinite(h_fma))
    # relative to the size of the terms summed (H itself can cancel to nearly 0)
    terms = g.a_sum[:, None] + g.b_sum[None, :]
    finite[0, 0] = False  # the start, 0 by definition
    scale = np.maximum(np.abs(h_ref), terms)[finite]
    err = np.max(np.abs(h_fma[finite] - h_ref[finite]) / scale)
    assert err < 1e-12
    np.testing.assert_array_equal(backtrack(p_fma, steps)[1], backtrack(p_ref, steps)[1])
