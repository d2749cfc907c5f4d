"""Lazily exported package names (``morph_app/_lazy.py``): loaded once, on first use."""

from __future__ import annotations

import subprocess
import sys
import types

import pytest

from morph_app._lazy import LazyExports


def _package(name="morph_app.core", submodules=False):
    namespace = {"__all__": ["Curve"]}
    lazy = LazyExports(name, namespace, {"Curve": ".curve"}, submodules=submodules)
    return lazy, namespace


def test_a_name_loads_from_its_module_and_is_kept():
    from morph_app.core.curve import Curve

    lazy, namespace = _package()
    assert lazy.getattr("Curve") is Curve
    assert namespace["Curve"] is Curve  # the next look-up never reaches __getattr__


def test_unknown_names_are_attribute_errors():
    lazy, _ = _package(submodules=True)
    for name in ("Nope", "_private", "a.b", "landmarks_x"):
        with pytest.raises(AttributeError, match="module 'morph_app.core' has no attribute"):
            lazy.getattr(name)


def test_submodules_only_when_asked():
    lazy, _ = _package(submodules=True)
    assert isinstance(lazy.getattr("landmarks"), types.ModuleType)
    plain, _ = _package()
    with pytest.raises(AttributeError):
        plain.getattr("landmarks")


def test_dir_lists_public_names_before_they_load():
    lazy, _ = _package()
    assert lazy.dir() == ["Curve", "__all__"]


@pytest.mark.parametrize("package, name", [
    ("morph_app", "Curve"), ("morph_app", "io"), ("morph_app.core", "SolveOptions"),
    ("morph_app.core", "landmarks"), ("morph_app.collections", "nearest"),
    ("morph_app.motion", "read_bvh"),
])
def test_packages_import_light_and_resolve_on_use(package, name):
    # a fresh interpreter: this one has long imported everything
    code = (f"import sys, importlib; p = importlib.import_module({package!r}); "
            "heavy = [m for m in ('numba', 'scipy') if m in sys.modules]; "
            f"getattr(p, {name!r}); print(heavy)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"
