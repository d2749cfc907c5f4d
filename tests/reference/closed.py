"""The closed-curve seed search by trying every seed: the references of
:mod:`morph_app.core.closed.search` (its screen and refinements must do at least as well).
"""

from __future__ import annotations

import numpy as np

import morph_app as ma
from morph_app.core.dp.solve import solve_dp
from morph_app.core.errors import InputError
from morph_app.core.landmarks import LandmarkTerm
from morph_app.core.rotation import kabsch, optimal_rotation
from morph_app.core.sampling import matching_grid, sample_for_matching

__all__ = ["exhaustive", "exhaustive_from_kabsch"]


def exhaustive(source, target, n, landmarks=None, lam=0.0, landmark_mode="soft",
               neighborhood=7, rounds=10, per_seed=False):
    """The plain reference: at every seed m/n the target rolled to it, the DP from the
    unwarped Procrustes rotation, then Procrustes and DP alternated while they gain.
    Returns the best functional value (inf when no seed is feasible); with ``per_seed``
    the ``(n,)`` value of every seed instead."""
    pairs = np.asarray(landmarks if landmarks is not None else [], dtype=float).reshape(-1, 2)
    hard = landmark_mode == "hard" and len(pairs) > 0
    s0 = np.mod(pairs[:, 0], 1.0)
    grid = matching_grid(n, True, s0 if hard else ())
    src = sample_for_matching(source, grid)
    values = np.full(n, np.inf)
    for m in range(n):
        u0 = m / n
        rel = np.mod(pairs[:, 1] - u0, 1.0)
        rel = np.where(rel > 1.0 - 1e-12, 0.0, rel)
        tgrid = matching_grid(n, True, rel if hard else ())
        tgt = sample_for_matching(target.with_start(u0), tgrid)
        term = None
        if len(pairs) and (lam > 0 or hard):
            term = LandmarkTerm(pairs[:, 0], rel, lam=lam, circular=True)
        hard_pairs = np.c_[s0, rel] if hard else None

        def dp(rot, tgt=tgt, tgrid=tgrid, term=term, hard_pairs=hard_pairs):
            return solve_dp(grid, tgrid, src.q, tgt.q @ rot.T, neighborhood=neighborhood,
                            landmarks=term, hard_pairs=hard_pairs, p0=src.points,
                            p1=tgt.points, exact=True)

        try:
            rot = optimal_rotation(src, tgt, ma.Warp.identity())
            res = dp(rot)
            for _ in range(rounds):
                new_rot = optimal_rotation(src, tgt, ma.Warp(res.t, res.u))
                new = dp(new_rot)
                if new.cost >= res.cost - 1e-13:
                    break
                res, rot = new, new_rot
        except InputError:
            continue  # hard landmarks this seed cannot honour
        values[m] = res.cost
    return values if per_seed else float(values.min())


def exhaustive_from_kabsch(source, target, n, landmarks=(), lam=0.0, neighborhood=7):
    """The plain reference of soft-landmark closed matches: every seed k/n, full DP from the
    Kabsch rotation of the unwarped pair and Procrustes alternation at each."""
    grid = matching_grid(n, True)
    src = sample_for_matching(source, grid)
    pairs = np.asarray(landmarks, dtype=float).reshape(-1, 2)
    best = np.inf
    for m in range(n):
        u0 = m / n
        tgt = sample_for_matching(target.with_start(u0), grid)
        term = None
        if len(pairs) and lam > 0:
            term = LandmarkTerm(pairs[:, 0], np.mod(pairs[:, 1] - u0, 1.0),
                                lam=lam, circular=True)
        rot = kabsch((tgt.q * np.diff(grid)[:, None]).T @ src.q)
        dp = solve_dp(grid, grid, src.q, tgt.q @ rot.T, neighborhood=neighborhood,
                      landmarks=term)
        for _ in range(10):
            new_rot = optimal_rotation(src, tgt, ma.Warp(dp.t, dp.u))
            new = solve_dp(grid, grid, src.q, tgt.q @ new_rot.T, neighborhood=neighborhood,
                           landmarks=term)
            if new.cost >= dp.cost - 1e-13:
                break
            dp, rot = new, new_rot
        best = min(best, dp.cost)
    return best
