"""Imports that cost nothing: help, listings and argument errors load neither numba nor scipy.

Each check runs in a fresh interpreter (``sys.modules`` of this one is long polluted) and
reports which of the heavy modules the command imported.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import morph_app

# the probes run in another folder: they import the morph_app under test (this checkout's,
# not whichever one is installed)
_ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(
    [str(Path(morph_app.__file__).parent.parent), os.environ.get("PYTHONPATH", "")])}

HEAVY = ("numba", "scipy", "scipy.linalg", "PySide6", "pyqtgraph")

_PROBE = """
import contextlib, io, json, sys
argv = json.loads(sys.argv[1])
out, err = io.StringIO(), io.StringIO()
with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
    if argv is None:
        import morph_app
        rc = 0
    else:
        from morph_app.cli import main
        rc = main(argv)
heavy = [m for m in json.loads(sys.argv[2]) if m in sys.modules]
print(json.dumps({"rc": rc, "heavy": heavy, "out": out.getvalue(), "err": err.getvalue()}))
"""


def _motion_package_is_light() -> bool:
    # ``morph-app motion --help`` needs morph_app.motion's __init__ and command module to
    # defer their numerics (the motion engineer's part); until then those rows are xfail
    code = ("import sys, morph_app.cli.motion; "
            f"print(any(m in sys.modules for m in {list(HEAVY)!r}))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    return proc.stdout.strip() == "False"


_MOTION = pytest.mark.xfail(not _motion_package_is_light(), strict=True,
                            reason="morph_app.motion imports numba/scipy on import")


def _collections_cli_exists() -> bool:
    from morph_app import _module_available

    return _module_available("morph_app.cli.collections")


_COLLECTIONS = pytest.mark.skipif(not _collections_cli_exists(),
                                  reason="morph_app.cli.collections not present")


def _probe(argv, cwd) -> dict:
    proc = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(argv), json.dumps(HEAVY)],
                          capture_output=True, text=True, timeout=120, cwd=cwd, env=_ENV)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.fixture(scope="module")
def curves(tmp_path_factory):
    d = tmp_path_factory.mktemp("curves")
    (d / "a.csv").write_text("0,0\n1,0\n1,1\n2,1\n")
    (d / "b.csv").write_text("0,0\n1,1\n2,0\n3,1\n")
    return d


def test_import_morph_app_is_light(curves):
    res = _probe(None, curves)
    assert res["heavy"] == []


@pytest.mark.parametrize("argv, rc, words", [
    (["--help"], 0, "subcommands"),
    (["examples"], 0, "hands-fingertips"),
    (["match", "--help"], 0, "--samples"),
    pytest.param(["motion", "--help"], 0, "BVH", marks=_MOTION),
    (["match"], 2, "required"),
    (["match", "a.csv", "b.csv", "--samples", "0"], 2, "--samples"),
    (["match", "a.csv", "b.csv", "--samples", "many"], 2, "--samples"),
    (["match", "a.csv", "b.csv", "--neighborhood", "99"], 2, "--neighborhood"),
    (["match", "a.csv", "b.csv", "--lam", "-1"], 2, "--lam"),
    (["match", "a.csv", "b.csv", "--method", "fast"], 2, "method"),
    (["match", "a.csv", "b.csv", "--landmark", "2:0"], 2, "landmark"),
    (["match", "a.csv", "b.csv", "--frames", "o", "--n-frames", "100000000"], 2, "frames"),
    (["match", "a.csv", "b.csv", "--frames", "o", "--format", "webm"], 2, "format"),
    (["match", "a.csv", "b.csv", "--frames", "o", "--fps", "1e9"], 2, "fps"),
    (["match", "a.csv", "b.csv", "--frames", "o", "--size", "1x1"], 2, "size"),
    (["match", "missing.csv", "b.csv"], 2, "not found"),
    pytest.param(["motion"], 2, "required", marks=_MOTION),
    pytest.param(["motion", "a.bvh", "b.bvh", "--t", "5"], 2, "--t", marks=_MOTION),
    (["nosuchfile.csv"], 2, "no such file"),
    pytest.param(["distances", "--help"], 0, "--overwrite", marks=_COLLECTIONS),
    pytest.param(["nearest", "--help"], 0, "--overwrite", marks=_COLLECTIONS),
    pytest.param(["nearest"], 2, "required", marks=_COLLECTIONS),
])
def test_cli_without_numba_or_scipy(curves, argv, rc, words):
    res = _probe(argv, curves)
    assert res["rc"] == rc, res
    assert words in res["out"] + res["err"]
    assert res["heavy"] == [], f"{argv} imported {res['heavy']}"


def test_every_public_name_of_morph_app_still_resolves():
    import morph_app as ma
    from morph_app import _module_available

    for name in ("Curve", "Warp", "InputError", "InternalError", "Cancelled", "match",
                 "MatchResult", "SolveOptions", "io", "__version__"):
        assert name in ma.__all__ and getattr(ma, name) is not None
    assert issubclass(ma.InputError, ValueError)
    assert ma.Curve is ma.core.Curve and ma.io.load_curve is not None
    assert ma.motion.__name__ == "morph_app.motion"
    optional = {"audit_landmarks": ".core.audit", "suggest_landmarks": ".core.suggest",
                "self_crossings": ".animation.crossings", "distance_matrix": ".collections",
                "nearest": ".collections", "elastic_mean": ".collections",
                "shape_modes": ".collections"}
    for name, module in optional.items():
        assert (name in ma.__all__) == _module_available(module), name
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        ma.nonexistent  # noqa: B018


def test_module_available_does_not_import_parents():
    res = subprocess.run(
        [sys.executable, "-c",
         "import sys; from morph_app import _module_available as m; "
         "print(m('morph_app.cli.motion'), m('morph_app.nope.command'), "
         "'morph_app.cli' in sys.modules)"],
        capture_output=True, text=True, timeout=120)
    assert res.stdout.split() == ["True", "False", "False"], res.stderr


def test_star_import_gives_every_listed_name():
    import morph_app as ma

    ns: dict = {}
    exec("from morph_app import *", ns)  # the star import under test
    assert set(ma.__all__) <= set(ns)


# -- an open match in a fresh process: only what it uses (issue 27) --------------------------
_MATCH_PROBE = """
import gc, json, sys
import numpy as np
import morph_app as ma
from numba.core.registry import CPUDispatcher
x = np.linspace(0.0, 1.0, 60)
closed = json.loads(sys.argv[2])
if closed:
    th = np.linspace(0.0, 2 * np.pi, 40, endpoint=False)
    a, b = np.c_[np.cos(th), np.sin(th)], np.c_[np.cos(th), 0.5 * np.sin(th)]
else:
    a, b = np.c_[x, np.sin(5 * x)], np.c_[x, np.cos(4 * x)]
ma.match(ma.Curve(a, closed=closed), ma.Curve(b, closed=closed), method=sys.argv[1],
         n_samples=60)
loaded = sorted(f"{d.py_func.__module__}.{d.py_func.__name__}" for d in gc.get_objects()
                if isinstance(d, CPUDispatcher) and d.signatures)
print(json.dumps({"modules": sorted(sys.modules), "kernels": loaded}))
"""

# what the closed-curve match, the collections and the FFT smoother of closed warps bring
_NOT_FOR_OPEN = ("morph_app.core.closed.match", "morph_app.core.closed.search",
                 "morph_app.core.closed.geodesic", "morph_app.core.dp.lean",
                 "morph_app.core.dp.many", "morph_app.core.dp.forced_many",
                 "morph_app.core.closed.rotation_rolls", "morph_app.collections", "scipy.fft",
                 "scipy.special")


def _match_probe(method: str, closed: bool) -> dict:
    proc = subprocess.run([sys.executable, "-c", _MATCH_PROBE, method, json.dumps(closed)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.parametrize("method", ["dp", "dp+gradient", "gradient"])
def test_an_open_match_imports_no_closed_curve_code_and_no_fft(method):
    res = _match_probe(method, closed=False)
    extra = [m for m in _NOT_FOR_OPEN if m in res["modules"]]
    assert extra == [], f"an open {method} match imported {extra}"


def test_an_open_dp_match_loads_only_the_kernels_it_calls():
    res = _match_probe("dp", closed=False)
    # the banded fill and its backtrack (the Gram entries per tile, inside the fill)
    assert res["kernels"] == ["morph_app.core.dp.band_fill._backtrack_banded",
                              "morph_app.core.dp.band_fill.fill_banded"]


def test_a_closed_match_does_load_the_closed_search():
    # the probe would notice: the same script on closed curves imports what open ones do not
    res = _match_probe("dp", closed=True)
    assert "morph_app.core.closed.search" in res["modules"]
