"""The uniform fill in straight-line blocks (no landmark term), bit for bit ``fill_uniform``.

:func:`kernels_block.row_fused` pays a set-up per (row, step) pass (slices, the vector
loop's trip count, prologue and tail, the dispatch on the step's piece count): about 18 ns,
most of a narrow band's time. Here a row is filled in blocks of 16 or 32 columns
(``nvec`` vectors of ``LANES``), whatever the band's width in them, by straight-line code
generated per neighbourhood (:func:`_vrow`, for ``UNROLLED``): every step and piece unrolled
at compile time, the running minimum and its step in registers, every read a row pointer
plus a constant (gram rows ``i - m``, H rows ``i - a``, prefix sums), no index array, no
loop, no branch. Columns of a block outside the band are computed and not stored (masked
stores). Columns left of a step's reach (``j < b``) read a prefix sum padded with -∞, so
that step's cost there is +∞ and never taken (strict ``<``); their Gram and H reads fall in
the previous row of those C-contiguous arrays, which is why blocks are only used in rows
``i > max a`` (every ``k >= 1``). Rows up to ``max a``, and stencils of other
neighbourhoods, take a looped block kernel (:func:`_row_block`) or :func:`row_fused`.

The sums are :func:`row_fused`'s term for term: the start ``base + Δb_sum``, then each group
of four pieces ``fma(w3, g3, fma(w2, g2, fma(w0, g0, w1 * g1)))`` added to it, then the
remaining pieces one by one (``fma(w, g, c)``), then ``H[k, l] + c``; the running minimum
keeps the first step of the least value. The FMAs are explicit (``llvm.fma``): left to
contraction, the straight-line code had some groups fused the other way round. That is the
contraction ``row_fused`` gets on a CPU with FMA; without one, ``fill_narrow`` runs
``fill_uniform``. Bit-identity therefore rests on ``row_fused`` keeping that contraction
(``tests/core/test_dp_kernels_narrow.py`` holds the tables equal, and would catch a
compiler that contracted otherwise).

The closed search's lean solves (:func:`lean.band_solve`: its bands of about ±12 columns
around a neighbouring warp, and full grids) fill through it. Measured in one process
(``benchmarks/bench_narrow_fill.py 100 4``, two runs, 2-core AMD EPYC with AVX-512): a ±12
band around the optimal path 2.56–2.70× faster than ``fill_uniform`` with steps up to 6 and
2.49–2.50× up to 7, a full grid 1.64–1.75× and 1.51–1.59×; a closed MPEG-7 pair at
N = 100 in 0.69–0.72 of the CPU time, the same results. Its cost is compile time: it is
inlined in every kernel that calls it, and a closed library call's first compile on an
empty numba cache took 51–53 s instead of 34–35 s. On a CPU without AVX-512 the 8-lane
vectors split in two or four, and the int16 masked stores are emulated: the same tables,
not timed here.
"""

from __future__ import annotations

import llvmlite.binding as llvm
import numpy as np
from llvmlite import ir
from numba import literally, types
from numba.core import cgutils
from numba.extending import intrinsic

from ..kernel_cache import njit
from .kernels import fill_uniform
from .kernels_block import RUN_CELLS, _at1, _at2, _shift, row_fused
from .prepare import _stencil_arrays, step_set

__all__ = ["BLOCK", "fill_narrow", "narrow_tables"]

#: the columns a block row fills (compile-time trip count of every vector loop)
BLOCK = 32
#: the neighbourhoods whose stencil is unrolled into straight-line code (:func:`_vrow`)
UNROLLED = (4, 6, 7)


@njit(cache=True, nogil=True)
def narrow_tables(stencil, g_cols, h_cols):
    """Per-piece Gram offsets and per-step H offsets relative to ``(i, c0)``:
    ``gram[k + α, c0 - b + β]`` = ``gram_flat[i * g_cols + c0 + d_gram[p]]`` and
    ``H[k, c0 - b]`` = ``H_flat[i * h_cols + c0 + d_h[s]]``."""
    steps, st_start, st_alpha, st_beta, st_w = stencil
    n_steps = steps.shape[0]
    d_gram = np.empty(st_alpha.shape[0], dtype=np.int64)
    d_h = np.empty(n_steps, dtype=np.int64)
    for s in range(n_steps):
        a = steps[s, 0]
        b = steps[s, 1]
        d_h[s] = -a * h_cols - b
        for p in range(st_start[s], st_start[s + 1]):
            d_gram[p] = (st_alpha[p] - a) * g_cols + st_beta[p] - b
    return d_gram, d_h


# -- vector blocks ---------------------------------------------------------------------------
# Each helper works on ``nvec`` vectors of LANES float64 (a compile-time count: the literal
# argument), emitting straight-line vector IR: no loop, no trip count, no tail, the sums in
# row_fused's order with explicit FMAs (_group, _fma).
LANES = 8
#: the FMAs of contraction exist on this CPU (else fill_narrow runs fill_uniform)
HAVE_FMA = bool(llvm.get_host_cpu_features().get("fma", False))
_F64 = ir.DoubleType()
_VEC = ir.VectorType(_F64, LANES)
_I16 = ir.IntType(16)
_IVEC = ir.VectorType(_I16, LANES)


def _fma(builder, x, y, z):
    """``x * y + z`` rounded once (``llvm.fma``: the FMA that contraction forms)."""
    fnty = ir.FunctionType(_VEC, [_VEC, _VEC, _VEC])
    return builder.call(cgutils.get_or_insert_function(builder.module, fnty, "llvm.fma.v8f64"),
                        [x, y, z])


def _group(builder, ws, gs):
    """``w0 * g0 + w1 * g1 + w2 * g2 + w3 * g3`` as ``contract`` compiles it in
    :func:`row_fused`: ``fma(w3, g3, fma(w2, g2, fma(w0, g0, w1 * g1)))``. Emitted as
    explicit FMAs: left to contraction, a straight-line row (pieces' Gram loads shared
    between steps) had some groups fused the other way round (``fma(w1, g1, w0 * g0)``),
    which differs in the last bit."""
    t = _fma(builder, ws[0], gs[0], builder.fmul(ws[1], gs[1]))
    t = _fma(builder, ws[2], gs[2], t)
    return _fma(builder, ws[3], gs[3], t)


def _count(nvec):
    return nvec.literal_value if isinstance(nvec, types.IntegerLiteral) else None


def _vptr(builder, ptr, v, ty=_VEC):
    """The ``v``-th vector from ``ptr`` (a scalar pointer)."""
    return builder.bitcast(builder.gep(ptr, [ir.Constant(ir.IntType(64), v * LANES)]),
                           ty.as_pointer())


def _splat(builder, x, ty=_VEC):
    undef = ir.Constant(ty, ir.Undefined)
    one = builder.insert_element(undef, x, ir.Constant(ir.IntType(32), 0))
    return builder.shuffle_vector(one, undef, ir.Constant(ir.VectorType(ir.IntType(32), LANES),
                                                          [0] * LANES))


def _stack_block(elem, align, n):
    """The codegen of ``n * LANES`` elements of ``elem`` on the caller's stack."""
    def codegen(context, builder, signature, args):
        with builder.goto_entry_block():
            buf = builder.alloca(elem, size=ir.Constant(ir.IntType(64), n * LANES))
            buf.align = align
        return buf
    return codegen


@intrinsic
def _vbuf(typingctx, nvec):
    """``nvec * LANES`` float64 on the caller's stack (64-byte aligned)."""
    n = _count(nvec)
    if n is None:
        return None
    return types.CPointer(types.float64)(nvec), _stack_block(_F64, 64, n)


@intrinsic
def _ibuf(typingctx, nvec):
    """``nvec * LANES`` int16 on the caller's stack."""
    n = _count(nvec)
    if n is None:
        return None
    return types.CPointer(types.int16)(nvec), _stack_block(_I16, 16, n)


@intrinsic
def _vinit(typingctx, nvec, best, arg, h_row, p_row):
    """``best[:] = h_row[:W]``, ``arg[:] = p_row[:W]``."""
    n = _count(nvec)
    if n is None:
        return None

    def codegen(context, builder, signature, args):
        _, best, arg, h_row, p_row = args
        for v in range(n):
            builder.store(builder.load(_vptr(builder, h_row, v), align=8),
                          _vptr(builder, best, v), align=64)
            builder.store(builder.load(_vptr(builder, p_row, v, _IVEC), align=2),
                          _vptr(builder, arg, v, _IVEC), align=16)
        return context.get_dummy_value()
    return types.void(nvec, best, arg, h_row, p_row), codegen


@intrinsic
def _vstart(typingctx, nvec, acc, base, b_hi, b_lo):
    """``acc[:] = base + (b_hi[:W] - b_lo[:W])``."""
    n = _count(nvec)
    if n is None:
        return None

    def codegen(context, builder, signature, args):
        _, acc, base, b_hi, b_lo = args
        vb = _splat(builder, base)
        for v in range(n):
            d = builder.fsub(builder.load(_vptr(builder, b_hi, v), align=8),
                             builder.load(_vptr(builder, b_lo, v), align=8))
            builder.store(builder.fadd(vb, d), _vptr(builder, acc, v), align=64)
        return context.get_dummy_value()
    return types.void(nvec, acc, base, b_hi, b_lo), codegen


@intrinsic
def _vgroup(typingctx, nvec, acc, g0, g1, g2, g3, w0, w1, w2, w3):
    """``acc[:] += w0 * g0[:W] + w1 * g1[:W] + w2 * g2[:W] + w3 * g3[:W]`` (left to right)."""
    n = _count(nvec)
    if n is None:
        return None

    def codegen(context, builder, signature, args):
        acc = args[1]
        gs = args[2:6]
        ws = [_splat(builder, w) for w in args[6:10]]
        for v in range(n):
            t = _group(builder, ws, [builder.load(_vptr(builder, g, v), align=8) for g in gs])
            pa = _vptr(builder, acc, v)
            builder.store(builder.fadd(builder.load(pa, align=64), t), pa, align=64)
        return context.get_dummy_value()
    return types.void(nvec, acc, g0, g1, g2, g3, w0, w1, w2, w3), codegen


@intrinsic
def _vsingle(typingctx, nvec, acc, g0, w0):
    """``acc[:] += w0 * g0[:W]``."""
    n = _count(nvec)
    if n is None:
        return None

    def codegen(context, builder, signature, args):
        _, acc, g0, w0 = args
        w = _splat(builder, w0)
        for v in range(n):
            pa = _vptr(builder, acc, v)
            builder.store(_fma(builder, w, builder.load(_vptr(builder, g0, v), align=8),
                               builder.load(pa, align=64)), pa, align=64)
        return context.get_dummy_value()
    return types.void(nvec, acc, g0, w0), codegen


@intrinsic
def _vmin(typingctx, nvec, acc, prev, best, arg, s):
    """``c = prev[:W] + acc``; where ``c < best``: ``best = c``, ``arg = s``."""
    n = _count(nvec)
    if n is None:
        return None

    def codegen(context, builder, signature, args):
        _, acc, prev, best, arg, s = args
        vs = _splat(builder, builder.trunc(s, _I16), _IVEC)
        for v in range(n):
            c = builder.fadd(builder.load(_vptr(builder, prev, v), align=8),
                             builder.load(_vptr(builder, acc, v), align=64))
            pb = _vptr(builder, best, v)
            pa = _vptr(builder, arg, v, _IVEC)
            old = builder.load(pb, align=64)
            take = builder.fcmp_ordered("<", c, old)
            builder.store(builder.select(take, c, old), pb, align=64)
            builder.store(builder.select(take, vs, builder.load(pa, align=16)), pa, align=16)
        return context.get_dummy_value()
    return types.void(nvec, acc, prev, best, arg, s), codegen


def _masked_store(builder, ty, name):
    mask = ir.VectorType(ir.IntType(1), LANES)
    fnty = ir.FunctionType(ir.VoidType(), [ty, ty.as_pointer(), ir.IntType(32), mask])
    return cgutils.get_or_insert_function(builder.module, fnty, f"llvm.masked.store.{name}.p0")


@intrinsic
def _vstore(typingctx, nvec, best, arg, h_row, p_row, j_lo, j_hi):
    """``h_row[j] = best[j]``, ``p_row[j] = arg[j]`` for ``j_lo <= j < j_hi`` (masked
    stores: the cells beside them, which another fill may be writing, are not touched)."""
    n = _count(nvec)
    if n is None:
        return None

    def codegen(context, builder, signature, args):
        _, best, arg, h_row, p_row, j_lo, j_hi = args
        i64 = ir.IntType(64)
        lane = ir.VectorType(i64, LANES)
        vlo = _splat(builder, j_lo, lane)
        vhi = _splat(builder, j_hi, lane)
        st_f = _masked_store(builder, _VEC, "v8f64")
        st_i = _masked_store(builder, _IVEC, "v8i16")
        for v in range(n):
            idx = ir.Constant(lane, [v * LANES + q for q in range(LANES)])
            mask = builder.and_(builder.icmp_signed(">=", idx, vlo),
                                builder.icmp_signed("<", idx, vhi))
            builder.call(st_f, [builder.load(_vptr(builder, best, v), align=64),
                                _vptr(builder, h_row, v), ir.Constant(ir.IntType(32), 8),
                                mask])
            builder.call(st_i, [builder.load(_vptr(builder, arg, v, _IVEC), align=16),
                                _vptr(builder, p_row, v, _IVEC),
                                ir.Constant(ir.IntType(32), 2), mask])
        return context.get_dummy_value()
    return types.void(nvec, best, arg, h_row, p_row, j_lo, j_hi), codegen


def _stencil_shape(nbhd):
    """The steps and the pieces' offsets of neighbourhood ``nbhd`` (independent of the
    spacings): ``steps`` (S, 2), ``start`` (S + 1,), ``alpha``, ``beta`` (P,)."""
    steps = step_set(nbhd)
    start, alpha, beta, _ = _stencil_arrays(steps, 1.0, 1.0)
    return steps, start, alpha, beta


@intrinsic
def _vrow(typingctx, nvec, nbhd, g_i, g_cols, h_i, h_cols, p_i, b_hi, a_i, w, j_lo, j_hi):
    """A whole block row for the stencil of neighbourhood ``nbhd`` (both literals), straight
    line: every step and piece unrolled at compile time, every read a row pointer plus a
    constant (no index arrays, no branch). ``g_i`` points at ``gram[i, c0]``, ``h_i`` at
    ``H[i, c0]``, ``p_i`` at ``pred[i, c0]``, ``b_hi`` at ``b_sum[c0]`` (padded with -∞ on
    the left), ``a_i`` at ``a_sum[i]``, ``w`` at the stencil's weights; ``i > max a``.
    Stores columns ``c0 + j_lo .. c0 + j_hi`` of row ``i``."""
    n = _count(nvec)
    nb = _count(nbhd)
    if n is None or nb is None:
        return None
    steps, start, alpha, beta = _stencil_shape(nb)
    max_a = int(steps[:, 0].max())

    def codegen(context, builder, signature, args):
        _, _, g_i, g_cols, h_i, h_cols, p_i, b_hi, a_i, w, j_lo, j_hi = args
        i64 = ir.IntType(64)

        def at(ptr, off):
            return builder.gep(ptr, [ir.Constant(i64, int(off))])

        def vload(ptr, off, v):
            return builder.load(builder.bitcast(at(ptr, off + v * LANES), _VEC.as_pointer()),
                                align=8)

        g_rows = [None] + [builder.gep(g_i, [builder.mul(ir.Constant(i64, -m), g_cols)])
                           for m in range(1, max_a + 1)]
        h_rows = [None] + [builder.gep(h_i, [builder.mul(ir.Constant(i64, -m), h_cols)])
                           for m in range(1, max_a + 1)]
        a_val = builder.load(a_i)
        best = [vload(h_i, 0, v) for v in range(n)]
        arg = [builder.load(builder.bitcast(at(p_i, v * LANES), _IVEC.as_pointer()), align=2)
               for v in range(n)]
        for s in range(len(steps)):
            a, b = int(steps[s, 0]), int(steps[s, 1])
            base = _splat(builder, builder.fsub(a_val, builder.load(at(a_i, -a))))
            acc = [builder.fadd(base, builder.fsub(vload(b_hi, 0, v), vload(b_hi, -b, v)))
                   for v in range(n)]
            p, p_hi = int(start[s]), int(start[s + 1])

            def piece(q, a=a, b=b):
                return g_rows[a - int(alpha[q])], int(beta[q]) - b

            while p + 4 <= p_hi:
                ws = [_splat(builder, builder.load(at(w, p + q))) for q in range(4)]
                gs = [piece(p + q) for q in range(4)]
                for v in range(n):
                    gv = [vload(gs[q][0], gs[q][1], v) for q in range(4)]
                    acc[v] = builder.fadd(acc[v], _group(builder, ws, gv))
                p += 4
            while p < p_hi:
                wv = _splat(builder, builder.load(at(w, p)))
                row, off = piece(p)
                for v in range(n):
                    acc[v] = _fma(builder, wv, vload(row, off, v), acc[v])
                p += 1
            vs = _splat(builder, ir.Constant(_I16, s), _IVEC)
            for v in range(n):
                c = builder.fadd(vload(h_rows[a], -b, v), acc[v])
                take = builder.fcmp_ordered("<", c, best[v])
                best[v] = builder.select(take, c, best[v])
                arg[v] = builder.select(take, vs, arg[v])
        lane = ir.VectorType(i64, LANES)
        vlo = _splat(builder, j_lo, lane)
        vhi = _splat(builder, j_hi, lane)
        st_f = _masked_store(builder, _VEC, "v8f64")
        st_i = _masked_store(builder, _IVEC, "v8i16")
        for v in range(n):
            idx = ir.Constant(lane, [v * LANES + q for q in range(LANES)])
            mask = builder.and_(builder.icmp_signed(">=", idx, vlo),
                                builder.icmp_signed("<", idx, vhi))
            builder.call(st_f, [best[v], builder.bitcast(at(h_i, v * LANES), _VEC.as_pointer()),
                                ir.Constant(ir.IntType(32), 8), mask])
            builder.call(st_i, [arg[v], builder.bitcast(at(p_i, v * LANES), _IVEC.as_pointer()),
                                ir.Constant(ir.IntType(32), 2), mask])
        return context.get_dummy_value()
    return types.void(nvec, nbhd, g_i, g_cols, h_i, h_cols, p_i, b_hi, a_i, w, j_lo,
                      j_hi), codegen


@njit(cache=True, nogil=True, fastmath={"contract"})
def _row_block(i, c0, lo, hi, gram, a_sum, bpad, pad, steps, st_start, st_w, d_gram, d_h,
               H, pred, nvec):
    """Fill ``H[i, lo:hi]``, ``pred[i, lo:hi]`` computing the block ``c0 .. c0 + W``,
    ``W = nvec * LANES`` (``c0 <= lo``, ``hi <= c0 + W <= H.shape[1]``)."""
    literally(nvec)
    acc = _vbuf(nvec)
    best = _vbuf(nvec)
    arg = _ibuf(nvec)
    h_i = _at2(H, i, c0)
    p_i = _at2(pred, i, c0)
    _vinit(nvec, best, arg, h_i, p_i)
    g_i = _at2(gram, i, c0)  # pointers only: the offsets lead back into the arrays
    b_hi = _at1(bpad, pad + c0)
    a_i = a_sum[i]
    for s in range(steps.shape[0]):
        k = i - steps[s, 0]
        if k < 0:
            continue
        _vstart(nvec, acc, a_i - a_sum[k], b_hi, _shift(b_hi, -steps[s, 1]))
        p = st_start[s]
        p_hi = st_start[s + 1]
        while p + 4 <= p_hi:
            _vgroup(nvec, acc, _shift(g_i, d_gram[p]), _shift(g_i, d_gram[p + 1]),
                    _shift(g_i, d_gram[p + 2]), _shift(g_i, d_gram[p + 3]),
                    st_w[p], st_w[p + 1], st_w[p + 2], st_w[p + 3])
            p += 4
        while p < p_hi:
            _vsingle(nvec, acc, _shift(g_i, d_gram[p]), st_w[p])
            p += 1
        _vmin(nvec, acc, _shift(h_i, d_h[s]), best, arg, s)
    _vstore(nvec, best, arg, h_i, p_i, lo - c0, hi - c0)


@njit(cache=True, nogil=True)
def _unrolled_neighborhood(steps, st_start):
    """The neighbourhood whose unrolled kernel (:func:`_vrow`) fits this stencil (its steps
    in ``step_set`` order, ``a + b - 1`` pieces each), or 0 for none."""
    nb = 0
    for s in range(steps.shape[0]):
        nb = max(nb, steps[s, 0], steps[s, 1])
    if nb not in UNROLLED:
        return 0
    s = 0
    for a in range(1, nb + 1):
        for b in range(1, nb + 1):
            x, y = a, b
            while y:
                x, y = y, x % y
            if x != 1:
                continue
            if s >= steps.shape[0] or steps[s, 0] != a or steps[s, 1] != b \
                    or st_start[s + 1] - st_start[s] != a + b - 1:
                return 0
            s += 1
    return nb if s == steps.shape[0] else 0


@njit(cache=True, nogil=True)
def _rows_unrolled(nbhd, r0, r1, j0, j1, band_lo, band_hi, flag, gram, a_sum, bpad, pad, st_w,
                   H, pred):
    """Rows ``r0 <= i < r1`` (``r0 > max a``) in blocks of up to ``BLOCK`` columns, each of
    16 or 32 columns, through :func:`_vrow` for the stencil of ``nbhd`` (a literal:
    the kernels are inlined here, no call per row)."""
    literally(nbhd)
    h_cols = H.shape[1]
    g_cols = gram.shape[1]
    w = _at1(st_w, 0)
    for i in range(r0, r1):
        if flag[0] != 0:
            return
        lo = max(j0, band_lo[i])
        hi = min(j1, band_hi[i] + 1)
        a_i = _at1(a_sum, i)
        for c in range(lo, hi, BLOCK):
            e = min(hi, c + BLOCK)
            # two block widths only: each is a straight-line row per neighbourhood, inlined
            # in every kernel that fills through this one (four widths compiled 9 s longer
            # for the same speed at N = 100)
            nvec = 2 if e - c <= 2 * LANES else 4
            c0 = min(c, h_cols - nvec * LANES)
            g_i = _at2(gram, i, c0)
            h_i = _at2(H, i, c0)
            p_i = _at2(pred, i, c0)
            b_i = _at1(bpad, pad + c0)
            if nvec == 2:
                _vrow(2, nbhd, g_i, g_cols, h_i, h_cols, p_i, b_i, a_i, w, c - c0, e - c0)
            else:
                _vrow(4, nbhd, g_i, g_cols, h_i, h_cols, p_i, b_i, a_i, w, c - c0, e - c0)


@njit(cache=True, nogil=True, fastmath={"contract"})
def fill_narrow(t, u, gram, a_sum, b_sum, stencil, marks, lm_flags, band_lo, band_hi,
                contract, flag, H, pred, i0, i1, j0, j1):
    """:func:`kernels.fill_uniform` (same arguments, same table and path bit for bit), rows
    in order (a row's cells depend only on earlier rows). Rows below ``max a`` and stencils
    of other neighbourhoods than ``UNROLLED``: a row whose band fits ``BLOCK`` columns
    through :func:`_row_block`, others through :func:`row_fused`. Other rows in blocks of
    up to ``BLOCK`` columns through the unrolled kernel (:func:`_vrow`), each block of
    16 or 32 columns."""
    lam = lm_flags[0]
    if not (contract and HAVE_FMA) or (lam > 0.0 and marks[0].shape[0] > 0):
        fill_uniform(t, u, gram, a_sum, b_sum, stencil, marks, lm_flags, band_lo, band_hi,
                     contract, flag, H, pred, i0, i1, j0, j1)
        return
    steps, st_start, st_alpha, st_beta, st_w = stencil
    h_cols = H.shape[1]
    g_cols = gram.shape[1]
    max_a = 0
    max_b = 0
    for s in range(steps.shape[0]):
        max_a = max(max_a, steps[s, 0])
        max_b = max(max_b, steps[s, 1])
    d_gram, d_h = narrow_tables(stencil, g_cols, h_cols)
    pad = max_b
    bpad = np.empty(pad + b_sum.shape[0])
    bpad[:pad] = -np.inf
    bpad[pad:] = b_sum
    block_ok = h_cols >= BLOCK and g_cols >= max_b
    nb = _unrolled_neighborhood(steps, st_start) if block_ok else 0
    # rows up to max a (some steps start before row 0) first, then the unrolled ones
    r_split = max(i0, max_a + 1) if nb != 0 else i1
    for i in range(max(i0, 1), min(i1, r_split)):
        if flag[0] != 0:
            return
        lo = max(j0, band_lo[i])
        hi = min(j1, band_hi[i] + 1)
        if lo >= hi:
            continue
        c0 = min(lo, h_cols - BLOCK)
        if block_ok and hi - c0 <= BLOCK and (i > max_a or c0 >= max_b):
            _row_block(i, c0, lo, hi, gram, a_sum, bpad, pad, steps, st_start, st_w,
                       d_gram, d_h, H, pred, 4)
        else:
            for r0 in range(lo, hi, RUN_CELLS):
                row_fused(i, r0, min(hi, r0 + RUN_CELLS), gram, a_sum, b_sum, steps,
                          st_start, st_alpha, st_beta, st_w, H, pred)
    if nb == 4:
        _rows_unrolled(4, r_split, i1, j0, j1, band_lo, band_hi, flag, gram, a_sum, bpad, pad,
                       st_w, H, pred)
    elif nb == 6:
        _rows_unrolled(6, r_split, i1, j0, j1, band_lo, band_hi, flag, gram, a_sum, bpad, pad,
                       st_w, H, pred)
    elif nb == 7:
        _rows_unrolled(7, r_split, i1, j0, j1, band_lo, band_hi, flag, gram, a_sum, bpad, pad,
                       st_w, H, pred)
