"""The package's floor plan holds: argparse lives only in ``morph_app/cli/`` (issue 29)."""

from __future__ import annotations

import ast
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
    for name in ("morph_app.cli.match", "morph_app.cli.shapes", "morph_app.cli.motion",
                 "morph_app.cli.collections", "morph_app.cli.options"):
        assert _module_available(name), name
