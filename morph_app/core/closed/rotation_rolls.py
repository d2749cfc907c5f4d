"""Procrustes rotations for DP paths against many rolls of a target, each on its own grid.

:func:`~morph_app.core.rotation.path_rotations` batches paths against targets on one grid;
with hard landmarks every roll of the closed search has its own grid (the rolled landmark
targets are nodes), and there it takes :func:`~morph_app.core.rotation.path_rotation` one
by one (finding each path's nodes twice). :func:`path_rotations_each` finds them once and
runs the integrals of all paths on grids of one size in one kernel call
(:func:`path_cross_each`, :func:`~morph_app.core.dp.pieces.path_cross` per path): the same
matrices, so the same rotations as ``path_rotation``.
"""

from __future__ import annotations

import numpy as np

from ..dp.pieces import path_cross
from ..kernel_cache import njit
from ..rotation import kabsch, path_nodes, path_rotation
from ..sampling import SampledCurve

__all__ = ["path_cross_each", "path_rotations_each"]


@njit(cache=True, nogil=True)
def path_cross_each(t, us, q0, q1s, rows, cols, lengths, out):
    """:func:`~morph_app.core.dp.pieces.path_cross` for ``B`` paths, each on its own target
    grid: ``us`` (B, N + 1), ``q1s`` (B, N, d), the path ``rows[b, :lengths[b]]``,
    ``cols[b, :lengths[b]]`` (B, P); ``t`` (M + 1,), ``q0`` (M, d); ``out`` (B, d, d)."""
    for b in range(us.shape[0]):
        n = lengths[b]
        path_cross(t, us[b], q0, q1s[b], rows[b, :n], cols[b, :n], out[b])


def path_rotations_each(source: SampledCurve, targets: list[SampledCurve],
                        paths: list) -> list[np.ndarray]:
    """:func:`~morph_app.core.rotation.path_rotation` of each path against its target.

    Parameters
    ----------
    source : SampledCurve
    targets : list of SampledCurve
        Any grids (those of one size share a kernel call).
    paths : list of ((P,) array, (P,) array)
        One DP path ``(t, u)`` per target, its vertices on the grids.

    Returns
    -------
    list of (d, d) arrays
    """
    out: list[np.ndarray | None] = [None] * len(targets)
    groups: dict[int, list[tuple[int, np.ndarray, np.ndarray]]] = {}
    for b, (tgt, (t, u)) in enumerate(zip(targets, paths, strict=True)):
        nodes = path_nodes(source.params, tgt.params, t, u)
        if nodes is None:  # off the grids: path_rotation's own fallback
            out[b] = path_rotation(source, tgt, t, u)
        else:
            groups.setdefault(len(tgt.params), []).append((b, *nodes))
    q0 = np.ascontiguousarray(source.q)
    d = q0.shape[1]
    for members in groups.values():
        count = len(members)
        longest = max(len(r) for _, r, _ in members)
        rows = np.zeros((count, longest), dtype=np.int64)
        cols = np.zeros((count, longest), dtype=np.int64)
        lengths = np.zeros(count, dtype=np.int64)
        for k, (_, r, c) in enumerate(members):
            rows[k, :len(r)] = r
            cols[k, :len(c)] = c
            lengths[k] = len(r)
        cross = np.empty((count, d, d))
        path_cross_each(source.params, np.stack([targets[b].params for b, _, _ in members]),
                        q0, np.stack([targets[b].q for b, _, _ in members]), rows, cols,
                        lengths, cross)
        for (b, _, _), c in zip(members, cross, strict=True):
            out[b] = kabsch(c)
    return [rot for rot in out if rot is not None]  # each target's, in order (all set)
