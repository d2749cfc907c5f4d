"""The DP value of many seeds at a ring of fixed rotations, in one kernel call (plane curves).

For plane curves the Gram entry of the source SRV segment ``a`` and the target's segment
``b`` turned by θ is ``cos θ · <q0[a], q1[b]> + sin θ · <q0[a], J q1[b]>`` (``J`` the quarter
turn), and the rest of a DP step's cost (the two norms) does not depend on θ. So a step's
piece sums over a cell are two numbers for all rotations at once, and the DPs of the
``RING_TURNS`` rotations differ only in their running minima, which :func:`ring_values`
keeps side by side (the rotation innermost: three vectors where the CPU has AVX-512). A
target rolled by a whole number of samples has the same piece sums with its columns
shifted, so the sums are
computed once per *base* (a seed's offset within one sample) on two turns of columns and
every seed of that base reads them at its shift: two bases for the screened seeds at
N = 100 on 50 samples (48 seeds: about 4 ms), one per seed where N is not a multiple of the
screen's grid (N = 97 or 101, 48 seeds: 48 bases, about 8 ms).

This is the closed search's fixed-rotation screen (``core/closed/search.py``, docs/design.md
§3): every screened seed at every rotation of the ring follows the warp, where a seed's own
unwarped Procrustes rotation jumps from seed to seed. The values are those of the full-grid
DP of each turned, rolled base (``tests/core/test_rotation_ring.py`` holds them to the lean
DP's), not its paths.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from ..dp.kernels import gram_rows, prefix_norms
from ..dp.kernels_block import _at1, _at2, _shift
from ..errors import InternalError
from ..kernel_cache import njit

__all__ = ["RING_MAX_NODES", "RING_TURNS", "RingTargets", "ring_targets", "ring_turns",
           "ring_values"]

#: rotations of the ring (compiled into the kernel: its lanes)
RING_TURNS = 24
#: most grid nodes (samples + 1) a ring fill takes (its running minima live on the stack)
RING_MAX_NODES = 128


@intrinsic
def _stack_lanes(typingctx):
    """A pointer to ``RING_TURNS * RING_MAX_NODES`` float64 on the caller's stack (no
    argument aliases it: the minima's loop is vectorised without overlap checks)."""
    def codegen(context, builder, signature, args):
        return cgutils.alloca_once(builder, context.get_value_type(types.float64),
                                   size=RING_TURNS * RING_MAX_NODES)
    return types.CPointer(types.float64)(), codegen


@intrinsic
def _least(typingctx, a, b):
    """``min(a, b)`` as LLVM's ``minnum`` (no NaN here): a running minimum ``m[r] =
    min(m[r], v)`` stays a plain ``vminpd`` and store, where the select ``v if v < m[r] else
    m[r]`` becomes a masked store (on this project's AMD machine 9.0 against 6.2 ms for 48
    seeds on random curves, but the same time on real outlines: kept as the simpler code
    for the vectoriser, not as a measured gain)."""
    def codegen(context, builder, signature, args):
        double = ir.DoubleType()
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(double, [double, double]), "llvm.minnum.f64")
        return builder.call(fn, args, fastmath=("nnan",))
    return types.float64(types.float64, types.float64), codegen


def ring_turns() -> np.ndarray:
    """The ring's rotations, evenly around the circle, (RING_TURNS, 2, 2): ``[[c, -s], [s, c]]``."""
    theta = 2.0 * np.pi * np.arange(RING_TURNS) / RING_TURNS
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([np.stack([c, -s], axis=-1), np.stack([s, c], axis=-1)], axis=-2)


class RingTargets:
    """Seeds as rolls of a few bases: seed ``e`` is ``bases[base[e]]`` rolled by ``shift[e]``
    samples.

    Attributes
    ----------
    bases : (P, n, 2) array
        SRV samples of the target started at each base offset.
    base, shift : (E,) int64 arrays
    """

    def __init__(self, bases: np.ndarray, base: np.ndarray, shift: np.ndarray):
        self.bases = np.ascontiguousarray(bases, dtype=float)
        self.base = np.ascontiguousarray(base, dtype=np.int64)
        self.shift = np.ascontiguousarray(shift, dtype=np.int64)

    def rolled(self, e: int) -> np.ndarray:
        """The SRV samples of seed ``e`` (n, 2)."""
        return np.roll(self.bases[self.base[e]], -int(self.shift[e]), axis=0)


def ring_targets(seeds: np.ndarray, n: int, sample, prefetch=None) -> RingTargets:
    """Group ``seeds`` (E,) in [0, 1) by their offset within one sample of an ``n``-sample
    grid; ``sample(offset)`` gives the (n, 2) SRV samples of the target started there
    (``prefetch(offsets)``, where given, is told every offset first: the caller samples
    them at once)."""
    seeds = np.mod(np.asarray(seeds, dtype=float), 1.0)
    steps = seeds * n
    shift = np.floor(steps + 1e-9).astype(np.int64)
    offset = (steps - shift) / n
    # seeds whose offsets agree to rounding share a base, sampled at the first one's
    _, first, base = np.unique(np.round(offset, 12), return_index=True, return_inverse=True)
    if prefetch is not None:
        prefetch([float(offset[k]) for k in first])
    bases = np.stack([sample(float(offset[k])) for k in first])
    return RingTargets(bases, base.reshape(-1), np.mod(shift, n))


def ring_values(q0: np.ndarray, a_sum: np.ndarray, du: float, targets: RingTargets,
                stencil: tuple) -> np.ndarray:
    """The full-grid DP value of every seed of ``targets`` turned by each ring rotation.

    Parameters
    ----------
    q0 : (M, 2) array
        Source SRV segments; ``a_sum`` (M + 1,) their prefix sums of ``|q0|² dt``.
    du : float
        The target grid's spacing (uniform).
    targets : RingTargets
    stencil : tuple
        :func:`~morph_app.core.dp.prepare.stencils` of the grids.

    Returns
    -------
    (E, RING_TURNS) array
        Seed by rotation (:func:`ring_turns`); ∞ where the grids have no path.
    """
    n = targets.bases.shape[1]
    if q0.shape[1] != 2 or targets.bases.shape[2] != 2:
        raise InternalError("the rotation ring is for plane curves")
    if max(q0.shape[0], n) + 1 > RING_MAX_NODES:
        raise InternalError(f"the rotation ring takes grids of up to {RING_MAX_NODES} nodes")
    # the kernel reads through raw pointers: the shapes must agree before it runs
    if a_sum.shape != (q0.shape[0] + 1,) or len(targets.base) != len(targets.shift):
        raise InternalError("the rotation ring's prefix sums or seeds do not fit its grids")
    if len(targets.base) and (targets.base.min() < 0 or targets.base.max() >= len(targets.bases)
                              or targets.shift.min() < 0 or targets.shift.max() >= n):
        raise InternalError("a seed of the rotation ring names no base or shift")
    turns = ring_turns()
    out = np.empty((len(targets.base), RING_TURNS))
    steps, st_start, st_alpha, st_beta, st_w = stencil
    _ring_fill(np.ascontiguousarray(q0, dtype=float), np.ascontiguousarray(a_sum, dtype=float),
               float(du), targets.bases, targets.base, targets.shift, steps, st_start,
               st_alpha, st_beta, st_w, np.ascontiguousarray(turns[:, 0, 0]),
               np.ascontiguousarray(turns[:, 1, 0]), out)
    return out


@njit(cache=True, nogil=True)
def _base_sums(q0, q1, du, steps, st_start, st_alpha, st_beta, st_w, b_two, sum_c, sum_s):
    """The piece sums of every step and cell against ``q1`` (n, 2) on two turns of columns:
    ``sum_c[i, s, l]``, ``sum_s[i, s, l]`` (the Gram and the quarter-turned Gram parts of
    step ``s`` into row ``i`` from column ``l``), and ``b_two`` (2n + 1,) the prefix sums
    of ``|q1|² du`` over two turns."""
    m = q0.shape[0]
    n = q1.shape[0]
    # the target and its quarter turn over two turns, so a roll reads whole rows
    q_two = np.empty((2 * n, 2))
    quarter_two = np.empty((2 * n, 2))
    for j in range(2 * n):
        q_two[j, 0] = q1[j % n, 0]
        q_two[j, 1] = q1[j % n, 1]
        quarter_two[j, 0] = -q1[j % n, 1]
        quarter_two[j, 1] = q1[j % n, 0]
    gram = np.empty((m, 2 * n))
    cross = np.empty((m, 2 * n))
    gram_rows(q0, q_two, np.int64(0), m, gram)
    gram_rows(q0, quarter_two, np.int64(0), m, cross)
    prefix_norms(q_two, np.full(2 * n, du), b_two)
    for i in range(1, m + 1):
        for s in range(steps.shape[0]):
            k = i - steps[s, 0]
            if k < 0:
                continue
            width = 2 * n - steps[s, 1] + 1  # l + beta stays below 2n
            into_c = _at2(sum_c[i], s, 0)
            into_s = _at2(sum_s[i], s, 0)
            for l in range(width):
                into_c[l] = 0.0
                into_s[l] = 0.0
            for p in range(st_start[s], st_start[s + 1]):
                w = st_w[p]
                g_row = _at2(gram, k + st_alpha[p], st_beta[p])
                c_row = _at2(cross, k + st_alpha[p], st_beta[p])
                for l in range(width):
                    into_c[l] += w * g_row[l]
                    into_s[l] += w * c_row[l]


# Only the leaf _base_seeds is compiled with fastmath: numba compiles a kernel's callees with
# its fastmath flags and keeps that version as the callee's own, so a contracting caller of
# gram_rows or prefix_norms made the dense fill's Gram differ from the banded fill's in the
# last bit (tests/core/test_dp_band_fill.py failed in the next process).
@njit(cache=True, nogil=True)
def _ring_fill(q0, a_sum, du, bases, base, shift, steps, st_start, st_alpha, st_beta, st_w,
               cos_t, sin_t, out):
    """:func:`ring_values`' kernel: ``out[e, r]`` for seed ``e`` and rotation ``r``."""
    m = q0.shape[0]
    n = bases.shape[1]
    m_nodes = m + 1
    n_nodes = n + 1
    n_steps = steps.shape[0]
    # the cells a path from the start to the end can pass (slopes between 1/steep and
    # steep): the others stay ∞, so each row is filled only between lo[i] and hi[i]
    steep = 1.0
    for s in range(n_steps):
        steep = max(steep, steps[s, 1] / steps[s, 0], steps[s, 0] / steps[s, 1])
    lo = np.empty(m_nodes, dtype=np.int64)
    hi = np.empty(m_nodes, dtype=np.int64)
    for i in range(m_nodes):  # in samples: j <= steep i, n - j <= steep (m - i), ...
        y_lo = max(i / steep, n - steep * (m - i))
        y_hi = min(steep * i, n - (m - i) / steep)
        lo[i] = max(0, int(np.floor(y_lo - 1e-9)))
        hi[i] = min(n, int(np.ceil(y_hi + 1e-9)))
    b_two = np.empty(2 * n + 1)
    sum_c = np.empty((m_nodes, n_steps, 2 * n + 1))
    sum_s = np.empty((m_nodes, n_steps, 2 * n + 1))
    H = np.full((m_nodes, n_nodes * RING_TURNS), np.inf)
    for r in range(RING_TURNS):
        H[0, r] = 0.0
    for p in range(bases.shape[0]):
        _base_sums(q0, bases[p], du, steps, st_start, st_alpha, st_beta, st_w, b_two, sum_c,
                   sum_s)
        _base_seeds(p, base, shift, a_sum, lo, hi, steps, b_two, sum_c, sum_s, cos_t, sin_t,
                    H, out)


@njit(cache=True, nogil=True, fastmath={"contract"})
def _base_seeds(p, base, shift, a_sum, lo, hi, steps, b_two, sum_c, sum_s, cos_t, sin_t, H,
                out):
    """The ring's DP of every seed of base ``p`` from its sums (:func:`_base_sums`) into
    ``out[e]``; ``H`` (M + 1, (N + 1) * RING_TURNS) is ∞ outside ``lo``/``hi``. Calls no
    other kernel (see above)."""
    m_nodes = H.shape[0]
    n = H.shape[1] // RING_TURNS - 1
    n_steps = steps.shape[0]
    best = _stack_lanes()
    cos_p = _at1(cos_t, 0)
    sin_p = _at1(sin_t, 0)
    for e in range(base.shape[0]):
        if base[e] != p:
            continue
        sh = shift[e]
        b_at = _at1(b_two, sh)
        for i in range(1, m_nodes):
            a_i = a_sum[i]
            j_lo = max(lo[i], 1)
            j_hi = hi[i] + 1
            for x in range(j_lo * RING_TURNS, j_hi * RING_TURNS):
                best[x] = np.inf
            for s in range(n_steps):
                k = i - steps[s, 0]
                if k < 0:
                    continue
                b = steps[s, 1]
                base_cost = a_i - a_sum[k]
                c_at = _at2(sum_c[i], s, sh)
                s_at = _at2(sum_s[i], s, sh)
                # columns j of row i whose predecessor l = j - b lies in row k's cells
                l_lo = max(j_lo - b, lo[k])
                l_hi = min(j_hi - b, hi[k] + 1)
                for l in range(l_lo, l_hi):
                    c0 = base_cost + (b_at[l + b] - b_at[l])
                    sc = c_at[l]
                    ss = s_at[l]
                    prev = _at2(H, k, l * RING_TURNS)
                    cur = _shift(best, (l + b) * RING_TURNS)
                    for r in range(RING_TURNS):
                        v = prev[r] + (c0 + (cos_p[r] * sc + sin_p[r] * ss))
                        cur[r] = _least(cur[r], v)
            h_i = _at2(H, i, 0)
            for x in range(j_lo * RING_TURNS, j_hi * RING_TURNS):
                h_i[x] = best[x]
        for r in range(RING_TURNS):
            out[e, r] = H[m_nodes - 1, n * RING_TURNS + r]
