"""The kernels written to compile fast on an empty numba cache (issue 30, item 1) against
the NumPy calls they replace, and the first run's quick tier against the fused kernels."""

import numpy as np
import pytest
from closed_families import mpeg7_pairs
from reference.paths import band_reference

import morph_app as ma
from morph_app.core.closed import alternation
from morph_app.core.closed.geodesic import _solve_small, project_closed
from morph_app.core.dp import kernel_tier
from morph_app.core.dp import kernels as dp_kernels
from morph_app.core.dp import lean as dp_lean
from morph_app.core.dp.band import VECTOR_CELLS, band_rows


def _ascending(rng, n, repeats=False):
    x = np.sort(rng.random(n))
    if repeats and n > 3:
        x[1:3] = x[1]  # a flat stretch of a guide warp
    x[0], x[-1] = 0.0, 1.0
    return x


@pytest.mark.parametrize("seed", range(6))
def test_band_rows_equal_the_bands_np_interp_gives(seed):
    rng = np.random.default_rng(seed)
    for trial in range(300):
        m, n, k = (int(v) for v in rng.integers(3, 60, size=3))
        t = _ascending(rng, m)
        u = np.linspace(0.0, 1.0, n) if trial % 3 == 0 else _ascending(rng, n)
        gt, gu = _ascending(rng, k), _ascending(rng, k, repeats=trial % 4 == 0)
        width = int(rng.integers(0, 5))
        lo, hi = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
        band_rows(t, u, gt, gu, width, lo, hi)
        ref_lo, ref_hi = band_reference(t, u, (gt, gu), width, VECTOR_CELLS)
        np.testing.assert_array_equal(lo, ref_lo)
        np.testing.assert_array_equal(hi, ref_hi)


@pytest.mark.parametrize("d", [1, 2, 3, 4])
def test_small_solve_equals_lapack(d):
    rng = np.random.default_rng(d)
    work, out = np.empty((d, d + 1)), np.empty(d)
    for _ in range(200):
        a = rng.normal(size=(d, d))
        if rng.random() < 0.5:
            a = a @ a.T + 0.1 * np.eye(d)  # a Gram matrix, as the projection's
        b = rng.normal(size=d)
        assert _solve_small(a, b, work, out)
        np.testing.assert_allclose(out, np.linalg.solve(a, b), rtol=1e-9, atol=1e-12)


def test_small_solve_says_singular():
    a = np.array([[1.0, 2.0], [2.0, 4.0]])
    assert not _solve_small(a, np.ones(2), np.empty((2, 3)), np.empty(2))


def test_projection_closes_a_curve():
    rng = np.random.default_rng(9)
    q = rng.normal(size=(80, 2)) + np.array([0.8, 0.0])  # a curve whose ends are far apart
    t = np.linspace(0.0, 1.0, 81)
    res = project_closed(q, t)
    gap = (res.q * np.linalg.norm(res.q, axis=1)[:, None] * np.diff(t)[:, None]).sum(axis=0)
    assert np.linalg.norm(gap) < 1e-9
    assert np.linalg.norm(res.q - q) > 1e-2  # it did move


def _blob(rng, n=60, closed=True):
    th = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    r = 1.0 + 0.25 * np.sin(3 * th + rng.uniform(0, 6)) + 0.1 * np.cos(5 * th)
    return ma.Curve(np.c_[r * np.cos(th), r * np.sin(th)], closed=closed)


@pytest.mark.parametrize("landmarks", [[], [(0.2, 0.3)]])
def test_quick_tier_gives_the_fused_kernels_result(landmarks):
    rng = np.random.default_rng(4)
    a, b = _blob(rng), _blob(rng)
    full = ma.match(a, b, landmarks=landmarks, lam=1.0, method="dp", n_samples=48)
    with kernel_tier.quick_tier():
        quick = ma.match(a, b, landmarks=landmarks, lam=1.0, method="dp", n_samples=48)
    assert quick.energy == full.energy
    np.testing.assert_array_equal(quick.warp.values, full.warp.values)


def test_quick_tier_gives_the_fused_kernels_result_on_real_outlines():
    # MPEG-7 CE-Shape-1 outlines (../shared/data/mpeg7), of one class and of two
    for src, tgt, _ in mpeg7_pairs(np.random.default_rng(3), 3):
        full = ma.match(src, tgt, n_samples=100)
        with kernel_tier.quick_tier():
            quick = ma.match(src, tgt, n_samples=100)
        assert quick.energy == full.energy
        np.testing.assert_array_equal(quick.warp.values, full.warp.values)


def test_quick_tier_never_calls_the_fused_kernels(monkeypatch):
    def refuse(*_args):
        raise AssertionError("a fused kernel was called in the quick tier")

    monkeypatch.setattr(dp_lean, "fill_many", refuse)
    monkeypatch.setattr(dp_kernels, "fill_uniform", refuse)  # what uniform_fill() hands out
    # and the compiled closed solves, which link the fused fill in
    monkeypatch.setattr(alternation, "solve_then_alternate", refuse)
    monkeypatch.setattr(alternation, "alternate_lean", refuse)
    rng = np.random.default_rng(5)
    a, b = _blob(rng), _blob(rng)
    with kernel_tier.quick_tier():
        ma.match(a, b, method="dp", n_samples=40)
    with pytest.raises(AssertionError, match="fused kernel"):
        ma.match(a, b, method="dp", n_samples=40)


def test_quick_tier_ends_once_the_fused_kernels_are_cached(monkeypatch):
    monkeypatch.setitem(kernel_tier._state, "quick", False)
    cached = {"yes": False}
    monkeypatch.setattr(kernel_tier, "_fused_cached", lambda: cached["yes"])
    assert not kernel_tier.quick()
    kernel_tier.enter_quick()
    assert kernel_tier.quick()
    cached["yes"] = True
    assert not kernel_tier.quick()
    cached["yes"] = False
    assert not kernel_tier.quick()  # once back on the fused kernels, it stays there


class _CacheFile:
    """What kernel_tier reads of a kernel's numba cache file."""

    def __init__(self, index_path, entries):
        self._index_path = str(index_path)
        self.entries = entries

    def _load_index(self):
        return self.entries


class _Kernel:
    def __init__(self, cache_file):
        self._cache = type("Cache", (), {"_cache_file": cache_file})()


def test_an_index_of_other_code_does_not_count_as_cached(monkeypatch, tmp_path):
    """After an edit or an upgrade the kernels' index files are still there, stamped for
    the old code (kernel_cache): numba loads nothing from them, so the quick tier stays."""
    from morph_app.core.dp import many as dp_many

    indices = [tmp_path / f"fill{k}.nbi" for k in range(2)]  # one index a kernel
    for index in indices:
        index.write_bytes(b"index")
    fresh = [_CacheFile(index, {"sig": "fill.1.nbc"}) for index in indices]
    monkeypatch.setattr(dp_kernels, "fill_uniform", _Kernel(fresh[0]))
    monkeypatch.setattr(dp_many, "fill_many", _Kernel(fresh[1]))
    monkeypatch.setattr(kernel_tier, "_linked", [])
    assert kernel_tier._fused_cached()
    # the index saved again, stamped for another code's: _load_index finds nothing
    fresh[1].entries = {}
    indices[1].write_bytes(b"an index of other code")
    assert not kernel_tier._fused_cached()
    fresh[1].entries = {"sig": "fill.1.nbc"}
    indices[1].unlink()
    assert not kernel_tier._fused_cached()


def test_an_unchanged_index_is_read_once(tmp_path):
    """The quick tier asks before every DP: an index file is read again only once numba
    has saved it anew (or the stamp changed), not on every question."""
    from morph_app.core import kernel_cache

    index = tmp_path / "k.nbi"
    index.write_bytes(b"index")
    reads = []

    class Counting(_CacheFile):
        def _load_index(self):
            reads.append(1)
            return self.entries

    kernel = _Kernel(Counting(index, {"sig": "k.1.nbc"}))
    assert all(kernel_cache.is_cached(kernel) for _ in range(5))
    assert len(reads) == 1
    kernel._cache._cache_file.entries = {}
    index.write_bytes(b"an index saved again")
    assert not kernel_cache.is_cached(kernel)
    assert len(reads) == 2
