"""DP paths and grids by plain search: the references of the path-index kernels and of the
closed search's reachability check."""

from __future__ import annotations

import numpy as np

from morph_app.core.dp.solve import step_set

__all__ = ["band_reference", "path_nodes_reference", "path_touches_band_reference",
           "hard_path_reachable"]


def band_reference(t, u, guide, width, vector=4):
    """The band of ``morph_app.core.dp.band.band_rows`` by numpy: ``width`` columns either
    side of the guide's column (``np.interp``), clipped, the corners pinned, then each row
    widened one column at a time to a multiple of ``vector`` columns (up while the grid
    allows, then down). Returns ``(lo, hi)``."""
    gt, gu = (np.asarray(g, dtype=float) for g in guide)
    n = len(u)
    centre = np.interp(np.interp(t, gt, gu), u, np.arange(n, dtype=float))
    lo = np.clip(np.floor(centre) - width, 0, n - 1).astype(np.int64)
    hi = np.clip(np.ceil(centre) + width, 0, n - 1).astype(np.int64)
    lo[0], hi[-1] = 0, n - 1
    for i in range(len(t)):
        while (hi[i] - lo[i] + 1) % vector and hi[i] < n - 1:
            hi[i] += 1
        while (hi[i] - lo[i] + 1) % vector and lo[i] > 0:
            lo[i] -= 1
    return lo, hi


def path_nodes_reference(t_grid, u_grid, t, u):
    """The grid nodes (rows, cols) a path's vertices sit on, by search (None: off the grid or
    not strictly increasing), the reference of ``morph_app.core.rotation.path_nodes``."""
    rows = np.searchsorted(t_grid, t)
    cols = np.searchsorted(u_grid, u)
    if rows.max(initial=0) >= len(t_grid) or cols.max(initial=0) >= len(u_grid):
        return None
    if not (np.array_equal(t_grid[rows], t) and np.array_equal(u_grid[cols], u)):
        return None
    if np.any(np.diff(rows) <= 0) or np.any(np.diff(cols) <= 0):
        return None
    return rows, cols


def path_touches_band_reference(ii, jj, band, n_cols):
    """Whether a path's inner nodes touch the band's inner edge, by slicing: the reference of
    ``morph_app.core.dp.band.path_touches_band``."""
    if len(ii) == 0:
        return True
    i, j = ii[1:-1], jj[1:-1]
    lo, hi = band.lo[i], band.hi[i]
    return bool(np.any(((j <= lo) & (lo > 0)) | ((j >= hi) & (hi < n_cols - 1))))


def hard_path_reachable(di, dj, k):
    """Whether the step set of neighbourhood ``k`` reaches (di, dj) from (0, 0), by search."""
    steps = {tuple(s) for s in step_set(k)}
    reach = {(0, 0)}
    frontier = [(0, 0)]
    while frontier:
        a, b = frontier.pop()
        for s, t in steps:
            nxt = (a + s, b + t)
            if nxt[0] <= di and nxt[1] <= dj and nxt not in reach:
                reach.add(nxt)
                frontier.append(nxt)
    return (di, dj) in reach
