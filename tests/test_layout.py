"""The package's floor plan holds (issue 29): argparse lives only in ``morph_app/cli/``; a
headless export imports the gui only to draw pixels."""

from __future__ import annotations

import ast
import os
from pathlib import Path

import morph_app

PACKAGE = Path(morph_app.__file__).parent


def _imported_roots(path: Path) -> set[str]:
    """Top-level names of every module ``path`` imports (at any depth of the file)."""
    roots = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            roots.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            roots.add(node.module.split(".")[0])
    return roots


def test_argparse_is_imported_only_by_the_command_line_package():
    users = sorted(str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py")
                   if "argparse" in _imported_roots(p))
    assert users, "the command line imports argparse"
    assert all(u.startswith("cli/") for u in users), users


def test_the_old_command_modules_are_gone():
    from morph_app import _module_available

    for name in ("morph_app.cli_options", "morph_app.cli_shapes",
                 "morph_app.motion.command", "morph_app.collections.command"):
        assert not _module_available(name), name
    for name in ("morph_app.cli.match", "morph_app.cli.motion",
                 "morph_app.cli.collections", "morph_app.cli.options"):
        assert _module_available(name), name


def _gui_modules_after_match(tmp_path, fmt: str, out: str) -> list[str]:
    import subprocess
    import sys

    import numpy as np

    s = np.linspace(0, 1, 40)
    np.savetxt(tmp_path / "a.csv", np.c_[s, np.sin(3 * s)], delimiter=",")
    np.savetxt(tmp_path / "b.csv", np.c_[s, np.cos(3 * s)], delimiter=",")
    code = ("import sys; from morph_app.cli import main; "
            f"rc = main(['match', 'a.csv', 'b.csv', '--samples', '20', '--frames', {out!r}, "
            f"'--format', {fmt!r}, '--n-frames', '3', '--size', '64x48']); "
            "print(rc, sorted(m for m in sys.modules if m.startswith('morph_app.gui')))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, cwd=tmp_path,
                         env={**os.environ, "QT_QPA_PLATFORM": "offscreen",
                              "PYTHONPATH": str(PACKAGE.parent)})
    rc, _, mods = res.stdout.strip().splitlines()[-1].partition(" ")
    assert rc == "0", res.stderr
    import ast

    return ast.literal_eval(mods)  # the printed list of module names


def test_a_headless_export_imports_the_gui_only_to_draw_pixels(tmp_path):
    assert _gui_modules_after_match(tmp_path, "svg", "svgs") == []
    assert _gui_modules_after_match(tmp_path, "lottie", "m.json") == []
    gui = _gui_modules_after_match(tmp_path, "png", "pngs")
    assert "morph_app.gui.render" in gui
    assert not any(m.startswith(("morph_app.gui.app", "morph_app.gui.main_window"))
                   for m in gui)


def _floor_plan() -> str:
    text = (PACKAGE.parent / "docs" / "design.md").read_text(encoding="utf-8")
    assert "## 9. Floor plan" in text
    return text.split("## 9. Floor plan", 1)[1].split("\n## ", 1)[0]


def test_the_floor_plan_names_every_module():
    plan = _floor_plan()
    missing = []
    for path in sorted(PACKAGE.rglob("*.py")):
        folder = path.parent.relative_to(PACKAGE.parent).as_posix()
        heading = f"**`{folder}/`**"
        assert heading in plan, f"no floor-plan folder {heading}"
        rooms = plan.split(heading, 1)[1].split("\n**`", 1)[0]
        if f"- `{path.name}` — " not in rooms:
            missing.append(f"{folder}/{path.name}")
    assert not missing, f"modules without a floor-plan line: {missing}"


def test_the_routes_name_modules_that_exist():
    import re

    routes = _floor_plan().split("### Folders", 1)[0]
    named = set(re.findall(r"`((?:[a-z_]+/)*[a-z_0-9]+\.py)`", routes))
    assert len(named) > 20
    gone = sorted(n for n in named if not (PACKAGE / n).exists())
    assert not gone, gone
