"""The kernels' cache stamp covers the modules a kernel calls (morph_app.core.kernel_cache)."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from morph_app.core import kernel_cache
from morph_app.core.dp import kernels, kernels_block

REPO = Path(__file__).resolve().parents[2]


def test_morph_app_kernels_are_stamped_with_the_package_digest():
    locator = kernels.fill_uniform._cache._impl.locator
    assert type(locator).__name__ == "PackageStampLocator"
    own, digest = locator.get_source_stamp()
    assert digest == kernel_cache.package_digest(kernel_cache.PACKAGE_ROOT,
                                                 kernel_cache.OUTSIDE_KERNELS)
    # the folder and the file's own stamp are numba's, as without the locator
    from numba.core import caching

    numba_own = next(loc for cls in kernel_cache._NUMBA_LOCATORS
                     if (loc := cls.from_function(kernels.fill_uniform.py_func,
                                                  kernels.__file__)) is not None)
    assert locator.get_cache_path() == numba_own.get_cache_path()
    assert own == numba_own.get_source_stamp()
    assert isinstance(numba_own, caching._CacheLocator)
    # a callee's module and the caller's share the digest: a change to either stales both
    assert kernels_block.row_fused._cache._impl.locator.get_source_stamp()[1] == digest


def test_digest_follows_every_module_but_the_folders_outside(tmp_path):
    root = tmp_path / "pkg"
    for rel in ("__init__.py", "core/a.py", "core/consts.py", "gui/window.py"):
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(f"# {rel}\n")
    digest = kernel_cache.package_digest.__wrapped__
    before = digest(root, ("gui",))
    (root / "gui/window.py").write_text("# the window, edited\n")
    assert digest(root, ("gui",)) == before
    (root / "core/consts.py").write_text("LIMIT = 3\n")
    changed = digest(root, ("gui",))
    assert changed != before
    (root / "core/consts.py").rename(root / "core/limits.py")  # same bytes, another module
    assert digest(root, ("gui",)) != changed


CALLER = """
from numba import njit

from .callee import value


@njit(cache=True)
def caller():
    return value() + 10
"""


def _run(pkg_parent: Path, cache_dir: Path, stamped: bool) -> int:
    code = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(pkg_parent)!r})
        if {stamped!r}:
            from morph_app.core import kernel_cache
            kernel_cache.install({str(pkg_parent / 'kpkg')!r})
        from kpkg.caller import caller
        print(caller())
    """)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache_dir), "PYTHONPATH": str(REPO)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, check=True, timeout=120)
    return int(out.stdout.split()[-1])


@pytest.mark.parametrize("stamped", [False, True])
def test_a_changed_callee_is_compiled_afresh_into_its_caller(tmp_path, stamped):
    """The failure this module exists for, end to end: a cached caller, its callee's file
    edited, a new process. numba alone loads the caller with the old callee inlined."""
    pkg = tmp_path / "kpkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "caller.py").write_text(CALLER)
    callee = pkg / "callee.py"
    callee.write_text("from numba import njit\n\n\n@njit(cache=True)\ndef value():\n"
                      "    return 1\n")
    cache = tmp_path / "cache"
    assert _run(tmp_path, cache, stamped) == 11
    callee.write_text(callee.read_text().replace("return 1", "return 2"))
    got = _run(tmp_path, cache, stamped)
    if stamped:
        assert got == 12
    elif got == 12:
        pytest.skip("this numba restamps a caller whose callee changed: the locator could go")
    else:
        assert got == 11  # stale: the premise of kernel_cache


def test_an_index_of_older_code_is_not_cached(monkeypatch):
    """After an edit the index files are still there, stamped for the old code: numba loads
    nothing from them, so neither the app's cold-cache check nor the quick tier counts them."""
    import numpy as np

    from morph_app.runtime import warmup

    q = np.ones((4, 2))
    kernels.prefix_norms(q, np.full(4, 0.25), np.empty(5))  # compiled or loaded: indexed
    assert kernel_cache.is_cached(kernels.prefix_norms)
    cache_file = kernels.prefix_norms._cache._cache_file
    monkeypatch.setattr(cache_file, "_source_stamp", ("older code",))
    assert not kernel_cache.is_cached(kernels.prefix_norms)
    assert warmup.cache_is_cold()
