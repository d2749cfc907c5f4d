"""The uniform fill's row kernel in at most three passes a step (no landmark term).

:func:`kernels._row_segment` sums a step's pieces over a run of columns into a buffer in
memory: the step's start (``base + Δb_sum``) in one pass, then four pieces a pass
(:func:`kernels._add_pieces_fma`), then each remaining piece in a pass of its own, and
folds the buffer into the row's running minimum in a last one: ``groups + remainder + 2``
passes, each loading and storing the buffer. :func:`row_fused` computes the same sums, term
for term and in the same order, in one pass for a step of up to seven pieces (start, a
group of four, the remainder and the comparison with the running minimum, the sum held in
a register throughout) and otherwise in three at most: the start with the first group into
the buffer, the middle groups onto it (one pass each), the last group, the remainder and the
comparison. Each remainder count has its own loop (no padded pieces).

The running minimum and its step are kept in two ping-pong buffers (read one, write the
other, swapped every step) rather than updated in place: a ``best[j] = c if c < best[j] else
best[j]`` in place is turned by LLVM into a masked store, microcoded on AMD cores, while the
ping-pong form compiles to a plain ``vminpd``/blend and store. These buffers and the running
sum's live on the stack (a non-escaping ``alloca`` of ``RUN_CELLS`` cells, the fused fill's
tile width), which LLVM knows no Gram or table row can alias: the loops are vectorised
without run-time overlap checks. Each pass costs a set-up (its slices, the loop's prologue
and scalar tail), so the fused fill walks tiles twice as wide as the buffered one
(``RUN_CELLS`` = 256 columns against ``kernels.TILE_COLS`` = 128): a row of a grid up to 256
nodes is one run. A step's scalar tail of more than ``LANE_TAIL`` columns runs as one more
vector of ``LANE_PAD`` where the rows hold those columns and the run fits the buffers: a
band's time rose in steps of 8 columns, a scalar column costing about half a vector (bands
of 15, 21 and 31 columns then took 0.75-0.84 of the time; stack buffers 8 cells longer, to
pad every run, made the fill 1.35-2.1x slower by themselves). The rows of ``gram``, ``H``
and the prefix sums are read through raw pointers (:func:`_at2`, :func:`_at1`), not array
views: numba counts references to a view's owner atomically and normalises its start, which
at about 14 views a step cost more than a narrow band's sums. Measured
(``benchmarks/bench_dp_kernel.py``, 6 closed MPEG-7 pairs, neighbourhood 7, 2-core AMD EPYC,
quiet): full grid 2.14× the buffered fill's speed at N = 100 and 2.61× at N = 200 (with
views: 1.53× and 1.99×); a band of ±12, as the closed search fills, 1.9× and 2.4× (with
views: 1.0× and 1.15×).

The sums being :func:`kernels._add_pieces_fma`'s in the same order, and the minimum
keeping the first step of the least value (strict ``<``), the table and the path are the
buffered kernel's bit for bit (``tests/core/test_dp_kernels_block.py``).
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from ..kernel_cache import njit

__all__ = ["RUN_CELLS", "row_fused"]

#: longest run of a row one call fills (a tile row of the fused uniform fill)
RUN_CELLS = 256
#: the vector loop's columns an iteration (LLVM's on this kernel: its time rises in steps of
#: 8 columns), and the longest scalar tail left to run as one (longer ones run as a vector)
LANE_PAD = 8
LANE_TAIL = 2


@intrinsic
def _stack_doubles(typingctx):
    """A pointer to ``RUN_CELLS`` float64 on the calling function's stack (one buffer per
    call site: LLVM knows no two of them, and no argument, alias)."""
    def codegen(context, builder, signature, args):
        return cgutils.alloca_once(builder, context.get_value_type(types.float64),
                                   size=RUN_CELLS)
    return types.CPointer(types.float64)(), codegen


@intrinsic
def _stack_ints(typingctx):
    """A pointer to ``RUN_CELLS`` int64 on the calling function's stack."""
    def codegen(context, builder, signature, args):
        return cgutils.alloca_once(builder, context.get_value_type(types.int64),
                                   size=RUN_CELLS)
    return types.CPointer(types.int64)(), codegen


@intrinsic
def _at2(typingctx, arr, row, col):
    """A pointer to ``arr[row, col]`` of a C-contiguous 2-D array.

    A slice ``arr[row, col:]`` is an array view: numba counts a reference to its owner on
    making it and on dropping it (two atomic operations) and normalises the negative
    start; the fill makes about 14 of them per step of a row, which cost more than the
    sums of a narrow band. The kernels only read ahead of such a pointer within the row.
    """
    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        n_cols = builder.extract_value(ary.shape, 1)
        return builder.gep(ary.data, [builder.add(builder.mul(args[1], n_cols), args[2])])
    return types.CPointer(arr.dtype)(arr, types.intp, types.intp), codegen


@intrinsic
def _at1(typingctx, arr, index):
    """A pointer to ``arr[index]`` of a contiguous 1-D array (see :func:`_at2`)."""
    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        return builder.gep(ary.data, [args[1]])
    return types.CPointer(arr.dtype)(arr, types.intp), codegen


@intrinsic
def _shift(typingctx, ptr, count):
    """``ptr + count`` elements."""
    def codegen(context, builder, signature, args):
        return builder.gep(args[0], [args[1]])
    return ptr(ptr, types.intp), codegen


@njit(cache=True, nogil=True, fastmath={"contract"})
def row_fused(i, lo, hi, gram, a_sum, b_sum, steps, st_start, st_alpha, st_beta, st_w, H,
              pred):
    """Fill ``H[i, lo:hi]`` and ``pred[i, lo:hi]`` over every step, no landmark term.

    ``gram`` (M, N) is the Gram matrix of the segments, ``a_sum`` (M + 1,), ``b_sum``
    (N + 1,) the prefix sums, ``steps`` (S, 2) and ``st_*`` the stencil
    (:func:`prepare.stencils`). ``H`` and ``pred`` (M + 1, N + 1) hold the values so far
    (∞ and -1 where none), rows before ``i`` filled; ``hi - lo <= RUN_CELLS``.
    """
    acc = _stack_doubles()
    best_a = _stack_doubles()
    best_b = _stack_doubles()
    arg_a = _stack_ints()
    arg_b = _stack_ints()
    n_run = hi - lo
    n_cols = H.shape[1]
    h_row = _at2(H, i, lo)
    p_row = _at2(pred, i, lo)
    for jj in range(n_run):
        best_a[jj] = h_row[jj]
        arg_a[jj] = p_row[jj]
    cur = 0
    a_i = a_sum[i]
    for s in range(steps.shape[0]):
        b = steps[s, 1]
        k = i - steps[s, 0]
        if k < 0:
            continue
        jl = lo if lo >= b else b
        if jl >= hi:
            continue
        width = hi - jl
        off = jl - lo
        # a tail of more than LANE_TAIL columns runs as one more whole vector where the rows
        # hold that many columns: its extra lanes compute sums that are never stored (each
        # lane is its own column), and a vector costs about two scalar columns
        lanes = width
        tail = width % LANE_PAD
        if tail > LANE_TAIL and jl + width - tail + LANE_PAD <= n_cols \
                and off + width - tail + LANE_PAD <= RUN_CELLS:
            lanes = width - tail + LANE_PAD
        l0 = jl - b
        base = a_i - a_sum[k]
        b_hi = _at1(b_sum, jl)
        b_lo = _at1(b_sum, l0)
        prev = _at2(H, k, l0)
        best_from = best_a if cur == 0 else best_b
        arg_from = arg_a if cur == 0 else arg_b
        best_into = best_b if cur == 0 else best_a
        arg_into = arg_b if cur == 0 else arg_a
        for jj in range(off):  # the columns this step does not reach
            best_into[jj] = best_from[jj]
            arg_into[jj] = arg_from[jj]
        best = _shift(best_from, off)
        arg = _shift(arg_from, off)
        best_to = _shift(best_into, off)
        arg_to = _shift(arg_into, off)
        cur = 1 - cur
        p = st_start[s]
        p_hi = st_start[s + 1]
        from_acc = p_hi - p >= 8
        if from_acc:
            # the start and the first group into the buffer, the middle groups onto it
            g0 = _at2(gram, k + st_alpha[p], l0 + st_beta[p])
            g1 = _at2(gram, k + st_alpha[p + 1], l0 + st_beta[p + 1])
            g2 = _at2(gram, k + st_alpha[p + 2], l0 + st_beta[p + 2])
            g3 = _at2(gram, k + st_alpha[p + 3], l0 + st_beta[p + 3])
            w0 = st_w[p]
            w1 = st_w[p + 1]
            w2 = st_w[p + 2]
            w3 = st_w[p + 3]
            for jj in range(lanes):
                c = base + (b_hi[jj] - b_lo[jj])
                c += w0 * g0[jj] + w1 * g1[jj] + w2 * g2[jj] + w3 * g3[jj]
                acc[jj] = c
            p += 4
            while p + 8 <= p_hi:
                g0 = _at2(gram, k + st_alpha[p], l0 + st_beta[p])
                g1 = _at2(gram, k + st_alpha[p + 1], l0 + st_beta[p + 1])
                g2 = _at2(gram, k + st_alpha[p + 2], l0 + st_beta[p + 2])
                g3 = _at2(gram, k + st_alpha[p + 3], l0 + st_beta[p + 3])
                w0 = st_w[p]
                w1 = st_w[p + 1]
                w2 = st_w[p + 2]
                w3 = st_w[p + 3]
                for jj in range(lanes):
                    acc[jj] += w0 * g0[jj] + w1 * g1[jj] + w2 * g2[jj] + w3 * g3[jj]
                p += 4
        # the last pass: the last group of four (if any), the remainder piece by piece, the
        # predecessor's value and the comparison
        group = p_hi - p >= 4
        rest = p_hi - p - 4 if group else p_hi - p
        if from_acc and rest == 0:
            e0 = _at2(gram, k + st_alpha[p], l0 + st_beta[p])
            e1 = _at2(gram, k + st_alpha[p + 1], l0 + st_beta[p + 1])
            e2 = _at2(gram, k + st_alpha[p + 2], l0 + st_beta[p + 2])
            e3 = _at2(gram, k + st_alpha[p + 3], l0 + st_beta[p + 3])
            w0 = st_w[p]
            w1 = st_w[p + 1]
            w2 = st_w[p + 2]
            w3 = st_w[p + 3]
            for jj in range(lanes):
                c = acc[jj]
                c += w0 * e0[jj] + w1 * e1[jj] + w2 * e2[jj] + w3 * e3[jj]
                c = prev[jj] + c
                old = best[jj]
                old_s = arg[jj]
                take = c < old
                best_to[jj] = c if take else old
                arg_to[jj] = s if take else old_s
        elif from_acc and rest == 1:
            e0 = _at2(gram, k + st_alpha[p], l0 + st_beta[p])
            e1 = _at2(gram, k + st_alpha[p + 1], l0 + st_beta[p + 1])
            e2 = _at2(gram, k + st_alpha[p + 2], l0 + st_beta[p + 2])
            e3 = _at2(gram, k + st_alpha[p + 3], l0 + st_beta[p + 3])
            r0 = _at2(gram, k + st_alpha[p + 4], l0 + st_beta[p + 4])
            w0 = st_w[p]
            w1 = st_w[p + 1]
            w2 = st_w[p + 2]
            w3 = st_w[p + 3]
            v0 = st_w[p + 4]
            for jj in range(lanes):
                c = acc[jj]
                c += w0 * e0[jj] + w1 * e1[jj] + w2 * e2[jj] + w3 * e3[jj]
                c += v0 * r0[jj]
                c = prev[jj] + c
                old = best[jj]
                old_s = arg[jj]
                take = c < old
                best_to[jj] = c if take else old
                arg_to[jj] = s if take else old_s
        elif from_acc and rest == 2:
            e0 = _at2(gram, k + st_alpha[p], l0 + st_beta[p])
            e1 = _at2(gram, k + st_alpha[p + 1], l0 + st_beta[p + 1])
            e2 = _at2(gram, k + st_alpha[p + 2], l0 + st_beta[p + 2])
            e3 = _at2(gram, k + st_alpha[p + 3], l0 + st_beta[p + 3])
            r0 = _at2(gram, k + st_alpha[p + 4], l0 + st_beta[p + 4])
            r1 = _at2(gram, k + st_alpha[p + 5], l0 + st_beta[p + 5])
            w0 = st_w[p]
            w1 = st_w[p + 1]
            w2 = st_w[p + 2]
            w3 = st_w[p + 3]
            v0 = st_w[p + 4]
            v1 = st_w[p + 5]
            for jj in range(lanes):
                c = acc[jj]
                c += w0 * e0[jj] + w1 * e1[jj] + w2 * e2[jj] + w3 * e3[jj]
                c += v0 * r0[jj]
                c += v1 * r1[jj]
                c = prev[jj] + c
                old = best[jj]
                old_s = arg[jj]
                take = c < old
                best_to[jj] = c if take else old
                arg_to[jj] = s if take else old_s
        elif from_acc and rest == 3:
            e0 = _at2(gram, k + st_alpha[p], l0 + st_beta[p])
            e1 = _at2(gram, k + st_alpha[p + 1], l0 + st_beta[p + 1])
            e2 = _at2(gram, k + st_alpha[p + 2], l0 + st_beta[p + 2])
            e3 = _at2(gram, k + st_alpha[p + 3], l0 + st_beta[p + 3])
            r0 = _at2(gram, k + st_alpha[p + 4], l0 + st_beta[p + 4])
            r1 = _at2(gram, k + st_alpha[p + 5], l0 + st_beta[p + 5])
            r2 = _at2(gram, k + st_alpha[p + 6], l0 + st_beta[p + 6])
            w0 = st_w[p]
            w1 = st_w[p + 1]
            w2 = st_w[p + 2]
            w3 = st_w[p + 3]
            v0 = st_w[p + 4]
            v1 = st_w[p + 5]
            v2 = st_w[p + 6]
            for jj in range(lanes):
                c = acc[jj]
                c += w0 * e0[jj] + w1 * e1[jj] + w2 * e2[jj] + w3 * e3[jj]
                c += v0 * r0[jj]
                c += v1 * r1[jj]
                c += v2 * r2[jj]
                c = prev[jj] + c
                old = best[jj]
                old_s = arg[jj]
                take = c < old
                best_to[jj] = c if take else old
                arg_to[jj] = s if take else old_s
        elif group and rest == 0:
            e0 = _at2(gram, k + st_alpha[p], l0 + st_beta[p])
            e1 = _at2(gram, k + st_alpha[p + 1], l0 + st_beta[p + 1])
            e2 = _at2(gram, k + st_alpha[p + 2], l0 + st_beta[p + 2])
            e3 = _at2(gram, k + st_alpha[p + 3], l0 + st_beta[p + 3])
            w0 = st_w[p]
            w1 = st_w[p + 1]
            w2 = st_w[p + 2]
            w3 = st_w[p + 3]
            for jj in range(lanes):
                c = base + (b_hi[jj] - b_lo[jj])
                c += w0 * e0[jj] + w1 * e1[jj] + w2 * e2[jj] + w3 * e3[jj]
                c = prev[jj] + c
                old = best[jj]
                old_s = arg[jj]
                take = c < old
                best_to[jj] = c if take else old
                arg_to[jj] = s if take else old_s
        elif group and rest == 1:
            e0 = _at2(gram, k + st_alpha[p], l0 + st_beta[p])
            e1 = _at2(gram, k + st_alpha[p + 1], l0 + st_beta[p + 1])
            e2 = _at2(gram, k + st_alpha[p + 2], l0 + st_beta[p + 2])
            e3 = _at2(gram, k + st_alpha[p + 3], l0 + st_beta[p + 3])
            r0 = _at2(gram, k + st_alpha[p + 4], l0 + st_beta[p + 4])
            w0 = st_w[p]
            w1 = st_w[p + 1]
            w2 = st_w[p + 2]
            w3 = st_w[p + 3]
            v0 = st_w[p + 4]
            for jj in range(lanes):
                c = base + (b_hi[jj] - b_lo[jj])
                c += w0 * e0[jj] + w1 * e1[jj] + w2 * e2[jj] + w3 * e3[jj]
                c += v0 * r0[jj]
                c = prev[jj] + c
                old = best[jj]
                old_s = arg[jj]
                take = c < old
                best_to[jj] = c if take else old
                arg_to[jj] = s if take else old_s
        elif group and rest == 2:
            e0 = _at2(gram, k + st_alpha[p], l0 + st_beta[p])
            e1 = _at2(gram, k + st_alpha[p + 1], l0 + st_beta[p + 1])
            e2 = _at2(gram, k + st_alpha[p + 2], l0 + st_beta[p + 2])
            e3 = _at2(gram, k + st_alpha[p + 3], l0 + st_beta[p + 3])
            r0 = _at2(gram, k + st_alpha[p + 4], l0 + st_beta[p + 4])
            r1 = _at2(gram, k + st_alpha[p + 5], l0 + st_beta[p + 5])
            w0 = st_w[p]
            w1 = st_w[p + 1]
            w2 = st_w[p + 2]
            w3 = st_w[p + 3]
            v0 = st_w[p + 4]
            v1 = st_w[p + 5]
            for jj in range(lanes):
                c = base + (b_hi[jj] - b_lo[jj])
                c += w0 * e0[jj] + w1 * e1[jj] + w2 * e2[jj] + w3 * e3[jj]
                c += v0 * r0[jj]
                c += v1 * r1[jj]
                c = prev[jj] + c
                old = best[jj]
                old_s = arg[jj]
                take = c < old
                best_to[jj] = c if take else old
                arg_to[jj] = s if take else old_s
        elif group and rest == 3:
            e0 = _at2(gram, k + st_alpha[p], l0 + st_beta[p])
            e1 = _at2(gram, k + st_alpha[p + 1], l0 + st_beta[p + 1])
            e2 = _at2(gram, k + st_alpha[p + 2], l0 + st_beta[p + 2])
            e3 = _at2(gram, k + st_alpha[p + 3], l0 + st_beta[p + 3])
            r0 = _at2(gram, k + st_alpha[p + 4], l0 + st_beta[p + 4])
            r1 = _at2(gram, k + st_alpha[p + 5], l0 + st_beta[p + 5])
            r2 = _at2(gram, k + st_alpha[p + 6], l0 + st_beta[p + 6])
            w0 = st_w[p]
            w1 = st_w[p + 1]
            w2 = st_w[p + 2]
            w3 = st_w[p + 3]
            v0 = st_w[p + 4]
            v1 = st_w[p + 5]
            v2 = st_w[p + 6]
            for jj in range(lanes):
                c = base + (b_hi[jj] - b_lo[jj])
                c += w0 * e0[jj] + w1 * e1[jj] + w2 * e2[jj] + w3 * e3[jj]
                c += v0 * r0[jj]
                c += v1 * r1[jj]
                c += v2 * r2[jj]
                c = prev[jj] + c
                old = best[jj]
                old_s = arg[jj]
                take = c < old
                best_to[jj] = c if take else old
                arg_to[jj] = s if take else old_s
        elif rest == 1:
            r0 = _at2(gram, k + st_alpha[p], l0 + st_beta[p])
            v0 = st_w[p]
            for jj in range(lanes):
                c = base + (b_hi[jj] - b_lo[jj])
                c += v0 * r0[jj]
                c = prev[jj] + c
                old = best[jj]
                old_s = arg[jj]
                take = c < old
                best_to[jj] = c if take else old
                arg_to[jj] = s if take else old_s
        elif rest == 2:
            r0 = _at2(gram, k + st_alpha[p], l0 + st_beta[p])
            r1 = _at2(gram, k + st_alpha[p + 1], l0 + st_beta[p + 1])
            v0 = st_w[p]
            v1 = st_w[p + 1]
            for jj in range(lanes):
                c = base + (b_hi[jj] - b_lo[jj])
                c += v0 * r0[jj]
                c += v1 * r1[jj]
                c = prev[jj] + c
                old = best[jj]
                old_s = arg[jj]
                take = c < old
                best_to[jj] = c if take else old
                arg_to[jj] = s if take else old_s
        elif rest == 3:
            r0 = _at2(gram, k + st_alpha[p], l0 + st_beta[p])
            r1 = _at2(gram, k + st_alpha[p + 1], l0 + st_beta[p + 1])
            r2 = _at2(gram, k + st_alpha[p + 2], l0 + st_beta[p + 2])
            v0 = st_w[p]
            v1 = st_w[p + 1]
            v2 = st_w[p + 2]
            for jj in range(lanes):
                c = base + (b_hi[jj] - b_lo[jj])
                c += v0 * r0[jj]
                c += v1 * r1[jj]
                c += v2 * r2[jj]
                c = prev[jj] + c
                old = best[jj]
                old_s = arg[jj]
                take = c < old
                best_to[jj] = c if take else old
                arg_to[jj] = s if take else old_s
    best_end = best_a if cur == 0 else best_b
    arg_end = arg_a if cur == 0 else arg_b
    for jj in range(n_run):
        h_row[jj] = best_end[jj]
        p_row[jj] = arg_end[jj]
