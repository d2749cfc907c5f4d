"""Numerical tolerances of the solvers, defined once.

Each is a plain float, named for what it decides; the drivers (``open_match.py``,
``closed/match.py``, ``closed/search.py``) and the geodesics read them from here.
"""

from __future__ import annotations

__all__ = ["COST_TIE", "ENERGY_TIE", "SETTLED", "SEAM", "ROTATION_SAME", "SETTLED_OPEN"]

#: two DP costs closer than this (absolute) are equal: a new rotation must beat it to count
COST_TIE = 1e-13
#: relative change of an evaluated energy below which a new rotation does not count
ENERGY_TIE = 1e-12
#: relative gain of one Procrustes/DP alternation below which rotation and warp are settled
SETTLED = 1e-6
#: open curves: relative gain below which the alternation stops
SETTLED_OPEN = 1e-9
#: parameters within this of 0 or 1 on the circle are at the seam (a seed there reads 0)
SEAM = 1e-12
#: rotations whose entries differ by less than this are the same rotation (the energy is
#: stationary in the rotation at a Procrustes solution: such a change moves it by ~1e-16)
ROTATION_SAME = 1e-8
