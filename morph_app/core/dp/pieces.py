"""Per-piece terms of the DP (paper §3.2, eq. 28): the exact cross term and the landmark term.

Shared by the uniform-grid and the general kernels in :mod:`kernels`. Each function is a
small numba kernel over plain arrays; ``t`` (M + 1,) and ``u`` (N + 1,) are the grids,
``gram[a, b] = <q0[a], q1[b]>`` (M, N).
"""

from __future__ import annotations

import numpy as np

from ..kernel_cache import njit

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
def segment_of(x, xp):
    """The largest ``k < len(xp) - 1`` with ``xp[k] <= x``, by bisection (``xp`` ascending,
    ``xp[0] < x < xp[-1]``)."""
    lo = 0
    hi = xp.shape[0] - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xp[mid] <= x:
            lo = mid
        else:
            hi = mid
    return lo


@njit(cache=True, nogil=True)
def _position(nodes, pts, s, circular, out):
    """Point of the polyline (nodes, pts) at parameter s, written into ``out``."""
    if circular:
        s = s - np.floor(s)
    n = nodes.shape[0]
    # the ends copied by loops: a row-to-row slice assignment compiles numba's shape-error
    # formatting (a second of an empty cache's compiling)
    if s <= nodes[0] or s >= nodes[n - 1]:
        end = 0 if s <= nodes[0] else n - 1
        for c in range(pts.shape[1]):
            out[c] = pts[end, c]
        return
    lo = segment_of(s, nodes)
    hi = lo + 1
    w = (s - nodes[lo]) / (nodes[hi] - nodes[lo])
    for c in range(pts.shape[1]):
        out[c] = pts[lo, c] + w * (pts[hi, c] - pts[lo, c])


@njit(cache=True, nogil=True)
def residual2(x, y, circular):
    r = x - y
    if circular:
        r = r + 0.5
        r = r - np.floor(r) - 0.5
    return r * r


@njit(cache=True, nogil=True)
def _point_distance2(nodes, pts, s, ref, circular, buf):
    """|polyline(s) − ref|² with ``ref`` (d,); ``buf`` (d,) is scratch."""
    _position(nodes, pts, s, circular, buf)
    r2 = 0.0
    for c in range(buf.shape[0]):
        r2 += (buf[c] - ref[c]) ** 2
    return r2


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
                cost += lam * _point_distance2(u, p1, ph, ref1[m], circular, buf)
            else:
                cost += lam * residual2(ph, lm_s1[m], circular)
        if symmetric:
            s1 = lm_s1[m]
            if (s1 > u[l] and s1 <= u[j]) or (l == 0 and s1 <= u[0]):
                back = t[k] + (s1 - u[l]) / slope
                if point_kind:
                    cost += lam * _point_distance2(t, p0, back, ref0[m], circular, buf)
                else:
                    cost += lam * residual2(back, lm_s0[m], circular)
    return cost


@njit(cache=True, nogil=True)
def path_cross(t, u, q0, q1, rows, cols, out):
    """``out = Σ_pieces √φ' dt q1[b] q0[a]ᵀ`` (d, d) along a grid path (Procrustes' matrix).

    ``rows``, ``cols`` (P,): the path's node indices on ``t`` and ``u``, both increasing;
    ``q0`` (M, d), ``q1`` (N, d). The pieces of each link are merged as in
    :func:`cross_term`.
    """
    d = q0.shape[1]
    out[:, :] = 0.0
    for p in range(rows.shape[0] - 1):
        k, l, i, j = rows[p], cols[p], rows[p + 1], cols[p + 1]
        slope = (u[j] - u[l]) / (t[i] - t[k])
        root = np.sqrt(slope)
        inv = 1.0 / slope
        x = t[k]
        a = k
        b = l
        while a < i and b < j:
            ta = t[a + 1]
            tb = t[k] + (u[b + 1] - u[l]) * inv
            nxt = ta if ta < tb else tb
            w = root * (nxt - x)
            for r in range(d):
                for c in range(d):
                    out[r, c] += w * q1[b, r] * q0[a, c]
            x = nxt
            if abs(ta - tb) <= _EPS:
                a += 1
                b += 1
            elif ta < tb:
                a += 1
            else:
                b += 1


@njit(cache=True, nogil=True)
def path_cross_many(t, u, q0, q1s, rows, cols, lengths, out):
    """:func:`path_cross` for ``B`` paths: target ``b`` is ``q1s[b]`` (N, d), its path
    ``rows[b, :lengths[b]]``, ``cols[b, :lengths[b]]``; ``out`` (B, d, d)."""
    for b in range(q1s.shape[0]):
        n = lengths[b]
        path_cross(t, u, q0, q1s[b], rows[b, :n], cols[b, :n], out[b])
