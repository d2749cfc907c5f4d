"""The forced-node DP table of :func:`~morph_app.core.dp.kernels.fill_forced`, filled faster.

``fill_forced`` runs a per-cell loop with every check for every step of every cell (the
predecessor finite, a forced column, a forced column jumped over, a segment of another
width, a marked piece); on the closed search's grids it takes about four times
``fill_uniform``'s time per cell. Almost all cells need none of that: a hard-landmark grid
has the common spacing everywhere but next to its few landmark nodes. Here, for each step,
the columns where the stencil cost alone is not the cell's (:func:`special_columns`) are
listed once per solve; the rest of a row goes through a tight loop (the stencil cost plus
the predecessor, ``+∞`` added at the listed columns so that they never win there), and the
listed columns through ``fill_forced``'s own per-cell code, still within the same step.
A step is computed only for the columns whose predecessor lies in the columns its row fills
(the rest of the table stays ∞, so those candidates never win). Every cell thus sees the
same winning candidates in the same step order with the same ``<`` and the same sums: the
same table and predecessors, bit for bit (``tests/core/test_closed_hard_batched.py``).
"""

from __future__ import annotations

import numpy as np

from ..kernel_cache import njit
from .kernels import _add_pieces_fma
from .pieces import cross_term, landmark_cost

__all__ = ["fill_forced_fast", "special_columns"]

_INF = np.inf


@njit(cache=True, nogil=True)
def special_columns(steps, odd_u, col_forced, col_bar, col_hit, symmetric_marks):
    """Per step, the columns ``j`` whose piece ending there needs ``fill_forced``'s checks.

    ``j`` is listed for step ``s = (a, b)`` (``j >= max(b, 1)``) when it is a forced
    column, a forced column lies strictly between ``j - b`` and ``j`` (``col_bar``), the
    piece covers a segment of another width (``odd_u``), or, with ``symmetric_marks``, a
    target landmark lies in it (``col_hit`` (S, N + 1)).

    Returns
    -------
    start : (S + 1,) int64 array
        Step ``s`` lists ``cols[start[s]:start[s + 1]]``, increasing.
    cols : (P,) int64 array
    pen : (S, N + 1) float array
        0 where the stencil cost is the cell's, ∞ at the listed columns.
    first : (S, N + 1) int64 array
        ``first[s, j]``: the position in ``cols`` of step ``s``'s first listed column at or
        after ``j`` (``start[s + 1]`` if none).
    """
    n_steps = steps.shape[0]
    n_nodes = odd_u.shape[0]
    pen = np.zeros((n_steps, n_nodes))
    start = np.zeros(n_steps + 1, dtype=np.int64)
    for s in range(n_steps):
        b = steps[s, 1]
        count = 0
        for j in range(max(b, 1), n_nodes):
            l = j - b
            if (col_forced[j] >= 0 or col_bar[j - 1] - col_bar[l] != 0 or odd_u[j] != odd_u[l]
                    or (symmetric_marks and col_hit[s, j])):
                pen[s, j] = _INF
                count += 1
        start[s + 1] = start[s] + count
    cols = np.empty(start[n_steps], dtype=np.int64)
    first = np.empty((n_steps, n_nodes), dtype=np.int64)
    for s in range(n_steps):
        p = start[s + 1]
        for j in range(n_nodes - 1, -1, -1):
            if pen[s, j] != 0.0:
                p -= 1
                cols[p] = j
            first[s, j] = p
    return start, cols, pen, first


@njit(cache=True, nogil=True)
def fill_forced_fast(t, u, gram, a_sum, b_sum, stencil, odd_t, odd_u, marks, lm_flags,
                     row_forced, col_forced, row_bar, col_bar, band_lo, band_hi, flag, H, pred):
    """:func:`~morph_app.core.dp.kernels.fill_forced` with the same arguments and table.

    ``H`` (M + 1, N + 1) ∞ but ``H[0, 0] = 0`` and ``pred`` -1 on entry; returns early
    (the table unfinished) when ``flag[0]`` is set, polled per step of a row.
    """
    steps, st_start, st_alpha, st_beta, st_w = stencil
    lm_s0, lm_s1, p0, p1, ref0, ref1, col_hit = marks
    lam, point_kind, symmetric, circular = lm_flags
    m_nodes = t.shape[0]
    n_nodes = u.shape[0]
    buf = np.zeros(p0.shape[1])
    acc = np.empty(n_nodes)
    use_lm = lam > 0.0 and lm_s0.shape[0] > 0
    sp_start, sp_cols, pen, sp_first = special_columns(steps, odd_u, col_forced, col_bar,
                                                       col_hit, use_lm and symmetric)
    # the columns each row fills, [first[i], last[i]] (row 0: the start node): elsewhere H
    # stays ∞, so a step whose predecessor lies there cannot win and is not computed
    first = np.zeros(m_nodes, dtype=np.int64)
    last = np.zeros(m_nodes, dtype=np.int64)
    for i in range(1, m_nodes):
        first[i] = max(1, band_lo[i])
        last[i] = min(n_nodes - 1, band_hi[i])
        if row_forced[i] >= 0:
            first[i] = max(first[i], row_forced[i])
            last[i] = min(last[i], row_forced[i])
    for i in range(1, m_nodes):
        lo = first[i]
        row_hi = last[i] + 1
        for s in range(steps.shape[0]):
            if flag[0] != 0:
                return
            a = steps[s, 0]
            b = steps[s, 1]
            k = i - a
            if k < 0 or row_bar[i - 1] - row_bar[k] != 0:
                continue
            jl = max(lo, b, first[k] + b)
            hi = min(row_hi, last[k] + b + 1)
            if jl >= hi:
                continue
            width = hi - jl
            base = a_sum[i] - a_sum[k]
            for jj in range(width):
                acc[jj] = base + (b_sum[jl + jj] - b_sum[jl + jj - b])
            regular = odd_t[i] == odd_t[k]
            row_hit = False
            if use_lm:
                for m in range(lm_s0.shape[0]):
                    s0 = lm_s0[m]
                    if (s0 > t[k] and s0 <= t[i]) or (k == 0 and s0 <= t[0]):
                        row_hit = True
            if regular:
                _add_pieces_fma(gram, k, jl - b, width, st_alpha, st_beta, st_w, st_start[s],
                                st_start[s + 1], acc)
            checked_all = not regular or row_hit
            if not checked_all:
                # the stencil cost wins or loses alone wherever the column is not listed
                prev = H[k, jl - b:hi - b]
                best = H[i, jl:hi]
                arg = pred[i, jl:hi]
                extra = pen[s, jl:hi]
                for jj in range(width):
                    c = prev[jj] + acc[jj] + extra[jj]
                    if c < best[jj]:
                        best[jj] = c
                        arg[jj] = s
                p_lo = sp_first[s, jl]
                p_hi = sp_start[s + 1]
            else:
                p_lo, p_hi = 0, width
            # fill_forced's code for each listed column (every column of a row it must check)
            for p in range(p_lo, p_hi):
                j = jl + p if checked_all else sp_cols[p]
                if j >= hi:
                    break
                l = j - b
                h_prev = H[k, l]
                if h_prev == _INF:
                    continue
                cf = col_forced[j]
                if (cf >= 0 and cf != i) or col_bar[j - 1] - col_bar[l] != 0:
                    continue
                cost = acc[j - jl]
                marked = row_hit or (use_lm and symmetric and col_hit[s, j])
                if not regular or odd_u[j] != odd_u[l] or marked:
                    slope = (u[j] - u[l]) / (t[i] - t[k])
                    if not regular or odd_u[j] != odd_u[l]:
                        cost = base + (b_sum[j] - b_sum[l]) - 2.0 * np.sqrt(slope) * cross_term(
                            t, u, gram, k, l, i, j, slope)
                    if marked:
                        cost += landmark_cost(t, u, k, l, i, j, slope, lm_s0, lm_s1, lam,
                                              point_kind, symmetric, circular, p0, p1, ref0,
                                              ref1, buf)
                cost += h_prev
                if cost < H[i, j]:
                    H[i, j] = cost
                    pred[i, j] = s
