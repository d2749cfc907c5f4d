"""numba's on-disk cache, kept fresh across modules: ``njit`` for every kernel of morph_app.

numba stamps a cached kernel with its own source file only. A kernel compiled with a call
to a kernel of another module (``row_fused`` in every uniform fill, ``band_solve`` in the
compiled alternation) or with another module's constant has that code inlined, so after the
other file changes the cached entry is stale and is still loaded: a checkout after
``git pull``, or an install that keeps the caller's file, runs the old callee. (Once, here,
such an entry failed with "'descr' is NULL" on boxing its result; a quieter one computes
the old sums.)

:func:`install` puts a cache locator in front of numba's for the files under a package
root. It finds the folder numba's own locators would (``NUMBA_CACHE_DIR``, the module's
``__pycache__``, the user-wide cache, in numba's order) and stamps each entry with numba's
stamp of the kernel's file *and* a digest of every module a kernel can reach: for morph_app
all of it but ``cli/``, ``gui/`` and ``export/``, which the import contracts
(``pyproject.toml``) keep above every layer that holds kernels. Any change there compiles
the kernels afresh once; no stale entry loads. An explicit ``NUMBA_CACHE_LOCATOR_CLASSES``
is the user's choice and is left alone.

Every kernel module takes ``njit`` from here rather than from numba, so the locator is in
place before the first of them is decorated (numba finds a kernel's cache when it
decorates it). The locator uses numba's locator interface (``numba.core.caching``, there
since numba 0.29); should it be missing, the kernels cache as numba alone would (a test
checks that it is in place: ``tests/core/test_kernel_cache.py``).
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

from numba import njit

__all__ = ["njit", "install", "is_cached", "package_digest", "PACKAGE_ROOT",
           "OUTSIDE_KERNELS"]

#: the package whose kernels this module's locator stamps
PACKAGE_ROOT = Path(__file__).resolve().parents[1]
#: its folders no kernel can reach (the layers above every kernel's, pyproject.toml)
OUTSIDE_KERNELS = ("cli", "gui", "export")

#: package roots (resolved) and the top-level folders under each left out of the digest
_roots: dict[str, tuple[str, ...]] = {}


@functools.cache
def package_digest(root: Path, outside: tuple[str, ...] = ()) -> str:
    """SHA-256 over the relative path and bytes of every ``.py`` file under ``root``, but
    those in its top-level folders ``outside``: a kernel's cache is fresh while it holds."""
    digest = hashlib.sha256()
    for path in sorted(Path(root).rglob("*.py")):
        rel = path.relative_to(root)
        if rel.parts[0] in outside:
            continue
        digest.update(rel.as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


#: is_cached's verdicts: index path -> (its size, mtime and the stamp read against, verdict)
_verdicts: dict[str, tuple[tuple, bool]] = {}


def is_cached(kernel) -> bool:
    """Whether numba would load ``kernel`` (a dispatcher) from its cache: its index exists
    and is stamped for this code (an index of older code loads nothing: the kernel compiles
    on its first call). An index can exist for other argument types; then the kernel still
    compiles, slower, never wrong.

    The first-run tier asks before every DP (:func:`~morph_app.core.dp.kernel_tier.quick`);
    reading and unpickling the index each time cost about 0.1 ms a kernel, so the verdict is
    kept until the index file (numba rewrites it on every save) or the stamp changes.
    """
    cache_file = getattr(getattr(kernel, "_cache", None), "_cache_file", None)
    index = getattr(cache_file, "_index_path", None)
    if not isinstance(index, str):
        return False
    try:
        st = os.stat(index)
    except OSError:
        return False
    load = getattr(cache_file, "_load_index", None)
    if load is None:
        return True
    key = (st.st_size, st.st_mtime_ns, getattr(cache_file, "_source_stamp", None))
    known = _verdicts.get(index)
    if known is not None and known[0] == key:
        return known[1]
    verdict = bool(load())
    _verdicts[index] = (key, verdict)
    return verdict


def _root_of(py_file: str) -> str | None:
    real = os.path.realpath(py_file)
    for root in _roots:
        if real.startswith(root + os.sep):
            return root
    return None


@functools.cache
def _locator_class():
    """The locator class (built on first use: numba's caching module is imported then)."""
    from numba.core import caching

    class PackageStampLocator(caching._CacheLocator):
        """numba's own locator for a kernel under an installed root, its stamp joined by
        the digest of the modules the root's kernels can reach."""

        def __init__(self, inner, root: str):
            self._inner = inner
            self._root = root

        def ensure_cache_path(self):
            self._inner.ensure_cache_path()

        def get_cache_path(self):
            return self._inner.get_cache_path()

        def get_source_stamp(self):
            return (self._inner.get_source_stamp(),
                    package_digest(Path(self._root), _roots[self._root]))

        def get_disambiguator(self):
            return self._inner.get_disambiguator()

        @classmethod
        def from_function(cls, py_func, py_file):
            root = _root_of(py_file)
            if root is None:
                return None
            for other in _NUMBA_LOCATORS:
                inner = other.from_function(py_func, py_file)
                if inner is not None:
                    return cls(inner, root)
            return None

    return PackageStampLocator, caching


_NUMBA_LOCATORS: list = []


def install(root: Path, outside: tuple[str, ...] = ()) -> bool:
    """Stamp the cached kernels of the files under ``root`` with the digest of its modules
    (but its top-level folders ``outside``); returns whether the locator is in place.

    Kernels decorated before the call keep numba's stamp.
    """
    try:
        cls, caching = _locator_class()
        # CacheImpl in recent numba, _CacheImpl in older ones
        impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
        locators = impl._locator_classes
    except (ImportError, AttributeError):  # pragma: no cover - a numba without them
        return False
    _roots[os.path.realpath(root)] = tuple(outside)
    if not any(c.__name__ == cls.__name__ for c in locators):
        _NUMBA_LOCATORS[:] = list(locators)
        impl._locator_classes = [cls, *locators]
    return True


install(PACKAGE_ROOT, OUTSIDE_KERNELS)
