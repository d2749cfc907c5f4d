"""Many forced-node DP solves of one source in one kernel call (the closed search's screen
with hard landmarks).

Each seed of a screen rolls the target to its own grid (the rolled landmark targets are grid
nodes), with its own forced nodes; one call here fills them all, seed after seed, with the
kernels a single solve uses (Gram rows, :func:`~morph_app.core.dp.forced_fill.fill_forced_fast`
within the rectangles between forced nodes, the backtrack), so the per-seed cost is the fill
alone. A batch holds targets on grids of one size (the caller groups them);
:meth:`morph_app.core.dp.forced.ForcedDP.solve_many` is the Python side.
"""

from __future__ import annotations

import numpy as np

from ..kernel_cache import njit
from .forced_fill import fill_forced_fast
from .kernels import backtrack, gram_rows

__all__ = ["fill_forced_many"]


@njit(cache=True, nogil=True)
def fill_forced_many(t, q0, a_sum, p0, odd_t, steps, st_start, st_alpha, st_beta, st_ws, us,
                     q1s, b_sums, p1s, odd_us, lm_s0, s1s, ref0, ref1s, col_hits, lm_flags,
                     row_forced, col_forced, row_bars, col_bars, band_lo, band_hi, flag, gram,
                     H, pred, costs, path_i, path_j, lengths):
    """Solve target ``b`` for every ``b`` of ``us`` (B, N + 1) through its forced nodes.

    Shared: the source grid ``t`` (M + 1,), ``q0`` (M, d), ``a_sum`` (M + 1,), ``p0``
    (M + 1, d), ``odd_t`` (M + 1,), the stencil's ``steps`` (S, 2), ``st_start`` (S + 1,),
    ``st_alpha``, ``st_beta`` (P,), the landmark ``lm_s0`` (L,), ``ref0`` (L, d) and
    ``lm_flags``. Per target: stencil weights ``st_ws`` (B, P), ``q1s`` (B, N, d),
    ``b_sums``, ``odd_us``, ``col_forced``, ``col_bars`` (B, N + 1), ``p1s`` (B, N + 1, d),
    ``s1s`` (B, L), ``ref1s`` (B, L, d), ``col_hits`` (B, S, N + 1), ``row_forced``,
    ``row_bars``, ``band_lo``, ``band_hi`` (B, M + 1), as :func:`fill_forced_fast` takes
    them. Scratch ``gram`` (M, N), ``H`` and ``pred`` (M + 1, N + 1). Writes ``costs``
    (B,), the path's node indices into ``path_i``, ``path_j`` (B, M + N + 1) and their
    counts into ``lengths`` (B,; 0: no path). Stops early when ``flag[0]`` is set.
    """
    m = q0.shape[0]
    for b in range(us.shape[0]):
        if flag[0] != 0:
            return
        gram_rows(q0, q1s[b], np.int64(0), m, gram)  # typed: no second, literal compile
        H[:, :] = np.inf
        pred[:, :] = -1
        H[0, 0] = 0.0
        stencil = (steps, st_start, st_alpha, st_beta, st_ws[b])
        marks = (lm_s0, s1s[b], p0, p1s[b], ref0, ref1s[b], col_hits[b])
        fill_forced_fast(t, us[b], gram, a_sum, b_sums[b], stencil, odd_t, odd_us[b], marks,
                         lm_flags, row_forced[b], col_forced[b], row_bars[b], col_bars[b],
                         band_lo[b], band_hi[b], flag, H, pred)
        if flag[0] != 0:
            return
        costs[b] = H[-1, -1]
        ii, jj = backtrack(pred, steps)
        lengths[b] = ii.shape[0]
        path_i[b, :ii.shape[0]] = ii
        path_j[b, :jj.shape[0]] = jj
