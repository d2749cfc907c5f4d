"""Docs that run: every docstring example of the library and every script in ``examples/``."""

from __future__ import annotations

import doctest
import importlib
import os
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import morph_app

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


def _library_modules() -> list[str]:
    """Every module below morph_app except the Qt layer (its examples need a window)."""
    names = []
    for info in pkgutil.walk_packages(morph_app.__path__, prefix="morph_app."):
        if info.name.startswith("morph_app.gui") or info.name.endswith("__main__"):
            continue
        names.append(info.name)
    return names


def _with_examples() -> list[str]:
    out = []
    for name in _library_modules():
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None or not spec.origin.endswith(".py"):
            continue
        lines = [ln for ln in Path(spec.origin).read_text(encoding="utf-8").splitlines()
                 if ">>>" in ln]
        if any("doctest: +SKIP" not in ln for ln in lines):  # something that runs
            out.append(name)
    return out


@pytest.mark.parametrize("name", _with_examples())
def test_docstring_examples_run(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, f"{name} has '>>>' but doctest found no example"
    assert result.failed == 0


def test_doctests_are_found():
    # the public entry points document themselves with runnable examples
    assert {"morph_app.core.match", "morph_app.core.curve"} <= set(_with_examples())


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_script_runs(script, tmp_path):
    if script.name == "motion_blend.py":
        pytest.importorskip("matplotlib")
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", MPLBACKEND="Agg")
    done = subprocess.run([sys.executable, str(script), str(tmp_path)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    pictures = list(tmp_path.glob("*.png"))
    assert pictures, "the example wrote no picture"
    from PIL import Image

    for png in pictures:
        with Image.open(png) as im:
            assert im.width > 100 and im.height > 100
            # not a blank canvas: the drawing has more than one colour
            assert len(im.convert("RGB").getcolors(maxcolors=1 << 20) or [0, 0]) > 1
