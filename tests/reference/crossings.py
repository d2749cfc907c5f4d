"""Self-crossings by the plain definition: every pair of segments, exact rational arithmetic
(the reference of :func:`morph_app.animation.crossings.self_crossings`)."""

from fractions import Fraction

import numpy as np

__all__ = ["reference_crossings", "segments_meet"]


def _orient(p, q, r):
    return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])


def _sign(x):
    return (x > 0) - (x < 0)


def _on_segment(p, q, r):
    """r, collinear with pq, lies on the segment pq."""
    return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])


def segments_meet(p, q, r, s):
    """The closed segments pq and rs share a point (exact for Fractions)."""
    d1, d2 = _sign(_orient(p, q, r)), _sign(_orient(p, q, s))
    d3, d4 = _sign(_orient(r, s, p)), _sign(_orient(r, s, q))
    if d1 * d2 < 0 and d3 * d4 < 0:
        return True
    return ((d1 == 0 and _on_segment(p, q, r)) or (d2 == 0 and _on_segment(p, q, s))
            or (d3 == 0 and _on_segment(r, s, p)) or (d4 == 0 and _on_segment(r, s, q)))


def reference_crossings(points, closed):
    """All pairs, in Fractions; same definition as ``self_crossings``."""
    pts = [tuple(Fraction(float(c)) for c in p) for p in np.asarray(points, dtype=float)]
    n = len(pts)
    segs = []  # (input index, start, end) of the nonzero segments
    last = n if closed else n - 1
    for k in range(last):
        a, b = pts[k], pts[(k + 1) % n]
        if a != b:
            segs.append((k, a, b))
    m = len(segs)
    out = []
    for u in range(m):
        for v in range(u + 1, m):
            (i, p, q), (j, r, s) = segs[u], segs[v]
            if v == u + 1 or (closed and m > 2 and u == 0 and v == m - 1):
                # neighbours share a point: only a fold back counts
                first, second = (segs[u], segs[v]) if v == u + 1 else (segs[v], segs[u])
                a, b, c = first[1], first[2], second[2]
                fold = _orient(a, b, c) == 0 and (
                    (a[0] - b[0]) * (c[0] - b[0]) + (a[1] - b[1]) * (c[1] - b[1]) > 0)
                if fold:
                    out.append((i, j))
            elif segments_meet(p, q, r, s):
                out.append((i, j))
    return sorted(out)
