"""The compiled alternation of Procrustes and DP (core/closed/alternation.py) against the
Python loop it replaces, on real MPEG-7 outlines and on synthetic closed curves."""

from __future__ import annotations

import numpy as np
import pytest
from closed_families import mpeg7_pairs, rot2

import morph_app as ma
from morph_app.core.closed import search
from morph_app.core.closed.alternation import plane_alternation_fits
from morph_app.core.dp.kernel_tier import quick_tier
from morph_app.core.options import SolveOptions
from morph_app.core.problem import build_problem
from morph_app.core.rotation import turned


def python_loop(monkeypatch):
    """Make every Level alternate in Python (the reference)."""
    monkeypatch.setattr(search, "plane_alternation_fits", lambda *a, **k: False)


def level_for(source, target, n, exact=False):
    problem = build_problem(source, target, None, SolveOptions(n_samples=n, exact=exact))
    return search.Level(problem, target, np.zeros(0), n, None)


def rough_start(level, seed, angle):
    """A solved seed turned ``angle`` degrees away from its unwarped rotation."""
    tgt = level.rolled(seed)
    rot = level.start_rotation(tgt) @ rot2(angle)
    dp = level.dp(tgt, seed, rot)
    return search.Solved(index=0, seed=seed, t=dp.t, u=dp.u, rotation=rot, cost=dp.cost)


def same_solved(a, b):
    assert a.cost == pytest.approx(b.cost, rel=1e-12, abs=1e-15)
    np.testing.assert_allclose(a.rotation, b.rotation, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_array_equal(a.u, b.u)
    assert a.settled_at == b.settled_at


@pytest.mark.parametrize("exact", [False, True])
@pytest.mark.parametrize("rounds,settle", [(1, 1e-6), (10, 0.0), (10, 1e-2)])
def test_the_compiled_alternation_ends_where_the_python_loop_does(monkeypatch, exact, rounds,
                                                                   settle):
    pairs = mpeg7_pairs(np.random.default_rng(11), 4)
    for source, target, _ in pairs:
        for seed, angle in [(0.0, 25.0), (0.37, -40.0), (0.81, 5.0)]:
            fast = level_for(source, target, 100, exact=exact)
            assert plane_alternation_fits(fast.lean, 2, fast.band, exact)
            start = rough_start(fast, seed, angle)
            got = fast.alternate(start, rounds, settle=settle)
            with monkeypatch.context() as m:
                python_loop(m)
                slow = level_for(source, target, 100, exact=exact)
                want = slow.alternate(rough_start(slow, seed, angle), rounds, settle=settle)
            same_solved(got, want)
            assert fast.solves == slow.solves


def test_it_lowers_the_value_and_keeps_a_valid_warp():
    source, target, _ = mpeg7_pairs(np.random.default_rng(5), 2)[1]
    level = level_for(source, target, 100)
    start = rough_start(level, 0.5, 60.0)
    got = level.alternate(start, 10, settle=0.0)
    assert got.cost < start.cost
    assert got.t[0] == 0.0 and got.u[0] == 0.0 and got.t[-1] == 1.0 and got.u[-1] == 1.0
    assert np.all(np.diff(got.t) > 0) and np.all(np.diff(got.u) > 0)
    np.testing.assert_allclose(got.rotation @ got.rotation.T, np.eye(2), atol=1e-12)
    assert np.linalg.det(got.rotation) == pytest.approx(1.0)
    # its path is a grid path at its rotation: the full grid's optimum there is no higher
    tgt = level.rolled(0.5)
    check = level.lean.solve(turned(tgt.q, got.rotation), tgt.points, exact=True)
    assert check.cost <= got.cost + 1e-12


def test_a_repeated_alternation_is_not_solved_again():
    source, target, _ = mpeg7_pairs(np.random.default_rng(3), 1)[0]
    level = level_for(source, target, 100)
    start = rough_start(level, 0.2, 30.0)
    first = level.alternate(start, 10, settle=0.0)
    solves = level.solves
    again = level.alternate(start, 10, settle=0.0)
    assert level.solves == solves
    same_solved(first, again)


def test_whole_matches_are_those_of_the_python_loop(monkeypatch):
    for source, target, _ in mpeg7_pairs(np.random.default_rng(21), 6):
        fast = ma.match(source, target, n_samples=100)
        with monkeypatch.context() as m:
            python_loop(m)
            slow = ma.match(source, target, n_samples=100)
        assert fast.energy == pytest.approx(slow.energy, rel=1e-12)
        np.testing.assert_allclose(fast.warp(np.linspace(0, 1, 257)),
                                   slow.warp(np.linspace(0, 1, 257)), atol=1e-12)


def test_it_steps_aside_where_it_does_not_apply():
    source, target, _ = mpeg7_pairs(np.random.default_rng(2), 1)[0]
    level = level_for(source, target, 100)
    assert not plane_alternation_fits(level.lean, 3, level.band, False)   # not plane
    assert not plane_alternation_fits(None, 2, True, False)               # hard landmarks
    with quick_tier():
        assert not plane_alternation_fits(level.lean, 2, level.band, False)  # first run
    big = level_for(source, target, 420)
    assert not plane_alternation_fits(big.lean, 2, big.band, False)       # solve_dp's size


@pytest.mark.parametrize("rounds", [0, 1, 10])
def test_a_whole_solve_in_one_call_is_the_python_solve(monkeypatch, rounds):
    # Level.solve: the DP (full grid, or a band around a guide from a coarser grid or a
    # neighbouring seed) and its alternation, compiled in one call against the Python path
    for source, target, _ in mpeg7_pairs(np.random.default_rng(8), 3):
        def run(level, source=source, target=target):
            coarse = level_for(source, target, 50)
            guide_far = rough_start(coarse, 0.4, 10.0)
            near = level.solve(40, 0.4, None, 1)
            out = [level.solve(40, 0.4, None, rounds),                     # full grid
                   level.solve(41, 0.41, near.rotation, rounds, guide=near),  # neighbour
                   level.solve(40, 0.4, guide_far.rotation, rounds, guide=guide_far)]
            before = level.solves
            out.append(level.solve(40, 0.4, None, rounds))                 # asked again
            return out, level.solves - before
        got, again = run(level_for(source, target, 100))
        with monkeypatch.context() as m:
            python_loop(m)
            want, _ = run(level_for(source, target, 100))
        for a, b in zip(got, want, strict=True):
            same_solved(a, b)
        # the same solve asked again is remembered, its alternation too (the Python loop
        # remembers each DP of it; the compiled call the whole)
        assert again == 0


@pytest.mark.slow
def test_the_lean_solve_from_python_after_the_compiled_alternation(tmp_path):
    # in one fresh process on an empty cache: plane closed solves (the compiled alternation,
    # whose kernels call the lean DP's compiled solve), then solves that call it from Python
    # (no free rotation; 3-D curves). Once, with a cache holding that kernel compiled as a
    # callee, this failed ("'descr' is NULL"); the kernels are now never both
    import subprocess
    import sys

    code = (
        "import numpy as np, morph_app as ma\n"
        "th = np.linspace(0, 2 * np.pi, 40, endpoint=False)\n"
        "a = ma.Curve(np.c_[np.cos(th), 0.5 * np.sin(th)], closed=True)\n"
        "b = ma.Curve(np.c_[0.7 * np.cos(th + 0.3), np.sin(th + 0.3)], closed=True)\n"
        "ma.match(a, b, n_samples=24)\n"
        "r = ma.match(a, b, n_samples=24, rotation=False)\n"
        "z = np.sin(2 * th)[:, None] * 0.1\n"
        "s = ma.match(ma.Curve(np.c_[a.points, z], closed=True),\n"
        "             ma.Curve(np.c_[b.points, z], closed=True), n_samples=24)\n"
        "print(np.isfinite(r.energy) and np.isfinite(s.energy))\n")
    import os

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))  # compiled in this order
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=900, cwd=tmp_path, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "True"


def test_a_screen_in_one_call_is_the_python_batch(monkeypatch):
    # Level.solve_many on the screen's grid: every seed's DP and rounds in one compiled call
    # against the Python batches (one kernel call per round for the DPs)
    for source, target, _ in mpeg7_pairs(np.random.default_rng(13), 3):
        def screen(source=source, target=target):
            problem = build_problem(source, target, None, SolveOptions(n_samples=100))
            found = search.SeedSearch(problem, problem.target, np.zeros(0))
            level = found._screen_level()
            ms = list(range(0, 100, 7))
            got = level.solve_many(ms, [m / 100 for m in ms],
                                   [found.scores.rotation[m] for m in ms], 2,
                                   settle=search.SCREEN_SETTLED)
            return got, level.solves
        got, solves = screen()
        with monkeypatch.context() as m:
            python_loop(m)
            want, want_solves = screen()
        for a, b in zip(got, want, strict=True):
            same_solved(a, b)
        assert solves == want_solves


@pytest.mark.parametrize("compiled", [True, False])
def test_asks_above_their_limit_are_not_alternated(monkeypatch, compiled):
    # Level.solve_each with ``tops`` (the settle climb's TRY_MARGIN): an ask whose first DP
    # is above its limit is answered as a solve without rounds, the others as a full solve;
    # and the unalternated answer is not remembered as the alternation, so the same ask
    # without a limit, asked next, is alternated (compiled and Python paths alike)
    if not compiled:
        python_loop(monkeypatch)
    for source, target, _ in mpeg7_pairs(np.random.default_rng(13), 3):
        centre = level_for(source, target, 100).solve(40, 0.4, None, 10, settle=0.0)
        asks = [(m, m / 100, centre.rotation, centre) for m in (38, 39, 41, 42)]
        ref = level_for(source, target, 100)
        firsts = [ref.solve(*ask[:3], 0, guide=ask[3]) for ask in asks]
        fulls = [ref.solve(*ask[:3], 10, guide=ask[3], settle=3e-3) for ask in asks]
        assert any(f.cost < g.cost for f, g in zip(fulls, firsts, strict=True))  # rounds gain
        # limits between the first DPs' values: some asks above, some below
        top = float(np.median([f.cost for f in firsts]))
        level = level_for(source, target, 100)
        got = level.solve_each(asks, 10, settle=3e-3, tops=[top] * len(asks))
        above = [f.cost > top for f in firsts]
        assert any(above) and not all(above)
        for g, f, full, up in zip(got, firsts, fulls, above, strict=True):
            same_solved(g, f if up else full)
        again = level.solve_each(asks, 10, settle=3e-3)
        for g, full in zip(again, fulls, strict=True):
            same_solved(g, full)
