"""The references the tests compare the kernels against: plain Python (or plain numba loops),
written for clarity, never for speed, and never used by the package.

- :mod:`reference.dp` — a DP by merging and loops, a brute force over all paths, and
  ``fill_general`` (every piece merged: the reference of ``fill_forced``)
- :mod:`reference.crossings` — self-crossings by testing every pair of segments, in fractions
- :mod:`reference.closed` — the closed-curve seed search by trying every seed
- :mod:`reference.landmarks` — crossing pairs by the double loop, the pairs to move by every subset
- :mod:`reference.paths` — a path's grid nodes, its band contact and reachability, by plain search
- :mod:`reference.labels` — the app's greedy label placement, every spot against every box

Tests import them as ``from reference.dp import reference_dp`` (``tests/`` is on the path, as
for ``curve_factory``).
"""
