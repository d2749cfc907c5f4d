"""The one functional every solver reports (docs/design.md §2), evaluated exactly.

``E(φ) = ∫₀¹ |q0(t) − √φ'(t) · O q1(φ(t))|² dt + λ Σᵢ dist(φ(s0ᵢ), s1ᵢ)²``

For polyline SRVs (piecewise constant) and a piecewise-linear φ the integrand is constant
between merged breakpoints — source nodes, warp nodes and preimages of target nodes — so the
integral is a finite sum, not a quadrature.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .landmarks import LandmarkKind, LandmarkTerm, circle_residual
from .sampling import SampledCurve
from .warp import Warp

__all__ = ["EnergyParts", "evaluate_energy", "elastic_energy", "landmark_energy",
           "merged_breakpoints"]


@dataclass(frozen=True)
class EnergyParts:
    """Elastic and landmark parts of the functional; ``total`` is their sum."""

    elastic: float
    landmark: float

    @property
    def total(self) -> float:
        return self.elastic + self.landmark


def merged_breakpoints(source: SampledCurve, target: SampledCurve, warp: Warp) -> np.ndarray:
    """Sorted t in [0, 1] where the integrand may change: all pieces between are constant."""
    v = warp.values
    tnodes = target.params
    if warp.closed:
        lo, hi = int(np.floor(v[0])) - 1, int(np.ceil(v[-1])) + 1
        tnodes = np.concatenate([tnodes[:-1] + m for m in range(lo, hi + 1)])
    tnodes = tnodes[(tnodes >= v[0]) & (tnodes <= v[-1])]
    keep = np.concatenate([[True], np.diff(v) > 0])
    pre = np.interp(tnodes, v[keep], warp.t[keep])
    grid = np.unique(np.concatenate([source.params, warp.t, pre, [0.0, 1.0]]))
    return grid[(grid >= 0.0) & (grid <= 1.0)]


def _segment_index(params: np.ndarray, s: np.ndarray) -> np.ndarray:
    return np.clip(np.searchsorted(params, s, side="right") - 1, 0, len(params) - 2)


def elastic_energy(source: SampledCurve, target: SampledCurve, warp: Warp,
                   rotation: np.ndarray | None = None) -> float:
    """``∫ |q0 − √φ' O (q1 ∘ φ)|² dt``, exact for piecewise-linear φ."""
    grid = merged_breakpoints(source, target, warp)
    phi = warp(grid)
    dt = np.diff(grid)
    ok = dt > 0
    dt, mid = dt[ok], (0.5 * (grid[:-1] + grid[1:]))[ok]
    slope = np.diff(phi)[ok] / dt
    q0 = source.q[_segment_index(source.params, mid)]
    u = warp(mid)
    if target.closed:
        u = np.mod(u, 1.0)
    q1 = target.q[_segment_index(target.params, u)]
    if rotation is not None:
        q1 = q1 @ np.asarray(rotation).T
    diff = q0 - np.sqrt(np.maximum(slope, 0.0))[:, None] * q1
    return float(np.sum(np.sum(diff * diff, axis=1) * dt))


def landmark_energy(source: SampledCurve, target: SampledCurve, warp: Warp,
                    term: LandmarkTerm | None) -> float:
    """The feature term λ Σ FM for the pairs in ``term`` (0 when there are none)."""
    if term is None or term.count == 0 or term.lam == 0.0:
        return 0.0
    phi_s0 = warp(term.s0)
    if term.kind is LandmarkKind.POINT:
        r = target.position(phi_s0) - target.position(term.s1)
        total = np.sum(r * r)
    else:
        r = circle_residual(phi_s0, term.s1) if term.circular else phi_s0 - term.s1
        total = np.sum(r * r)
    if term.symmetric:
        back = warp.inverse()(term.s1)
        if term.kind is LandmarkKind.POINT:
            r = source.position(back) - source.position(term.s0)
            total += np.sum(r * r)
        else:
            r = circle_residual(back, term.s0) if term.circular else back - term.s0
            total += np.sum(r * r)
    return float(term.lam * total)


def evaluate_energy(source: SampledCurve, target: SampledCurve, warp: Warp, *,
                    rotation: np.ndarray | None = None,
                    landmarks: LandmarkTerm | None = None) -> EnergyParts:
    """Evaluate the functional of docs/design.md §2 for a warp ``φ`` with ``target ∘ φ ≈ source``.

    Parameters
    ----------
    source, target : SampledCurve
        Unit-length curves on their grids (see :func:`sample_for_matching`).
    warp : Warp
        Piecewise-linear φ from source to target reference parameters.
    rotation : (d, d) array, optional
        ``O`` applied to the target's SRV (identity when omitted).
    landmarks : LandmarkTerm, optional

    Returns
    -------
    EnergyParts
    """
    return EnergyParts(elastic=elastic_energy(source, target, warp, rotation),
                       landmark=landmark_energy(source, target, warp, landmarks))
