"""Compiled choice of continuous Euler solutions, for long takes (numba).

:func:`morph_app.motion.rotations.quat_to_euler` picks, frame after frame, the one of two
Tait–Bryan solutions (and their whole-turn shifts) nearest the previous frame's. That
choice is sequential; in plain Python it costs about a millisecond per 1 000 frames and
joint, which dominates writing a 6 000-frame blend. This module is imported only for takes
of at least :data:`rotations.COMPILED_FROM` frames, so short clips never load numba.
"""

from __future__ import annotations

import numpy as np

from ..core.kernel_cache import njit

__all__ = ["continuous_branch"]


@njit(cache=True, nogil=True)
def continuous_branch(sol1: np.ndarray, sol2: np.ndarray, n: int, prev: np.ndarray,
                      has_prev: bool) -> np.ndarray:  # pragma: no cover - compiled
    """(F, 3) radians: per frame the solution (``sol1`` or ``sol2``, (F, 3), each shifted
    by whole turns towards the previous frame's) nearest the previous frame on the first
    ``n`` axes; with ``n < 3`` the one whose missing angles are nearer 0 first. ``prev``
    (3,) is the angle set the first frame is measured from when ``has_prev``.

    The same arithmetic, in the same order, as ``rotations._continuous_branch``.
    """
    frames = sol1.shape[0]
    out = np.empty((frames, 3))
    two_pi = 2.0 * np.pi
    p = prev.copy()
    have = has_prev
    c = np.empty((2, 3))
    for f in range(frames):
        for k in range(3):
            c[0, k] = sol1[f, k]
            c[1, k] = sol2[f, k]
        if have:
            for i in range(2):
                for k in range(3):
                    x = c[i, k]
                    c[i, k] = x + two_pi * np.rint((p[k] - x) / two_pi)
        chosen = -1
        if n < 3:
            r1 = 0.0
            r2 = 0.0
            for k in range(n, 3):
                r1 += 1.0 - np.cos(c[0, k])
                r2 += 1.0 - np.cos(c[1, k])
            if abs(r1 - r2) > 1e-9 or not have:
                chosen = 0 if r1 <= r2 else 1
        if chosen < 0:
            if not have:
                chosen = 0
            else:
                d1 = 0.0
                d2 = 0.0
                for k in range(n):
                    d1 += abs(c[0, k] - p[k])
                    d2 += abs(c[1, k] - p[k])
                chosen = 0 if d1 <= d2 else 1
        for k in range(3):
            p[k] = c[chosen, k]
            out[f, k] = p[k]
        have = True
    return out
