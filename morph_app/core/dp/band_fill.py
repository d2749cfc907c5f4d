"""The uniform-grid DP table stored only where the band is, the Gram matrix per tile.

:func:`kernels.fill_uniform` keeps ``H`` and ``pred`` as full (M + 1) × (N + 1) arrays and
reads a full (M × N) Gram matrix: 18 bytes a cell, 1.8 GB at N = 10 000 even where the band
of the coarse-to-fine pass keeps a tenth of the cells. Here row ``i`` of the table holds only
its band's columns ``lo[i] .. hi[i]``, one after another in flat arrays (``offsets[i]`` is
where row ``i`` starts), and the Gram entries a tile of the fill reads are computed into a
tile-sized buffer as the tile starts (a few thousand products against the tile's million
piece terms). That is 10 bytes a band cell and nothing per grid cell.

The sums are :func:`kernels.fill_uniform`'s, in the same order (the same piece kernels
on Gram entries computed the same way), so the table is the dense fill's within the band,
bit for bit (``tests/core/test_dp_band_fill.py``). A cell whose predecessor row holds no
column ``j - b`` is skipped, as the dense fill finds it ∞ there.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..kernel_cache import njit
from .band import Band
from .cancel import CancelFlag
from .fill import MAX_WORKERS, PARALLEL_MIN_WORK, WATCH_MIN_WORK, workers
from .kernels import TILE_COLS, TILE_ROWS, _add_pieces_exact, _add_pieces_fma, _parameter_marks
from .parallel import fill_uniform_pipelined
from .pieces import landmark_cost

__all__ = ["BandedTable", "CELL_BYTES", "available_bytes", "check_fits", "fill_banded",
           "banded_table"]

#: bytes per stored cell: ``H`` (float64) and ``pred`` (int16)
CELL_BYTES = 10


def available_bytes() -> int | None:
    """Memory the system can still give (``MemAvailable`` of /proc/meminfo), or None."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_fits(band: Band, what: str) -> None:
    """An InputError, in words, where the table of ``band`` would not fit in free memory."""
    need = band.cells() * CELL_BYTES
    free = available_bytes()
    if free is not None and need > 0.8 * free:
        raise InputError(
            f"the {what} needs {need / 1e9:.1f} GB ({band.cells():,} cells of "
            f"{CELL_BYTES} bytes) but {free / 1e9:.1f} GB are free; use fewer samples or "
            "exact=False (the coarse-to-fine band)")


@njit(cache=True, nogil=True)
def _gram_tile(q0, q1t, a0, a1, b0, b1, out):
    """``out[a - a0, b - b0] = <q0[a], q1[b]>`` for ``a0 <= a < a1``, ``b0 <= b < b1``, summed
    as :func:`kernels.gram_rows` does (``q1t`` is ``q1`` transposed, (d, N))."""
    d = q0.shape[1]
    for a in range(a0, a1):
        row = out[a - a0]
        for b in range(b1 - b0):
            row[b] = 0.0
        for c in range(d):
            x = q0[a, c]
            col = q1t[c]
            for b in range(b0, b1):
                row[b - b0] += x * col[b]


@njit(cache=True, nogil=True)
def _banded_row(i, seg_lo, seg_hi, t, u, gram, g_row0, g_col0, a_sum, b_sum, stencil, marks,
                lm_flags, contract, lo, hi, offsets, H, pred, acc, buf):
    """Fill row ``i``, columns ``seg_lo <= j < seg_hi`` (within its band) over every step;
    ``gram[r - g_row0, c - g_col0]`` holds the Gram entries of the tile."""
    steps, st_start, st_alpha, st_beta, st_w = stencil
    lm_s0, lm_s1, p0, p1, ref0, ref1, col_hit = marks
    lam, point_kind, symmetric, circular = lm_flags
    use_lm = lam > 0.0 and lm_s0.shape[0] > 0
    a_i = a_sum[i]
    row_i = offsets[i] - lo[i]
    for s in range(steps.shape[0]):
        a = steps[s, 0]
        b = steps[s, 1]
        k = i - a
        if k < 0:
            continue
        # columns j whose predecessor j - b lies in row k's band
        jl = max(seg_lo, b, lo[k] + b)
        jh = min(seg_hi, hi[k] + b + 1)
        if jl >= jh:
            continue
        width = jh - jl
        base = a_i - a_sum[k]
        for jj in range(width):
            acc[jj] = base + (b_sum[jl + jj] - b_sum[jl - b + jj])
        if contract:
            _add_pieces_fma(gram, k - g_row0, jl - b - g_col0, width, st_alpha, st_beta, st_w,
                            st_start[s], st_start[s + 1], acc)
        else:
            _add_pieces_exact(gram, k - g_row0, jl - b - g_col0, width, st_alpha, st_beta,
                              st_w, st_start[s], st_start[s + 1], acc)
        if use_lm:
            row_hit = False
            for m in range(lm_s0.shape[0]):
                s0 = lm_s0[m]
                if (s0 > t[k] and s0 <= t[i]) or (k == 0 and s0 <= t[0]):
                    row_hit = True
            if row_hit and not (point_kind or symmetric):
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
        prev0 = offsets[k] - lo[k] + jl - b
        cur0 = row_i + jl
        for jj in range(width):
            c = H[prev0 + jj] + acc[jj]
            if c < H[cur0 + jj]:
                H[cur0 + jj] = c
                pred[cur0 + jj] = s


@njit(cache=True, nogil=True)
def fill_banded(t, u, q0, q1t, a_sum, b_sum, stencil, marks, lm_flags, lo, hi, offsets,
                contract, flag, H, pred, i0, i1, j0, j1):
    """Fill rows ``i0 <= i < i1``, columns ``j0 <= j < j1`` of the banded table ``H``,
    ``pred`` (flat, row ``i`` at ``offsets[i]`` holding columns ``lo[i] .. hi[i]``), tile by
    tile in row order; arguments otherwise as :func:`kernels.fill_uniform`'s, with the
    SRVs ``q0`` (M, d) and ``q1t`` (d, N) instead of the Gram matrix."""
    steps = stencil[0]
    max_a = 1
    max_b = 1
    for s in range(steps.shape[0]):
        max_a = max(max_a, steps[s, 0])
        max_b = max(max_b, steps[s, 1])
    acc = np.empty(TILE_COLS)
    buf = np.empty(marks[2].shape[1])
    gram = np.empty((TILE_ROWS + max_a, TILE_COLS + max_b))
    i0 = max(i0, 1)  # row 0 holds only the start node
    for r0 in range(i0, i1, TILE_ROWS):
        r1 = min(i1, r0 + TILE_ROWS)
        strip_lo = lo[r0]
        strip_hi = hi[r0]
        for i in range(r0, r1):
            strip_lo = min(strip_lo, lo[i])
            strip_hi = max(strip_hi, hi[i])
        c_first = max(j0, strip_lo)
        c_last = min(j1, strip_hi + 1)
        for c0 in range(c_first, c_last, TILE_COLS):
            c1 = min(c_last, c0 + TILE_COLS)
            # the Gram entries this tile reads: segments r0 - max_a .. r1 - 2 of the source,
            # c0 - max_b .. c1 - 2 of the target
            g_row0 = max(r0 - max_a, 0)
            g_col0 = max(c0 - max_b, 0)
            _gram_tile(q0, q1t, g_row0, r1 - 1, g_col0, c1 - 1, gram)
            for i in range(r0, r1):
                if flag[0] != 0:
                    return
                seg_lo = max(c0, lo[i])
                seg_hi = min(c1, hi[i] + 1)
                if seg_lo < seg_hi:
                    _banded_row(i, seg_lo, seg_hi, t, u, gram, g_row0, g_col0, a_sum, b_sum,
                                stencil, marks, lm_flags, contract, lo, hi, offsets, H, pred,
                                acc, buf)


@njit(cache=True, nogil=True)
def _backtrack_banded(pred, offsets, lo, hi, steps, last_col):
    """Node indices ``(i, j)`` of the optimal path, each (P,); empty where none."""
    i = offsets.shape[0] - 2
    j = last_col
    out_i = np.empty(i + j + 2, dtype=np.int64)
    out_j = np.empty(i + j + 2, dtype=np.int64)
    n = 0
    out_i[n] = i
    out_j[n] = j
    n += 1
    while i > 0 or j > 0:
        if j < lo[i] or j > hi[i]:
            return out_i[:0], out_j[:0]
        s_idx = pred[offsets[i] + j - lo[i]]
        if s_idx < 0:
            return out_i[:0], out_j[:0]
        i -= steps[s_idx, 0]
        j -= steps[s_idx, 1]
        out_i[n] = i
        out_j[n] = j
        n += 1
    return out_i[:n][::-1].copy(), out_j[:n][::-1].copy()


@dataclass(frozen=True)
class BandedTable:
    """A filled banded table: row ``i`` holds columns ``band.lo[i] .. band.hi[i]``.

    Attributes
    ----------
    band : Band
    offsets : (M + 2,) int64 array
        Row ``i`` is ``H[offsets[i]:offsets[i + 1]]``.
    H : (cells,) float array
        Least cost from the start to each cell (∞: unreachable).
    pred : (cells,) int16 array
        Index of the last step into each cell (-1: none).
    n_cols : int
        Columns of the full grid (N + 1).
    """

    band: Band
    offsets: np.ndarray
    H: np.ndarray
    pred: np.ndarray
    n_cols: int

    @property
    def cost(self) -> float:
        """The optimum: the value of the last node."""
        return float(self.H[-1]) if self.band.hi[-1] == self.n_cols - 1 else np.inf

    def path(self, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Row and column indices ``(ii, jj)`` of the optimal path, each (P,); empty: none."""
        return _backtrack_banded(self.pred, self.offsets, self.band.lo, self.band.hi, steps,
                                 self.n_cols - 1)

    def row(self, i: int) -> tuple[int, np.ndarray]:
        """First column and values (a view) of row ``i``."""
        return int(self.band.lo[i]), self.H[self.offsets[i]:self.offsets[i + 1]]

    def dense(self) -> np.ndarray:
        """The full (M + 1, N + 1) table, ∞ outside the band (for tests and small grids)."""
        out = np.full((len(self.band.lo), self.n_cols), np.inf)
        for i in range(len(self.band.lo)):
            first, values = self.row(i)
            out[i, first:first + len(values)] = values
        return out


def banded_table(band: Band, n_cols: int) -> BandedTable:
    """A fresh table for ``band``: ∞ and -1 everywhere but ``H = 0`` at the start node."""
    widths = band.hi - band.lo + 1
    offsets = np.zeros(len(widths) + 1, dtype=np.int64)
    np.cumsum(widths, out=offsets[1:])
    H = np.full(int(offsets[-1]), np.inf)
    pred = np.full(int(offsets[-1]), -1, dtype=np.int16)
    H[0] = 0.0  # band.lo[0] == 0: row 0 starts at the start node
    return BandedTable(band=band, offsets=offsets, H=H, pred=pred, n_cols=int(n_cols))


# the fill's policy (cores, cancel watcher) is dp_fill's, for the same work
def fill_band_table(g, stencil: tuple, lm, band: Band, parallel: bool | None, cancel,
                    contract: bool = True) -> BandedTable:
    """The banded table of ``band`` on uniform grids, filled.

    Parameters
    ----------
    g : dp_prepare.Grids
        Grids, SRVs and prefix sums (its Gram matrix is not read and may be empty).
    stencil, lm
        As for :func:`fill.fill_band`.
    band : Band
        Columns ``lo[i] .. hi[i]`` of each row (``lo[0] == 0``, ``hi[-1] == N``).
    parallel : bool, optional
        All cores (True), one (False), or by size (None); only a full band is split.
    cancel : object with ``is_set()``, optional
        Polled while the table fills; :class:`~morph_app.core.errors.Cancelled` once set.
    contract : bool
        False: the uncontracted sums (the tests' reference).
    """
    n_cols = len(g.u)
    table = banded_table(band, n_cols)
    work = band.cells() * (len(stencil[2]) + 2 * len(stencil[0]))
    full = bool(np.all(band.lo == 0) and np.all(band.hi == n_cols - 1))
    if parallel is None:
        parallel = work >= PARALLEL_MIN_WORK
    n_workers = min(workers(), MAX_WORKERS) if parallel and full else 1
    q1t = np.ascontiguousarray(g.q1.T)
    with CancelFlag(cancel, watch=work >= WATCH_MIN_WORK) as flag:
        args = (g.t, g.u, g.q0, q1t, g.a_sum, g.b_sum, stencil, lm.marks, lm.flags, band.lo,
                band.hi, table.offsets, contract, flag.array, table.H, table.pred)
        if n_workers > 1:
            fill_uniform_pipelined(args, len(g.t), n_cols, n_workers, kernel=fill_banded)
        else:
            fill_banded(*args, 1, len(g.t), 0, n_cols)
        flag.check()
    return table
