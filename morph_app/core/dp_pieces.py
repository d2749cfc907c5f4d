"""Per-piece terms of the DP (paper §3.2, eq. 28): the exact cross term and the landmark term.

Shared by the uniform-grid and the general kernels in :mod:`dp_kernels`. Each function is a
small numba kernel over plain arrays; ``t`` (M + 1,) and ``u`` (N + 1,) are the grids,
``gram[a, b] = <q0[a], q1[b]>`` (M, N).
"""

from __future__ import annotations

import numpy as np
from numba import njit

_EPS = 1e-13


@njit(cache=True, nogil=True)
def cross_term(t, u, gram, k, l, i, j, slope):
    """∫_{t_k}^{t_i} <q0(t), q1(φ(t))> dt for the linear φ from (t_k, u_l) to (t_i, u_j).

    The pieces are found by merging both grids.
    """
    inv = 1.0 / slope
    x = t[k]
    a = k
    b = l
    total = 0.0
    while a < i and b < j:
        ta = t[a + 1]
        tb = t[k] + (u[b + 1] - u[l]) * inv
        nxt = ta if ta < tb else tb
        total += (nxt - x) * gram[a, b]
        x = nxt
        if abs(ta - tb) <= _EPS:
            a += 1
            b += 1
        elif ta < tb:
            a += 1
        else:
            b += 1
    return total


@njit(cache=True, nogil=True)
def _position(nodes, pts, s, circular, out):
    """Point of the polyline (nodes, pts) at parameter s, written into ``out``."""
    if circular:
        s = s - np.floor(s)
    if s <= nodes[0]:
        out[:] = pts[0]
        return
    n = nodes.shape[0]
    if s >= nodes[n - 1]:
        out[:] = pts[n - 1]
        return
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if nodes[mid] <= s:
            lo = mid
        else:
            hi = mid
    w = (s - nodes[lo]) / (nodes[hi] - nodes[lo])
    for c in range(pts.shape[1]):
        out[c] = pts[lo, c] + w * (pts[hi, c] - pts[lo, c])


@njit(cache=True, nogil=True)
def _residual2(x, y, circular):
    r = x - y
    if circular:
        r = r + 0.5
        r = r - np.floor(r) - 0.5
    return r * r


@njit(cache=True, nogil=True)
def landmark_cost(t, u, k, l, i, j, slope, lm_s0, lm_s1, lam, point_kind, symmetric,
                  circular, p0, p1, ref0, ref1, buf):
    """λ Σ FM for the landmarks whose s0 lies in this piece (and s1, when symmetric).

    ``p0``, ``p1`` (M + 1, d), (N + 1, d): node positions; ``ref0``, ``ref1`` (L, d): the
    landmarks' points; ``buf`` (d,): scratch.
    """
    cost = 0.0
    for m in range(lm_s0.shape[0]):
        s0 = lm_s0[m]
        if (s0 > t[k] and s0 <= t[i]) or (k == 0 and s0 <= t[0]):
            ph = u[l] + slope * (s0 - t[k])
            if point_kind:
                _position(u, p1, ph, circular, buf)
                r2 = 0.0
                for c in range(buf.shape[0]):
                    r2 += (buf[c] - ref1[m, c]) ** 2
                cost += lam * r2
            else:
                cost += lam * _residual2(ph, lm_s1[m], circular)
        if symmetric:
            s1 = lm_s1[m]
            if (s1 > u[l] and s1 <= u[j]) or (l == 0 and s1 <= u[0]):
                back = t[k] + (s1 - u[l]) / slope
                if point_kind:
                    _position(t, p0, back, circular, buf)
                    r2 = 0.0
                    for c in range(buf.shape[0]):
                        r2 += (buf[c] - ref0[m, c]) ** 2
                    cost += lam * r2
                else:
                    cost += lam * _residual2(back, lm_s0[m], circular)
    return cost
