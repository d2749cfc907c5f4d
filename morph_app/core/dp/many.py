"""Many full-grid DP solves of one source in one kernel call (the closed search's screen).

The screen of :mod:`closed.search` solves the same small source grid against dozens of rolls
of the target; one call here fills them all with the kernels of :mod:`kernels` (Gram
rows, :func:`~morph_app.core.dp.kernels.fill_uniform` on the full grid, the backtrack), so
the per-solve cost is the fill alone. :meth:`morph_app.core.dp.lean.LeanDP.solve_many` is
the Python side.
"""

from __future__ import annotations

import numpy as np

from ..kernel_cache import njit
from .kernels import backtrack, fill_uniform, gram_rows

__all__ = ["fill_many"]


@njit(cache=True, nogil=True)
def fill_many(t, u, q0, a_sum, q1s, b_sums, stencil, lm_s0, s1s, p0, p1s, ref0, ref1s,
              col_hits, lm_flags, band_lo, band_hi, flag, gram, H, pred, costs, path_i,
              path_j, lengths):
    """Solve target ``b`` for every ``b`` of ``q1s`` (B, N, d) on the full grid.

    ``b_sums`` (B, N + 1): prefix sums of ``|q1|² du``; landmark arrays per target ``s1s``
    (B, L), ``p1s`` (B, N + 1, d), ``ref1s`` (B, L, d), ``col_hits`` (B, S, N + 1), shared
    ``lm_s0`` (L,), ``p0`` (M + 1, d), ``ref0`` (L, d) (see :func:`fill_uniform`);
    ``band_lo``, ``band_hi`` (M + 1,) the full band. Scratch ``gram`` (M, N), ``H`` and
    ``pred`` (M + 1, N + 1). Writes ``costs`` (B,), the path's node indices into
    ``path_i``, ``path_j`` (B, M + N + 1) and their counts into ``lengths`` (B,). Stops
    early (lengths left 0) when ``flag[0]`` is set.
    """
    m = t.shape[0] - 1
    for b in range(q1s.shape[0]):
        if flag[0] != 0:
            return
        q1 = q1s[b]
        # typed constants: a bare 0 or True would compile the callees again for literal
        # argument types, beside the signature the Python callers use
        gram_rows(q0, q1, np.int64(0), m, gram)
        H[:, :] = np.inf
        pred[:, :] = -1
        H[0, 0] = 0.0
        marks = (lm_s0, s1s[b], p0, p1s[b], ref0, ref1s[b], col_hits[b])
        fill_uniform(t, u, gram, a_sum, b_sums[b], stencil, marks, lm_flags, band_lo,
                     band_hi, np.bool_(True), flag, H, pred, np.int64(1), t.shape[0],
                     np.int64(0), u.shape[0])
        if flag[0] != 0:
            return
        costs[b] = H[-1, -1]
        ii, jj = backtrack(pred, stencil[0])
        lengths[b] = ii.shape[0]
        # element by element: a slice assignment compiles numba's shape-error formatting
        for k in range(ii.shape[0]):
            path_i[b, k] = ii[k]
            path_j[b, k] = jj[k]
