"""Amplitude and phase: how far a match's warp is from the identity (issue 35).

Elastic analysis splits the difference of two curves into *amplitude* (shape: what is
left once they are aligned, ``MatchResult.distance``) and *phase* (timing: how much the
alignment had to reparametrize). The phase distance is the Fisher–Rao distance of the warp
φ from the identity, computed through its square-root slope ψ = √φ′ (Srivastava & Klassen,
*Functional and Shape Data Analysis*, §4.4; fdasrsf's ``elastic_distance`` ``Dx``):
ψ of a warp of [0, 1] onto [0, 1] lies on the unit sphere of L², the identity's ψ is the
constant 1, and the distance is the angle between them,

    d_phase(φ) = arccos ∫₀¹ √φ′(t) dt   ∈ [0, π/2].

For a piecewise-linear φ the integral is exact: ``Σ_k √(Δφ_k Δt_k)``. A warp that covers
``[φ(0), φ(1)]`` of another length (a circle map always covers 1) is measured after
normalising ψ (the angle between ψ and 1). The seed of a closed curve (a shift of the
circle) and a rotation are not timing and cost no phase.
"""

from __future__ import annotations

from enum import StrEnum

import numpy as np

from .warp import Warp

__all__ = ["phase_distance", "DistanceKind"]


class DistanceKind(StrEnum):
    """Which part of a match a distance matrix holds."""

    AMPLITUDE = "amplitude"  # MatchResult.distance (= amplitude_distance): the shape
    PHASE = "phase"          # MatchResult.phase_distance: the timing

    def of(self, result) -> float:
        """This part of a :class:`~morph_app.MatchResult`."""
        return float(result.distance if self is DistanceKind.AMPLITUDE
                     else result.phase_distance)


def phase_distance(warp: Warp) -> float:
    """The Fisher–Rao (ψ) distance of ``warp`` from the identity, in radians.

    Parameters
    ----------
    warp : Warp
        Piecewise linear, nondecreasing (interval or circle map).

    Returns
    -------
    float
        ``arccos ∫ √φ′ / √(φ(1) − φ(0))``: 0 for the identity (or a pure shift), up to π/2.

    Examples
    --------
    >>> from morph_app import Warp
    >>> phase_distance(Warp.identity())
    0.0
    >>> round(phase_distance(Warp([0, 0.5, 1], [0, 0.25, 1])), 4)  # slopes 1/2 and 3/2
    0.2618
    """
    dt = np.diff(np.asarray(warp.t, dtype=float))
    dv = np.maximum(np.diff(np.asarray(warp.values, dtype=float)), 0.0)
    span = float(dv.sum())
    if span <= 0.0:
        return float(np.pi / 2)  # a constant map: as far from the identity as can be
    psi = np.sqrt(dv / dt / span)  # unit-norm ψ on each piece
    ip = float(np.sum(psi * dt))
    # the arctan2 form keeps small distances accurate (arccos is flat near 1)
    rest = float(np.sqrt(np.sum((psi - ip) ** 2 * dt)))
    return float(np.arctan2(rest, ip))
