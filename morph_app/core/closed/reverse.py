"""The reverse check of a closed match: the same pair solved the other way round, near the
inverse of the solution found (docs/design.md §3, issue 34).

The functional is symmetric under inversion: with ``ψ = φ⁻¹`` and ``s = φ(t)``,
``∫ |q0 − √φ' O q1∘φ|² dt = ∫ |q1 − √ψ' Oᵀ q0∘ψ|² ds`` exactly (also for our piecewise-linear
warps and piecewise-constant SRVs: the change of variables is exact). So a warp found for
``match(b, a)`` is, inverted, a warp for ``match(a, b)`` with the same elastic energy. The DP
grids of the two directions are not the same (the inverse of a grid path crosses the other
curve's start between nodes), and the search may settle in different basins each way; the
check solves the reverse problem on its own grid at the seed the inverse implies, in a band
around it, alternating rotation and DP to the end, and keeps the inverted result where it is
lower. ``match(a, b)`` and ``match(b, a)`` then both see both directions' basin, which makes
the distance symmetric to well within 1 % on real outlines
(``tests/core/test_closed_distance.py``).

Only without landmarks: landmark terms are measured at source parameters, which the
inversion moves.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..curve import Curve
from ..problem import MatchProblem
from ..tolerances import SEAM
from ..warp import Warp
from .search import Level, Solved

__all__ = ["inverse_circle_map", "ReverseCheck", "reverse_check"]

#: alternations of Procrustes and DP in the reverse solve (stops earlier once none gains)
REVERSE_ROUNDS = 10


def inverse_circle_map(warp: Warp) -> Warp:
    """``φ⁻¹`` of a circle map stored unwrapped, again with ``φ⁻¹(0)`` in ``[0, 1)``.

    Parameters
    ----------
    warp : Warp
        A closed warp (``values[-1] = values[0] + 1``).

    Returns
    -------
    Warp
        Its nodes are the images of ``warp``'s nodes and the preimage of the start.
    """
    t, v = warp.t, warp.values
    # two turns of φ: values cover [φ(0), φ(0) + 2] ⊃ [1, 2]
    tt = np.concatenate([t[:-1], t + 1.0])
    vv = np.concatenate([v[:-1], v + 1.0])
    inner = vv[(vv > 1.0 + SEAM) & (vv < 2.0 - SEAM)] - 1.0
    s = np.unique(np.concatenate([[0.0], inner, [1.0]]))
    values = np.interp(s + 1.0, vv, tt)
    values -= np.floor(values[0] + SEAM)
    if abs(values[0]) < SEAM:
        values -= values[0]
    values[-1] = values[0] + 1.0
    return Warp(s, values, closed=True)


@dataclass(frozen=True)
class ReverseCheck:
    """The reverse solve, inverted back into the forward direction.

    Attributes
    ----------
    warp : Warp
        Circle map for the forward pair (``target ∘ φ ≈ source``).
    rotation : (d, d) array
        The forward rotation ``O``.
    cost : float
        The reverse DP's value (the forward functional at ``warp``, by the symmetry).
    solves : int
    """

    warp: Warp
    rotation: np.ndarray
    cost: float
    solves: int


def reverse_check(problem: MatchProblem, target: Curve, warp: Warp,
                  rotation: np.ndarray) -> ReverseCheck | None:
    """Solve ``target → source`` near the inverse of ``warp`` (see the module notes).

    Parameters
    ----------
    problem : MatchProblem
        The forward problem (no landmarks).
    target : Curve
        The target in the orientation that won.
    warp : Warp
        The forward solution.
    rotation : (d, d) array
        Its rotation ``O``.

    Returns
    -------
    ReverseCheck or None
        None where the reverse problem has no admissible start (never without landmarks).
    """
    n = problem.n_samples
    back = replace(problem, source=target, target=problem.source, pairs=np.zeros((0, 2)),
                   lam=0.0)
    level = Level(back, problem.source, np.zeros(0), n, None)
    inv = inverse_circle_map(warp)
    seed0 = float(inv.values[0])
    guide = Solved(index=-1, seed=seed0, t=inv.t, u=inv.values - seed0,
                   rotation=rotation.T, cost=np.inf)
    best = None
    m = int(round(seed0 * n)) % n
    got = level.solve(m, m / n, rotation.T, REVERSE_ROUNDS, guide=guide, settle=0.0)
    if got is not None:
        best = level.alternate(got, REVERSE_ROUNDS, settle=0.0)
    if best is None:
        return None
    forward = inverse_circle_map(best.warp())
    return ReverseCheck(warp=forward, rotation=np.asarray(best.rotation).T, cost=best.cost,
                        solves=level.solves)
