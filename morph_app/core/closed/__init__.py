"""Matching closed curves: the seed (where the circle map starts) and the rotation are free.

:mod:`.match` is the driver (``match_closed``); :mod:`.search` finds the seed and rotation
over the grid's seeds (with :mod:`.rotation_rolls`' kernels for many seeds at once),
:mod:`.reverse` tries the reversed target, :mod:`.geodesic` projects onto closed curves and
straightens the path between them. The rotation of a matched pair is
:mod:`morph_app.core.rotation` (open curves use it too).
"""

from __future__ import annotations

from ..._lazy import LazyExports

# public name -> submodule that defines it (loaded on first use, as ``morph_app.core``'s)
_EXPORTS = {
    "match_closed": ".match",
    "great_circle_distance": ".match",
    "seed_scores": ".match",
    "landmark_seed": ".match",
    "sample_rolled": ".match",
}

__all__ = list(_EXPORTS)

_LAZY = LazyExports(__name__, globals(), _EXPORTS, submodules=True)
__getattr__ = _LAZY.getattr
__dir__ = _LAZY.dir
