"""The rotation ring (``core/closed/rotation_ring.py``): each seed's full-grid DP value at
each of the ring's fixed rotations, against the plain reference DP and the lean DP on the
turned target, and the seeds as rolls of a few bases."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from closed_families import mpeg7_outlines
from reference.dp import reference_dp

import morph_app as ma
from morph_app.core.closed.rotation_ring import (
    RING_MAX_NODES,
    RING_TURNS,
    ring_targets,
    ring_turns,
    ring_values,
)
from morph_app.core.curve import uniform_params
from morph_app.core.dp.lean import LeanDP
from morph_app.core.errors import InternalError
from morph_app.core.rotation import turned
from morph_app.core.sampling import matching_grid, sample_for_matching


def _sampled(curve, n, start=0.0):
    return sample_for_matching(curve.with_start(start), matching_grid(n, True))


def _ring(src, tgt_curve, n, seeds, neighborhood=4):
    lean = LeanDP(src.params, src.q, src.points, matching_grid(n, True), neighborhood)
    targets = ring_targets(np.asarray(seeds), n, lambda at: _sampled(tgt_curve, n, at).q)
    return lean, targets, ring_values(lean.q0, lean.a_sum, float(lean.du[0]), targets,
                                      lean.stencil)


def test_turns_are_rotations_evenly_round_the_circle():
    turns = ring_turns()
    assert turns.shape == (RING_TURNS, 2, 2)
    assert np.allclose(turns @ np.swapaxes(turns, 1, 2), np.eye(2), atol=1e-15)
    assert np.allclose(np.linalg.det(turns), 1.0)
    angles = np.mod(np.arctan2(turns[:, 1, 0], turns[:, 0, 0]), 2 * np.pi)
    assert np.allclose(np.diff(angles), 2 * np.pi / RING_TURNS)


def test_values_equal_the_plain_reference_dp_of_each_turned_roll():
    # small grids: the plain merging DP (tests/reference/dp.py) is the reference
    th = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    a = ma.Curve(np.c_[np.cos(th) + 0.3 * np.cos(3 * th), np.sin(th)], closed=True)
    b = ma.Curve(np.c_[0.8 * np.cos(th), np.sin(th) + 0.2 * np.sin(2 * th)], closed=True)
    n = 12
    src = _sampled(a, n)
    seeds = np.array([0.0, 0.5 / n, 3.0 / n, 7.5 / n])  # two bases, several shifts
    _, targets, values = _ring(src, b, n, seeds, neighborhood=3)
    turns = ring_turns()
    for e, seed in enumerate(seeds):
        tgt = _sampled(b, n, seed)
        for r in (0, 5, 11, 18):
            turned_tgt = SimpleNamespace(params=tgt.params, q=turned(tgt.q, turns[r]),
                                         points=tgt.points)
            want, _, _ = reference_dp(src, turned_tgt, 3)
            assert values[e, r] == pytest.approx(want, rel=1e-12, abs=1e-13), (seed, r)


def test_values_equal_the_lean_dp_on_real_outlines():
    n = 50
    src_curve = ma.Curve(mpeg7_outlines()[3, 0], closed=True)
    tgt_curve = ma.Curve(mpeg7_outlines()[7, 2], closed=True)
    src = _sampled(src_curve, n)
    seeds = np.array([round(k * 100 / 48) % 100 / 100 for k in range(48)])
    lean, targets, values = _ring(src, tgt_curve, n, seeds)
    turns = ring_turns()
    for e in (0, 1, 17, 30, 47):
        q1 = targets.rolled(e)
        tgt = _sampled(tgt_curve, n, seeds[e])
        # a roll of a base is the target sampled at the seed, up to rounding
        assert np.allclose(q1, tgt.q, atol=1e-12)
        for r in range(RING_TURNS):
            want = lean.solve(turned(q1, turns[r]), tgt.points).cost
            assert values[e, r] == pytest.approx(want, rel=1e-12), (e, r)


def test_a_source_and_target_of_different_sizes():
    # the cells a path can pass are bounded in samples, not in arc fractions
    th = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    a = ma.Curve(np.c_[np.cos(th), 0.6 * np.sin(th) + 0.1 * np.cos(4 * th)], closed=True)
    b = ma.Curve(np.c_[np.cos(th) + 0.2 * np.sin(3 * th), np.sin(th)], closed=True)
    src = _sampled(a, 9)
    n = 14
    lean = LeanDP(src.params, src.q, src.points, matching_grid(n, True), 4)
    targets = ring_targets(np.array([0.0, 0.3]), n, lambda at: _sampled(b, n, at).q)
    values = ring_values(lean.q0, lean.a_sum, float(lean.du[0]), targets, lean.stencil)
    for e, seed in enumerate((0.0, 0.3)):
        tgt = _sampled(b, n, seed)
        for r in (2, 9, 20):
            turned_tgt = SimpleNamespace(params=tgt.params,
                                         q=turned(targets.rolled(e), ring_turns()[r]),
                                         points=tgt.points)
            want, _, _ = reference_dp(src, turned_tgt, 4)
            assert values[e, r] == pytest.approx(want, rel=1e-12, abs=1e-13)


def test_seeds_group_into_bases_by_their_offset_within_a_sample():
    n = 50
    seeds = np.array([round(k * 100 / 48) % 100 / 100 for k in range(48)])
    offsets = []
    targets = ring_targets(seeds, n, lambda at: offsets.append(at) or np.zeros((n, 2)))
    assert len(targets.bases) == 2 and np.allclose(sorted(offsets), [0.0, 0.01])
    grid = uniform_params(n, True)
    for e, seed in enumerate(seeds):
        # seed = base offset + shift samples
        assert offsets[targets.base[e]] + grid[targets.shift[e]] == pytest.approx(seed)


def test_refuses_what_it_cannot_fill():
    src = _sampled(ma.Curve(mpeg7_outlines()[0, 0], closed=True), RING_MAX_NODES)
    lean = LeanDP(src.params, src.q, src.points, matching_grid(RING_MAX_NODES, True), 4)
    targets = ring_targets(np.array([0.0]), RING_MAX_NODES, lambda at: src.q)
    with pytest.raises(InternalError, match="up to"):
        ring_values(lean.q0, lean.a_sum, float(lean.du[0]), targets, lean.stencil)


def test_the_ring_leaves_the_shared_kernels_uncontracted(tmp_path):
    # numba compiles a kernel's callees with its fastmath flags and keeps that version as
    # theirs: a contracting ring once made gram_rows differ from the banded fill's Gram in
    # the last bit. In a fresh process with an empty cache, the ring first, then both Grams.
    import os
    import subprocess
    import sys

    code = """
import numpy as np
from morph_app.runtime.warmup_first import warm_ring
from morph_app.core.dp.kernels import gram_rows
from morph_app.core.dp.band_fill import _gram_tile
warm_ring()
rng = np.random.default_rng(3)
q0, q1 = rng.normal(size=(37, 2)), rng.normal(size=(41, 2))
dense = np.empty((37, 41))
gram_rows(q0, q1, np.int64(0), 37, dense)
tile = np.empty((37, 41))
_gram_tile(q0, np.ascontiguousarray(q1.T), 0, 37, 0, 41, tile)
print(int(np.array_equal(dense, tile)))
"""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "1"
