"""The documentation site's sources agree with the library: every public name is in the
API reference and every name there resolves; every gallery script has a title. (The build
itself, with warnings as errors, is CI's ``sphinx-build -W``.)"""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest

import morph_app
import morph_app.collections

ROOT = Path(__file__).resolve().parents[1]
API = ROOT / "docs" / "api.rst"
GALLERY = sorted((ROOT / "examples").glob("plot_*.py"))


def _documented() -> dict[str, list[str]]:
    """``currentmodule`` -> the names its autosummary lists."""
    out: dict[str, list[str]] = {}
    module = None
    for line in API.read_text(encoding="utf-8").splitlines():
        m = re.match(r"\.\. currentmodule:: (\S+)", line)
        if m:
            module = m.group(1)
            out.setdefault(module, [])
        elif module and re.match(r"^   [A-Za-z_]\w*$", line):
            out[module].append(line.strip())
    return out


def test_every_documented_name_resolves():
    for module, names in _documented().items():
        mod = importlib.import_module(module)
        for name in names:
            assert getattr(mod, name) is not None, f"{module}.{name}"
            assert getattr(mod, name).__doc__, f"{module}.{name} has no docstring"


@pytest.mark.parametrize("package", [morph_app, morph_app.collections])
def test_every_public_name_is_documented(package):
    listed = set().union(*_documented().values())
    public = {n for n in package.__all__ if not n.startswith("_") and n[0].isalpha()
              and callable(getattr(package, n, None))}
    assert public - listed == set()


@pytest.mark.parametrize("script", GALLERY, ids=[p.name for p in GALLERY])
def test_gallery_scripts_open_with_a_title(script):
    doc = ast.get_docstring(ast.parse(script.read_text(encoding="utf-8")), clean=False)
    lines = doc.strip("\n").splitlines()
    assert len(lines) > 2 and set(lines[1]) == {"="} and len(lines[1]) >= len(lines[0])


def test_the_gallery_has_the_four_topics():
    names = {p.stem for p in GALLERY}
    assert {"plot_open_curves_landmarks", "plot_closed_curves", "plot_motion_blend",
            "plot_collection"} <= names
