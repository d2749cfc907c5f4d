"""The lean DP entry of the closed search is solve_dp itself, prepared once."""

import numpy as np
import pytest

import morph_app as ma
from morph_app.core.dp.lean import LeanDP
from morph_app.core.dp.solve import solve_dp
from morph_app.core.energy import evaluate_energy
from morph_app.core.landmarks import LandmarkKind, LandmarkTerm
from morph_app.core.rotation import optimal_rotation, path_rotation, path_rotations
from morph_app.core.sampling import matching_grid, sample_for_matching
from morph_app.core.warp import Warp


def _pair(rng, n, closed=True):
    c0 = ma.Curve(rng.normal(size=(30, 2)).cumsum(axis=0), closed=closed)
    c1 = ma.Curve(rng.normal(size=(30, 2)).cumsum(axis=0), closed=closed)
    grid = matching_grid(n, closed)
    return sample_for_matching(c0, grid), sample_for_matching(c1, grid)


TERMS = {
    "none": None,
    "parameter": dict(kind=LandmarkKind.PARAMETER, symmetric=False),
    "point": dict(kind=LandmarkKind.POINT, symmetric=False),
    "symmetric": dict(kind=LandmarkKind.PARAMETER, symmetric=True),
}


@pytest.mark.parametrize("terms", list(TERMS))
@pytest.mark.parametrize("n", [32, 100])
def test_lean_equals_solve_dp(terms, n):
    rng = np.random.default_rng(n + len(terms))
    src, tgt = _pair(rng, n)
    lean = LeanDP(src.params, src.q, src.points, tgt.params, 7)
    for k in range(3):      # the buffers are reused: every solve is fresh
        rot = np.array([[np.cos(k), -np.sin(k)], [np.sin(k), np.cos(k)]])
        q1 = tgt.q @ rot.T
        term = None
        if TERMS[terms] is not None:
            term = LandmarkTerm(s0=rng.uniform(0, 1, 3), s1=rng.uniform(0, 1, 3), lam=5.0,
                                circular=True, **TERMS[terms])
        ref = solve_dp(src.params, tgt.params, src.q, q1, landmarks=term, p0=src.points,
                       p1=tgt.points)
        got = lean.solve(q1, tgt.points, term=term)
        assert got.cost == ref.cost
        np.testing.assert_array_equal(got.t, ref.t)
        np.testing.assert_array_equal(got.u, ref.u)
        # and the cost is the functional's value (the independent evaluator)
        parts = evaluate_energy(src, tgt, Warp(got.t, got.u), rotation=rot, landmarks=term)
        assert abs(parts.total - got.cost) < 1e-9


@pytest.mark.parametrize("width", [1, 3, 12])
def test_lean_band_and_its_fallback_equal_solve_dp(width):
    rng = np.random.default_rng(width)
    src, tgt = _pair(rng, 100)
    lean = LeanDP(src.params, src.q, src.points, tgt.params, 7)
    guide = (np.array([0.0, 1.0]), np.array([0.0, 1.0]))   # a poor guide: the band binds
    ref = solve_dp(src.params, tgt.params, src.q, tgt.q, p0=src.points, p1=tgt.points,
                   guide=guide, band=width)
    got = lean.solve(tgt.q, tgt.points, guide=guide, band=width)
    assert got.cost == ref.cost and got.band_bound == ref.band_bound
    np.testing.assert_array_equal(got.u, ref.u)
    full = lean.solve(tgt.q, tgt.points, exact=True)
    assert got.cost >= full.cost - 1e-12
    if got.band_bound:
        assert got.cost == full.cost


def test_lean_hands_coarse_to_fine_grids_to_solve_dp():
    # unguided grids of the coarse-to-fine size take solve_dp's path (same answer)
    rng = np.random.default_rng(5)
    src, tgt = _pair(rng, 400, closed=False)
    lean = LeanDP(src.params, src.q, src.points, tgt.params, 3)
    ref = solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=3, p0=src.points,
                   p1=tgt.points)
    assert lean.solve(tgt.q, tgt.points).cost == ref.cost


def test_lean_refuses_non_uniform_grids():
    rng = np.random.default_rng(2)
    src, tgt = _pair(rng, 20)
    with pytest.raises(ma.core.errors.InternalError):
        LeanDP(src.params ** 2, src.q, src.points, tgt.params, 7)


def test_path_rotation_equals_optimal_rotation():
    rng = np.random.default_rng(11)
    for n, m in [(24, 40), (64, 64), (100, 33)]:
        src, _ = _pair(rng, n)
        _, tgt = _pair(rng, m)
        res = solve_dp(src.params, tgt.params, src.q, tgt.q)
        ref = optimal_rotation(src, tgt, Warp(res.t, res.u))
        np.testing.assert_allclose(path_rotation(src, tgt, res.t, res.u), ref, atol=1e-12)
    # off-grid vertices fall back to the general integral
    t = np.array([0.0, 0.3, 1.0])
    u = np.array([0.0, 0.55, 1.0])
    np.testing.assert_allclose(path_rotation(src, tgt, t, u),
                               optimal_rotation(src, tgt, Warp(t, u)), atol=1e-12)


@pytest.mark.parametrize("terms", list(TERMS))
def test_solve_many_equals_one_by_one(terms, monkeypatch):
    rng = np.random.default_rng(40 + len(terms))
    src, tgt = _pair(rng, 32)
    lean = LeanDP(src.params, src.q, src.points, tgt.params, 5)
    s0 = rng.uniform(0, 1, 2)
    q1s, p1s, batch_terms = [], [], []
    for _ in range(7):
        _, other = _pair(rng, 32)
        q1s.append(other.q)
        p1s.append(other.points)
        if TERMS[terms] is not None:
            batch_terms.append(LandmarkTerm(s0=s0, s1=rng.uniform(0, 1, 2), lam=3.0,
                                            circular=True, **TERMS[terms]))
    batch_terms = batch_terms or None
    # small chunks too: the batch is cut by work, each chunk one kernel call
    for limit in (None, 3 * lean.full.cells() * lean.piece_work):
        if limit is not None:
            monkeypatch.setattr("morph_app.core.dp.lean.LEAN_MAX_WORK", limit)
        many = lean.solve_many(np.array(q1s), np.array(p1s), terms=batch_terms)
        for k, got in enumerate(many):
            term = None if batch_terms is None else batch_terms[k]
            ref = solve_dp(src.params, tgt.params, src.q, q1s[k], neighborhood=5,
                           landmarks=term, p0=src.points, p1=p1s[k])
            assert got.cost == ref.cost
            np.testing.assert_array_equal(got.u, ref.u)
            np.testing.assert_array_equal(got.t, ref.t)


def test_solve_many_honours_a_set_event():
    import threading

    rng = np.random.default_rng(3)
    src, tgt = _pair(rng, 32)
    lean = LeanDP(src.params, src.q, src.points, tgt.params, 7)
    event = threading.Event()
    event.set()
    with pytest.raises(ma.core.errors.Cancelled):
        lean.solve_many(tgt.q[None], tgt.points[None], cancel=event)


def test_path_rotations_equal_one_by_one():
    rng = np.random.default_rng(17)
    src, _ = _pair(rng, 40)
    targets, paths = [], []
    for _ in range(5):
        _, tgt = _pair(rng, 40)
        res = solve_dp(src.params, tgt.params, src.q, tgt.q)
        targets.append(tgt)
        paths.append((res.t, res.u))
    many = path_rotations(src, targets, paths)
    for tgt, (t, u), got in zip(targets, paths, many, strict=True):
        np.testing.assert_array_equal(got, path_rotation(src, tgt, t, u))


@pytest.mark.parametrize("steps", [3, 6, 7])
def test_lean_with_other_steps_equals_a_fresh_one(steps):
    """A LeanDP made from another one's grids and sums (``with_steps``) solves as one made
    afresh with those steps: the same costs and paths, banded and on the full grid, and the
    tables of each its own."""
    rng = np.random.default_rng(steps)
    src, tgt = _pair(rng, 100)
    first = LeanDP(src.params, src.q, src.points, tgt.params, 7)
    shared = first.with_steps(steps)
    fresh = LeanDP(src.params, src.q, src.points, tgt.params, steps)
    assert shared.neighborhood == steps and len(shared.steps) == len(fresh.steps)
    guide = (np.array([0.0, 0.4, 1.0]), np.array([0.0, 0.55, 1.0]))
    for kw in (dict(), dict(guide=guide, band=6)):
        got, ref = shared.solve(tgt.q, tgt.points, **kw), fresh.solve(tgt.q, tgt.points, **kw)
        assert got.cost == ref.cost
        np.testing.assert_array_equal(got.t, ref.t)
        np.testing.assert_array_equal(got.u, ref.u)
    assert shared.H is not first.H  # scratch tables are not shared
    if steps != 7:
        assert shared.solve(tgt.q, tgt.points).cost != first.solve(tgt.q, tgt.points).cost
