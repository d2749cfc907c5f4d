"""The core's import structure: no loops, no hidden imports, nothing heavy until needed."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import morph_app

CORE = Path(morph_app.__file__).parent / "core"
# the matching pipeline: match -> drivers -> search, solvers, geodesics (names relative to core)
PIPELINE = {"match", "problem", "open_match", "closed.match", "closed.search", "closed.geodesic",
            "geodesic", "gradient.descent", "gradient.start", "gradient.terms", "rotation",
            "sampling", "tolerances"}


def _name(path: Path) -> str:
    """``closed/search.py`` -> ``closed.search`` (a package's ``__init__.py``: ``closed``)."""
    parts = path.relative_to(CORE).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _core_imports(path: Path) -> tuple[set[str], list[int]]:
    """Core modules a module imports at its top level (relative to core: ``dp.solve``), and
    the lines of imports of core modules inside functions or classes."""
    tree = ast.parse(path.read_text())
    package = list(path.relative_to(CORE).parent.parts)
    top, nested = set(), []
    for node in ast.walk(tree):
        if not isinstance(node, ast.ImportFrom) or node.level == 0:
            continue
        if node.level - 1 > len(package):
            continue  # above core (``morph_app._lazy``)
        base = package[:len(package) - (node.level - 1)]
        names = ([".".join(base + node.module.split("."))] if node.module
                 else [".".join(base + [alias.name]) for alias in node.names])
        if node in tree.body:
            top.update(names)
        else:
            nested.append(node.lineno)
    return top, nested


def test_core_import_graph_has_no_cycles_and_no_function_level_imports():
    graph = {}
    for path in sorted(CORE.rglob("*.py")):
        if path.name == "__init__.py":
            continue
        top, nested = _core_imports(path)
        if _name(path) in PIPELINE:
            assert not nested, f"{_name(path)} imports core modules inside functions: {nested}"
        graph[_name(path)] = top
    assert PIPELINE <= set(graph)
    state = {}

    def visit(node, trail):
        if state.get(node) == "done":
            return
        assert state.get(node) != "open", f"import loop: {' -> '.join(trail + [node])}"
        state[node] = "open"
        for dep in graph.get(node, ()):
            visit(dep, trail + [node])
        state[node] = "done"

    for node in graph:
        visit(node, [])
    assert "match" not in graph["closed.match"] and "match" not in graph["open_match"]


def _modules_after(code: str) -> set[str]:
    script = code + "\nimport sys\nprint(' '.join(sys.modules))"
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True)
    return set(out.stdout.split())


def test_errors_and_options_import_neither_numba_nor_scipy():
    mods = _modules_after("import morph_app.core.errors, morph_app.core.options")
    assert "numba" not in mods and "scipy" not in mods


def test_scipy_linalg_waits_for_a_rotation_interpolation():
    mods = _modules_after("import morph_app, morph_app.core.match, morph_app.core.closed.match\n"
                          "import morph_app.core.rotation as r")
    assert "scipy.linalg" not in mods
    mods = _modules_after("import numpy as np\nfrom morph_app.core.rotation import "
                          "rotation_power\nrotation_power(np.diag([1.0, -1.0, -1.0]), 0.5)")
    assert "scipy.linalg" in mods


@pytest.mark.parametrize("name", ["Curve", "Warp", "match", "MatchResult", "SolveOptions",
                                  "InputError", "Cancelled", "evaluate_energy"])
def test_core_public_names_resolve_lazily(name):
    import morph_app.core as core

    assert name in dir(core)
    assert getattr(core, name) is not None
    assert callable(core.match)                 # the function, not the submodule
