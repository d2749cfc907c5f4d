"""Every DP kernel path against a plain-Python reference DP and a brute force.

Paths: uniform grids (serial, pipelined over column blocks, banded), the general kernel
(non-uniform grids, hard landmarks), each with parameter- and point-kind landmark terms, one-
sided and symmetric; and the contracted (FMA) piece sums against the uncontracted ones.
"""

import itertools
from math import gcd

import numpy as np
import pytest

import morph_app as ma
from morph_app.core import dp_fill, dp_parallel, dp_prepare
from morph_app.core.dp import solve_dp, step_set
from morph_app.core.dp_band import Band
from morph_app.core.dp_kernels import backtrack
from morph_app.core.energy import evaluate_energy
from morph_app.core.landmarks import LandmarkKind, LandmarkTerm
from morph_app.core.sampling import matching_grid, sample_for_matching


# -- the reference: plain merging, plain loops -----------------------------------------------
def _at(params, pts, s):
    return np.array([np.interp(s, params, pts[:, c]) for c in range(pts.shape[1])])


def _elastic_piece(src, tgt, k, l, i, j):
    t, u = src.params, tgt.params
    slope = (u[j] - u[l]) / (t[i] - t[k])
    pts = sorted(set(t[k:i + 1]) | {t[k] + (x - u[l]) / slope for x in u[l:j + 1]})
    cost = 0.0
    for a, b in itertools.pairwise(pts):
        if b - a <= 1e-15:
            continue
        mid = 0.5 * (a + b)
        q0 = src.q[min(np.searchsorted(t, mid, side="right") - 1, len(src.q) - 1)]
        um = u[l] + slope * (mid - t[k])
        q1 = tgt.q[min(np.searchsorted(u, um, side="right") - 1, len(tgt.q) - 1)]
        cost += (b - a) * np.sum((q0 - np.sqrt(slope) * q1) ** 2)
    return cost


def _landmark_piece(src, tgt, k, l, i, j, term):
    """λ times the squared distances of the pairs this piece decides (eq. 28)."""
    t, u = src.params, tgt.params
    slope = (u[j] - u[l]) / (t[i] - t[k])
    point = term.kind is LandmarkKind.POINT
    cost = 0.0
    for s0, s1 in zip(term.s0, term.s1, strict=True):
        if t[k] < s0 <= t[i] or (k == 0 and s0 <= t[0]):
            ph = u[l] + slope * (s0 - t[k])
            r = (_at(u, tgt.points, ph) - _at(u, tgt.points, s1)) if point else ph - s1
            cost += term.lam * np.sum(np.square(r))
        if term.symmetric and (u[l] < s1 <= u[j] or (l == 0 and s1 <= u[0])):
            back = t[k] + (s1 - u[l]) / slope
            r = (_at(t, src.points, back) - _at(t, src.points, s0)) if point else back - s0
            cost += term.lam * np.sum(np.square(r))
    return cost


def _reference_dp(src, tgt, nbhd, term=None, forced=()):
    """Least cost and path; ``forced`` node pairs ``(r, c)`` must be vertices, and no piece
    may jump over a forced row or column."""
    m, n = len(src.params), len(tgt.params)
    rows = {r: c for r, c in forced}
    cols = {c: r for r, c in forced}
    steps = [(a, b) for a in range(1, nbhd + 1) for b in range(1, nbhd + 1) if gcd(a, b) == 1]
    H = np.full((m, n), np.inf)
    H[0, 0] = 0.0
    pred = {}
    for i in range(1, m):
        for j in range(1, n):
            if rows.get(i, j) != j or cols.get(j, i) != i:
                continue
            for a, b in steps:
                k, l = i - a, j - b
                if k < 0 or l < 0 or not np.isfinite(H[k, l]):
                    continue
                if any(k < r < i for r in rows) or any(l < c < j for c in cols):
                    continue
                c = H[k, l] + _elastic_piece(src, tgt, k, l, i, j)
                if term is not None:
                    c += _landmark_piece(src, tgt, k, l, i, j, term)
                if c < H[i, j]:
                    H[i, j] = c
                    pred[i, j] = (k, l)
    path = [(m - 1, n - 1)]
    while path[-1] != (0, 0):
        path.append(pred[path[-1]])
    path = np.array(path[::-1])
    return H[-1, -1], src.params[path[:, 0]], tgt.params[path[:, 1]]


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
    ref = _reference_dp(src, tgt, 4, term)
    _assert_same(_solve(src, tgt, 4, term, parallel=False), ref, src, tgt, term)
    _assert_same(_solve(src, tgt, 4, term, parallel=True), ref, src, tgt, term)


@pytest.mark.parametrize("name", ["none", "point-symmetric"])
def test_banded_uniform_kernel_matches_reference(make_curve, name):
    src, tgt = _uniform(make_curve, 17)
    term = _term(name)
    ref = _reference_dp(src, tgt, 3, term)
    res = _solve(src, tgt, 3, term, guide=(ref[1], ref[2]), band=2)
    _assert_same(res, ref, src, tgt, term)


def test_landmark_at_the_start_is_taken_by_the_first_piece(make_curve):
    src, tgt = _uniform(make_curve, 13)
    term = LandmarkTerm(s0=np.array([0.0, 0.5]), s1=np.array([0.2, 0.0]), lam=3.0,
                        symmetric=True)
    _assert_same(_solve(src, tgt, 3, term), _reference_dp(src, tgt, 3, term), src, tgt, term)


@pytest.mark.parametrize("name", ["none", "point-symmetric"])
def test_pipelined_fill_matches_reference(make_curve, monkeypatch, name):
    monkeypatch.setattr(dp_fill, "workers", lambda: 3)
    monkeypatch.setattr(dp_parallel, "MIN_BLOCK_COLS", 4)
    src, tgt = _uniform(make_curve, 15)
    term = _term(name)
    _assert_same(_solve(src, tgt, 4, term, parallel=True), _reference_dp(src, tgt, 4, term),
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
    _assert_same(_solve(src, tgt, 4, term), _reference_dp(src, tgt, 4, term), src, tgt, term)


@pytest.mark.parametrize("name", ["none", "parameter-symmetric", "point"])
def test_hard_landmark_kernel_matches_reference(make_curve, name):
    hard = np.array([[0.33, 0.61], [0.7, 0.77]])
    src = sample_for_matching(ma.Curve(make_curve(n=40)), matching_grid(14, False, hard[:, 0]))
    tgt = sample_for_matching(ma.Curve(make_curve(n=40)), matching_grid(14, False, hard[:, 1]))
    forced = [(int(np.argmin(abs(src.params - a))), int(np.argmin(abs(tgt.params - b))))
              for a, b in hard]
    term = _term(name, s0=(0.5,), s1=(0.2,))
    ref = _reference_dp(src, tgt, 4, term, forced)
    res = _solve(src, tgt, 4, term, hard_pairs=hard)
    _assert_same(res, ref, src, tgt, term)
    assert set(zip(res.t, res.u, strict=True)) >= {tuple(p) for p in hard}


def _all_paths(m, n, steps):
    out = []

    def walk(i, j, acc):
        if (i, j) == (m - 1, n - 1):
            out.append(np.array(acc))
            return
        for a, b in steps:
            if i + a < m and j + b < n:
                acc.append((i + a, j + b))
                walk(i + a, j + b, acc)
                acc.pop()

    walk(0, 0, [(0, 0)])
    return out


@pytest.mark.parametrize("grids", ["uniform", "nonuniform"])
def test_dp_equals_brute_force_with_point_symmetric_term(make_curve, rng, grids):
    src, tgt = (_uniform(make_curve, 8) if grids == "uniform"
                else _nonuniform(make_curve, rng, 8))
    term = _term("point-symmetric", s0=(0.5,), s1=(0.35,), lam=2.0)
    best = min(evaluate_energy(src, tgt, ma.Warp(src.params[p[:, 0]], tgt.params[p[:, 1]]),
                               landmarks=term).total
               for p in _all_paths(8, 8, [tuple(s) for s in step_set(3)]))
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
