"""The DP's value-table kernels (paper §3.2, eq. 29), the Gram matrix and the backtrack.

Two fills of ``H[i, j]`` (the least cost of a grid path from (0, 0) to (i, j)) and
``pred[i, j]`` (the index of its last step):

* :func:`fill_uniform` — uniform grids without hard constraints. Every step's pieces then sit
  at fixed offsets, so a step's cost over a run of columns is a weighted sum of shifted rows
  of ``gram``: contiguous slices (no per-element index arithmetic), four pieces per pass,
  accumulated in an L1-sized buffer and folded into the running minimum and argmin right
  after, step by step (:func:`fill_uniform_buffered`; without a landmark term
  :func:`fill_uniform` fuses those passes, :mod:`kernels_block`, the same table). The
  table is walked in tiles (``TILE_ROWS`` × ``TILE_COLS``) so that the rows of ``gram`` and
  ``H`` a tile reads stay in cache; any rectangle whose upper and left neighbours are filled
  can be filled, which is what :mod:`parallel` uses.
* :func:`fill_forced` — any grids, hard landmark rows and columns: row by row with the
  uniform stencil wherever a piece covers only segments of the grids' common spacing
  (hard-landmark grids: all but the segments next to a landmark node), every other piece
  found by merging the grids (:func:`pieces.cross_term`); ``solve_dp`` uses it. Its
  reference, ``fill_general`` (every piece merged), is the tests' (``tests/reference/dp.py``).

Every fill polls ``flag[0]`` (set by :class:`cancel.CancelFlag`) once per row of a tile
(per cell in the general fill) and returns early when it is set; the caller then raises
``Cancelled``. Only the multiply-adds of the piece sums may be contracted to FMAs
(:func:`_add_pieces_fma`, ``fastmath={"contract"}``, nothing else of fastmath);
``contract=False`` runs the same sums uncontracted, the reference the tests compare against
(the tables differ by about 5e-16 relative).
"""

from __future__ import annotations

import numpy as np

from ..kernel_cache import njit
from .kernels_block import RUN_CELLS, row_fused
from .pieces import cross_term, landmark_cost, residual2

TILE_ROWS = 32
TILE_COLS = 128  # a tile row's buffers (acc, H and gram slices) stay in L1

_INF = np.inf


# -- uniform grids ---------------------------------------------------------------------------
@njit(cache=True, nogil=True, fastmath={"contract"})
def _add_pieces_fma(gram, k, l0, width, alpha, beta, weight, p_lo, p_hi, acc):
    """``acc[:width] += Σ_p weight[p] · gram[k + alpha[p], l0 + beta[p] :]`` (contracted)."""
    p = p_lo
    while p + 4 <= p_hi:
        g0 = gram[k + alpha[p], l0 + beta[p]:]
        g1 = gram[k + alpha[p + 1], l0 + beta[p + 1]:]
        g2 = gram[k + alpha[p + 2], l0 + beta[p + 2]:]
        g3 = gram[k + alpha[p + 3], l0 + beta[p + 3]:]
        w0, w1, w2, w3 = weight[p], weight[p + 1], weight[p + 2], weight[p + 3]
        for jj in range(width):
            acc[jj] += w0 * g0[jj] + w1 * g1[jj] + w2 * g2[jj] + w3 * g3[jj]
        p += 4
    while p < p_hi:
        g0 = gram[k + alpha[p], l0 + beta[p]:]
        w0 = weight[p]
        for jj in range(width):
            acc[jj] += w0 * g0[jj]
        p += 1


@njit(cache=True, nogil=True)
def _add_pieces_exact(gram, k, l0, width, alpha, beta, weight, p_lo, p_hi, acc):
    """The same sums as :func:`_add_pieces_fma`, every product rounded (no contraction)."""
    p = p_lo
    while p + 4 <= p_hi:
        g0 = gram[k + alpha[p], l0 + beta[p]:]
        g1 = gram[k + alpha[p + 1], l0 + beta[p + 1]:]
        g2 = gram[k + alpha[p + 2], l0 + beta[p + 2]:]
        g3 = gram[k + alpha[p + 3], l0 + beta[p + 3]:]
        w0, w1, w2, w3 = weight[p], weight[p + 1], weight[p + 2], weight[p + 3]
        for jj in range(width):
            acc[jj] += w0 * g0[jj] + w1 * g1[jj] + w2 * g2[jj] + w3 * g3[jj]
        p += 4
    while p < p_hi:
        g0 = gram[k + alpha[p], l0 + beta[p]:]
        w0 = weight[p]
        for jj in range(width):
            acc[jj] += w0 * g0[jj]
        p += 1


@njit(cache=True, nogil=True)
def _parameter_marks(t, u, k, i, jl, b, width, lm_s0, lm_s1, lam, circular, acc):
    """``acc[:width] +=`` the parameter-distance landmark term of the pieces from row ``k``
    to row ``i`` ending in columns ``jl ..``, step width ``b`` (as :func:`landmark_cost`)."""
    for jj in range(width):
        j = jl + jj
        l = j - b
        slope = (u[j] - u[l]) / (t[i] - t[k])
        cost = 0.0
        for m in range(lm_s0.shape[0]):
            s0 = lm_s0[m]
            if (s0 > t[k] and s0 <= t[i]) or (k == 0 and s0 <= t[0]):
                cost += lam * residual2(u[l] + slope * (s0 - t[k]), lm_s1[m], circular)
        acc[jj] += cost


@njit(cache=True, nogil=True)
def _row_segment(i, lo, hi, t, u, gram, a_sum, b_sum, stencil, marks, lm_flags, contract,
                 H, pred, acc, buf):
    """Fill ``H[i, lo:hi]`` and ``pred[i, lo:hi]`` (already ∞ and -1) over every step."""
    steps, st_start, st_alpha, st_beta, st_w = stencil
    lm_s0, lm_s1, p0, p1, ref0, ref1, col_hit = marks
    lam, point_kind, symmetric, circular = lm_flags
    use_lm = lam > 0.0 and lm_s0.shape[0] > 0
    a_i = a_sum[i]
    for s in range(steps.shape[0]):
        a = steps[s, 0]
        b = steps[s, 1]
        k = i - a
        if k < 0:
            continue
        jl = lo if lo >= b else b
        if jl >= hi:
            continue
        width = hi - jl
        base = a_i - a_sum[k]
        b_hi = b_sum[jl:hi]
        b_lo = b_sum[jl - b:hi - b]
        for jj in range(width):
            acc[jj] = base + (b_hi[jj] - b_lo[jj])
        if contract:
            _add_pieces_fma(gram, k, jl - b, width, st_alpha, st_beta, st_w, st_start[s],
                            st_start[s + 1], acc)
        else:
            _add_pieces_exact(gram, k, jl - b, width, st_alpha, st_beta, st_w, st_start[s],
                              st_start[s + 1], acc)
        if use_lm:
            row_hit = False
            for m in range(lm_s0.shape[0]):
                s0 = lm_s0[m]
                if (s0 > t[k] and s0 <= t[i]) or (k == 0 and s0 <= t[0]):
                    row_hit = True
            if row_hit and not (point_kind or symmetric):
                # the parameter term inline: the same sums as landmark_cost, without a call
                # per cell (a call with this many array arguments cost ~5x the fill)
                _parameter_marks(t, u, k, i, jl, b, width, lm_s0, lm_s1, lam, circular, acc)
            elif row_hit or symmetric:
                for jj in range(width):
                    j = jl + jj
                    if row_hit or col_hit[s, j]:
                        l = j - b
                        slope = (u[j] - u[l]) / (t[i] - t[k])
                        acc[jj] += landmark_cost(t, u, k, l, i, j, slope, lm_s0, lm_s1, lam,
                                                 point_kind, symmetric, circular, p0, p1,
                                                 ref0, ref1, buf)
        prev = H[k, jl - b:hi - b]
        best = H[i, jl:hi]
        arg = pred[i, jl:hi]
        for jj in range(width):
            c = prev[jj] + acc[jj]
            if c < best[jj]:
                best[jj] = c
                arg[jj] = s


@njit(cache=True, nogil=True)
def fill_uniform(t, u, gram, a_sum, b_sum, stencil, marks, lm_flags, band_lo, band_hi,
                 contract, flag, H, pred, i0, i1, j0, j1):
    """Fill rows ``i0 <= i < i1`` and columns ``j0 <= j < j1`` of ``H`` (M + 1, N + 1) and
    ``pred`` within the band ``band_lo[i] <= j <= band_hi[i]``, tile by tile in row order.

    Rows before ``i0`` and, in these rows, columns before ``j0`` must be filled already.
    ``H`` must hold ∞ and ``pred`` -1 where not filled, and ``H[0, 0] = 0``. ``stencil`` is
    ``(steps, start, alpha, beta, weight)`` (see ``dp._stencils``); ``marks`` the landmark
    arrays ``(s0, s1, p0, p1, ref0, ref1, col_hit)``; ``lm_flags``
    ``(lam, point_kind, symmetric, circular)``.

    Without a landmark term (and with ``contract``) each tile row is filled in at most
    three passes a step, the sums in registers (:func:`kernels_block.row_fused`): the
    table and path of :func:`fill_uniform_buffered` bit for bit, in less time.
    """
    acc = np.empty(TILE_COLS)
    buf = np.empty(marks[2].shape[1])
    lam = lm_flags[0]
    fused = contract and not (lam > 0.0 and marks[0].shape[0] > 0)
    # the fused kernel's passes cost a set-up each: wider tiles (RUN_CELLS) pay it less often
    tile_cols = RUN_CELLS if fused else TILE_COLS
    i0 = max(i0, 1)  # row 0 holds only the start node
    for r0 in range(i0, i1, TILE_ROWS):
        r1 = min(i1, r0 + TILE_ROWS)
        for c0 in range(j0, j1, tile_cols):
            c1 = min(j1, c0 + tile_cols)
            for i in range(r0, r1):
                if flag[0] != 0:
                    return
                lo = max(c0, band_lo[i])
                hi = min(c1, band_hi[i] + 1)
                if lo >= hi:
                    continue
                if fused:
                    row_fused(i, lo, hi, gram, a_sum, b_sum, stencil[0], stencil[1],
                              stencil[2], stencil[3], stencil[4], H, pred)
                else:
                    _row_segment(i, lo, hi, t, u, gram, a_sum, b_sum, stencil, marks,
                                 lm_flags, contract, H, pred, acc, buf)


# Not cached: the first solves of a first run call it (core/dp/kernel_tier.py: about a fifth of
# fill_uniform's compiling, row_fused being most of that) while another process compiles
# fill_uniform, and the tests and benchmarks hold the fused kernel against it; cached, the
# warm-up's cache check (runtime/warmup.py) would wait for a kernel that warm solves never call.
@njit(nogil=True)
def fill_uniform_buffered(t, u, gram, a_sum, b_sum, stencil, marks, lm_flags, band_lo,
                          band_hi, contract, flag, H, pred, i0, i1, j0, j1):
    """:func:`fill_uniform` with every row through the buffered :func:`_row_segment` (the
    sums in an L1 buffer, four pieces a pass): the same table and path bit for bit, the
    reference of the fused kernel. It never calls :func:`kernels_block.row_fused`, so
    it compiles without it (the tile walk is therefore written twice)."""
    acc = np.empty(TILE_COLS)
    buf = np.empty(marks[2].shape[1])
    i0 = max(i0, 1)
    for r0 in range(i0, i1, TILE_ROWS):
        r1 = min(i1, r0 + TILE_ROWS)
        for c0 in range(j0, j1, TILE_COLS):
            c1 = min(j1, c0 + TILE_COLS)
            for i in range(r0, r1):
                if flag[0] != 0:
                    return
                lo = max(c0, band_lo[i])
                hi = min(c1, band_hi[i] + 1)
                if lo < hi:
                    _row_segment(i, lo, hi, t, u, gram, a_sum, b_sum, stencil, marks,
                                 lm_flags, contract, H, pred, acc, buf)


# -- any grids, hard constraints -------------------------------------------------------------
@njit(cache=True, nogil=True)
def fill_forced(t, u, gram, a_sum, b_sum, stencil, odd_t, odd_u, marks, lm_flags, row_forced,
                col_forced, row_bar, col_bar, band_lo, band_hi, flag, H, pred):
    """The general-grid fill (``tests/reference/dp.py``'s ``fill_general``: every piece
    merged) row by row and step by step, with the stencil where it applies.

    The same table (to rounding) and the same tie-breaking (steps in order, strict ``<``):
    grids with a few hard-landmark nodes have one common spacing almost everywhere, so a
    step's pieces over a run of columns are the uniform stencil's (``stencil`` for the
    common spacings, :func:`_add_pieces_fma`); a piece over a segment of another width
    (``odd_t`` (M + 1,), ``odd_u`` (N + 1,): running counts of those) is merged instead.
    Arguments otherwise as ``fill_general``.
    """
    steps, st_start, st_alpha, st_beta, st_w = stencil
    lm_s0, lm_s1, p0, p1, ref0, ref1, col_hit = marks
    lam, point_kind, symmetric, circular = lm_flags
    m_nodes = t.shape[0]
    n_nodes = u.shape[0]
    buf = np.zeros(p0.shape[1])
    acc = np.empty(n_nodes)
    use_lm = lam > 0.0 and lm_s0.shape[0] > 0
    for i in range(1, m_nodes):
        lo = max(1, band_lo[i])
        hi = min(n_nodes - 1, band_hi[i]) + 1
        rf = row_forced[i]
        if rf >= 0:
            lo = max(lo, rf)
            hi = min(hi, rf + 1)
        for s in range(steps.shape[0]):
            if flag[0] != 0:  # per step of a row: a row at 6000 samples takes ~0.1 s
                return
            a = steps[s, 0]
            b = steps[s, 1]
            k = i - a
            if k < 0 or row_bar[i - 1] - row_bar[k] != 0:
                continue
            jl = lo if lo >= b else b
            if jl >= hi:
                continue
            width = hi - jl
            base = a_sum[i] - a_sum[k]
            for jj in range(width):
                acc[jj] = base + (b_sum[jl + jj] - b_sum[jl + jj - b])
            regular = odd_t[i] == odd_t[k]
            # the landmark term only where a pair's s0 is in this row span (or, symmetric,
            # its s1 in the piece's columns), as in _row_segment
            row_hit = False
            if use_lm:
                for m in range(lm_s0.shape[0]):
                    s0 = lm_s0[m]
                    if (s0 > t[k] and s0 <= t[i]) or (k == 0 and s0 <= t[0]):
                        row_hit = True
            if regular:
                _add_pieces_fma(gram, k, jl - b, width, st_alpha, st_beta, st_w, st_start[s],
                                st_start[s + 1], acc)
            for jj in range(width):
                j = jl + jj
                l = j - b
                h_prev = H[k, l]
                if h_prev == _INF:
                    continue
                cf = col_forced[j]
                if (cf >= 0 and cf != i) or col_bar[j - 1] - col_bar[l] != 0:
                    continue
                cost = acc[jj]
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


# -- Gram matrix -----------------------------------------------------------------------------
@njit(cache=True, nogil=True)
def gram_rows(q0, q1, r0, r1, out):
    """``out[a, b] = <q0[a], q1[b]>`` for rows ``r0 <= a < r1``; ``q0`` (M, d), ``q1`` (N, d).

    BLAS is slow for the inner dimension d = 2 or 3 (about 9x this loop).
    """
    d = q0.shape[1]
    q1t = np.ascontiguousarray(q1.T)
    for a in range(r0, r1):
        row = out[a]
        row[:] = 0.0
        for c in range(d):
            x = q0[a, c]
            col = q1t[c]
            for b in range(row.shape[0]):
                row[b] += x * col[b]


@njit(cache=True, nogil=True)
def prefix_norms(q, dx, out):
    """``out[0] = 0``, ``out[j + 1] = out[j] + |q[j]|² dx[j]``: the DP's prefix sums of
    ``∫ |q|²`` on a grid of spacings ``dx`` (N,); ``q`` (N, d), ``out`` (N + 1,)."""
    out[0] = 0.0
    acc = 0.0
    for j in range(q.shape[0]):
        s = 0.0
        for c in range(q.shape[1]):
            s += q[j, c] * q[j, c]
        acc += s * dx[j]
        out[j + 1] = acc


# -- path ------------------------------------------------------------------------------------
@njit(cache=True, nogil=True)
def backtrack(pred, steps):
    """Node indices ``(i, j)`` of the optimal path from (0, 0) to the last node, each (P,);
    empty when the last node is unreachable."""
    i = pred.shape[0] - 1
    j = pred.shape[1] - 1
    out_i = np.empty(i + j + 2, dtype=np.int64)
    out_j = np.empty(i + j + 2, dtype=np.int64)
    n = 0
    out_i[n] = i
    out_j[n] = j
    n += 1
    while i > 0 or j > 0:
        s_idx = pred[i, j]
        if s_idx < 0:
            return out_i[:0], out_j[:0]
        i -= steps[s_idx, 0]
        j -= steps[s_idx, 1]
        out_i[n] = i
        out_j[n] = j
        n += 1
    return out_i[:n][::-1].copy(), out_j[:n][::-1].copy()
