"""A plain-Python DP (merging and loops, no numba) and a brute force, the references the
numba kernels are tested against (test_dp_kernels.py, test_energy_dp.py), and
:func:`fill_general`, the general-grid fill with every piece merged (plain numba loops, not
cached), the reference of ``morph_app.core.dp.kernels.fill_forced`` (test_closed_hard.py)."""

import itertools
from math import gcd

import numpy as np
from numba import njit

from morph_app.core.dp.pieces import cross_term, landmark_cost
from morph_app.core.landmarks import LandmarkKind

__all__ = ["at", "elastic_piece", "landmark_piece", "reference_dp", "all_paths", "fill_general"]


def at(params, pts, s):
    """The polyline ``pts`` at parameter ``s``, ``(d,)``."""
    return np.array([np.interp(s, params, pts[:, c]) for c in range(pts.shape[1])])


def elastic_piece(src, tgt, k, l, i, j):
    """Exact elastic cost of the linear piece (k, l) -> (i, j), by plain merging."""
    t, u = src.params, tgt.params
    slope = (u[j] - u[l]) / (t[i] - t[k])
    pts = sorted(set(t[k:i + 1]) | {t[k] + (x - u[l]) / slope for x in u[l:j + 1]})
    cost = 0.0
    for a, b in itertools.pairwise(pts):
        if b - a <= 1e-15:
            continue
        mid = 0.5 * (a + b)
        q0 = src.q[min(np.searchsorted(t, mid, side="right") - 1, len(src.q) - 1)]
        um = u[l] + slope * (mid - t[k])
        q1 = tgt.q[min(np.searchsorted(u, um, side="right") - 1, len(tgt.q) - 1)]
        cost += (b - a) * np.sum((q0 - np.sqrt(slope) * q1) ** 2)
    return cost


def landmark_piece(src, tgt, k, l, i, j, term):
    """λ times the squared distances of the pairs this piece decides (eq. 28)."""
    t, u = src.params, tgt.params
    slope = (u[j] - u[l]) / (t[i] - t[k])
    point = term.kind is LandmarkKind.POINT
    cost = 0.0
    for s0, s1 in zip(term.s0, term.s1, strict=True):
        if t[k] < s0 <= t[i] or (k == 0 and s0 <= t[0]):
            ph = u[l] + slope * (s0 - t[k])
            r = (at(u, tgt.points, ph) - at(u, tgt.points, s1)) if point else ph - s1
            cost += term.lam * np.sum(np.square(r))
        if term.symmetric and (u[l] < s1 <= u[j] or (l == 0 and s1 <= u[0])):
            back = t[k] + (s1 - u[l]) / slope
            r = (at(t, src.points, back) - at(t, src.points, s0)) if point else back - s0
            cost += term.lam * np.sum(np.square(r))
    return cost


def reference_dp(src, tgt, nbhd, term=None, forced=()):
    """Least cost and path; ``forced`` node pairs ``(r, c)`` must be vertices, and no piece
    may jump over a forced row or column."""
    m, n = len(src.params), len(tgt.params)
    rows = {r: c for r, c in forced}
    cols = {c: r for r, c in forced}
    steps = [(a, b) for a in range(1, nbhd + 1) for b in range(1, nbhd + 1) if gcd(a, b) == 1]
    H = np.full((m, n), np.inf)
    H[0, 0] = 0.0
    pred = {}
    for i in range(1, m):
        for j in range(1, n):
            if rows.get(i, j) != j or cols.get(j, i) != i:
                continue
            for a, b in steps:
                k, l = i - a, j - b
                if k < 0 or l < 0 or not np.isfinite(H[k, l]):
                    continue
                if any(k < r < i for r in rows) or any(l < c < j for c in cols):
                    continue
                c = H[k, l] + elastic_piece(src, tgt, k, l, i, j)
                if term is not None:
                    c += landmark_piece(src, tgt, k, l, i, j, term)
                if c < H[i, j]:
                    H[i, j] = c
                    pred[i, j] = (k, l)
    path = [(m - 1, n - 1)]
    while path[-1] != (0, 0):
        path.append(pred[path[-1]])
    path = np.array(path[::-1])
    return H[-1, -1], src.params[path[:, 0]], tgt.params[path[:, 1]]


def all_paths(m, n, steps):
    out = []

    def walk(i, j, acc):
        if (i, j) == (m - 1, n - 1):
            out.append(np.array(acc))
            return
        for a, b in steps:
            if i + a < m and j + b < n:
                acc.append((i + a, j + b))
                walk(i + a, j + b, acc)
                acc.pop()

    walk(0, 0, [(0, 0)])
    return out


@njit(nogil=True)
def fill_general(t, u, gram, a_sum, b_sum, steps, marks, lm_flags, row_forced, col_forced,
                 row_bar, col_bar, band_lo, band_hi, flag, H, pred):
    """Fill ``H`` and ``pred`` on any grids with hard constraints (prepared as for
    :func:`fill_uniform`).

    ``row_forced[i]``: the only column row ``i`` may use (-1: any), ``col_forced`` likewise;
    ``row_bar``, ``col_bar``: running counts of forced rows and columns, so that a piece that
    would jump over a hard landmark's row or column is refused. Row ``i`` fills only columns
    ``band_lo[i] <= j <= band_hi[i]`` (each (M + 1,); the rest stay ∞).
    """
    lm_s0, lm_s1, p0, p1, ref0, ref1, _ = marks
    lam, point_kind, symmetric, circular = lm_flags
    m_nodes = t.shape[0]
    n_nodes = u.shape[0]
    buf = np.zeros(p0.shape[1])
    use_lm = lam > 0.0 and lm_s0.shape[0] > 0
    n_steps = steps.shape[0]
    for i in range(1, m_nodes):
        rf = row_forced[i]
        for j in range(max(1, band_lo[i]), min(n_nodes - 1, band_hi[i]) + 1):
            if flag[0] != 0:  # a row at 6000 samples, neighbourhood 30, takes ~0.2 s
                return
            if rf >= 0 and rf != j:
                continue
            cf = col_forced[j]
            if cf >= 0 and cf != i:
                continue
            best = np.inf
            arg = -1
            for s_idx in range(n_steps):
                k = i - steps[s_idx, 0]
                l = j - steps[s_idx, 1]
                if k < 0 or l < 0:
                    continue
                h_prev = H[k, l]
                if h_prev == np.inf:
                    continue
                if row_bar[i - 1] - row_bar[k] != 0 or col_bar[j - 1] - col_bar[l] != 0:
                    continue
                cost = h_prev + (a_sum[i] - a_sum[k]) + (b_sum[j] - b_sum[l])
                slope = (u[j] - u[l]) / (t[i] - t[k])
                cost -= 2.0 * np.sqrt(slope) * cross_term(t, u, gram, k, l, i, j, slope)
                if use_lm:
                    cost += landmark_cost(t, u, k, l, i, j, slope, lm_s0, lm_s1, lam,
                                          point_kind, symmetric, circular, p0, p1, ref0,
                                          ref1, buf)
                if cost < best:
                    best = cost
                    arg = s_idx
            H[i, j] = best
            pred[i, j] = arg
