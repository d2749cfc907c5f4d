"""No import circle anywhere in the package, function-level imports included (issue 29).

The graph is built from the source with :mod:`ast`: every ``import`` and ``from … import``
statement of every module, at module level, inside functions and under ``TYPE_CHECKING``
alike, resolved to the package's own modules (``from . import x`` names the submodule ``x``
when there is one). A function-level import hides a circle from Python until the function
runs, and the import-linter's layers contract sees only imports between layers, so a circle
inside one folder (``collections/distances → inputs → motions → mean → distances``) went
unseen before this test.
"""

from __future__ import annotations

import ast
from pathlib import Path

import morph_app

PACKAGE_DIR = Path(morph_app.__file__).parent


def module_files(root: Path, package: str) -> dict[str, Path]:
    """Every module of the package below ``root``: dotted name -> file."""
    found = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join([package, *parts])] = path
    return found


def _resolve(importer: str, is_package: bool, level: int, name: str | None) -> str:
    if level == 0:
        return name or ""
    base = importer.split(".")
    base = base if is_package else base[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def import_graph(root: Path, package: str) -> dict[str, set[str]]:
    """Module -> the package's modules it imports anywhere in its source."""
    files = module_files(root, package)
    graph: dict[str, set[str]] = {m: set() for m in files}
    for module, path in files.items():
        is_package = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(module, is_package, node.level, node.module)
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    targets.append(sub if sub in files else base)
            for target in targets:
                # ``import a.b.c`` of a name that is not a module: its longest module prefix
                while target and target not in files:
                    target = target.rpartition(".")[0]
                if target and target != module:
                    graph[module].add(target)
    return graph


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One circle ``[a, b, …, a]`` through each strongly connected group of modules."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[set[str]] = []

    def visit(v: str) -> None:  # Tarjan; the package is far shallower than the stack limit
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.add(w)
                if w == v:
                    break
            if len(group) > 1:
                groups.append(group)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return [_circle(graph, group) for group in groups]


def _circle(graph: dict[str, set[str]], group: set[str]) -> list[str]:
    """A shortest circle through the group's first module (breadth first, inside it)."""
    start = min(group)
    previous = {start: ""}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph[v] & group):
                if w == start:
                    chain = []
                    while v:
                        chain.append(v)
                        v = previous[v]
                    return [*reversed(chain), start]
                if w not in previous:
                    previous[w] = v
                    nxt.append(w)
        frontier = nxt
    raise AssertionError(f"no circle in the group {sorted(group)}")


def test_the_package_has_no_import_circle():
    graph = import_graph(PACKAGE_DIR, "morph_app")
    assert len(graph) > 100  # the whole package was read
    cycles = find_cycles(graph)
    assert not cycles, "import circles:\n" + "\n".join(" -> ".join(c) for c in cycles)


def _write(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


def test_a_circle_through_a_function_level_import_is_found(tmp_path):
    _write(tmp_path, {
        "__init__.py": "",
        "sub/__init__.py": "from .a import f\n",
        "sub/a.py": "from .b import g\n\ndef f():\n    return g()\n",
        "sub/b.py": "def g():\n    from .. import c\n    return c\n",
        "c.py": "import pkg.sub.a as a\nimport numpy\n",
        "leaf.py": "from .sub import a\n",
    })
    graph = import_graph(tmp_path, "pkg")
    assert graph["pkg.sub.b"] == {"pkg.c"}
    assert graph["pkg.leaf"] == {"pkg.sub.a"}  # ``from .sub import a`` names the module
    assert find_cycles(graph) == [["pkg.c", "pkg.sub.a", "pkg.sub.b", "pkg.c"]]


def test_a_package_without_circles_passes(tmp_path):
    _write(tmp_path, {
        "__init__.py": "from .a import f\n",
        "a.py": "from .b import g\n\ndef f():\n    from .c import h\n    return g() + h()\n",
        "b.py": "def g():\n    return 1\n",
        "c.py": "from . import b\n\ndef h():\n    return b.g()\n",
    })
    assert find_cycles(import_graph(tmp_path, "pkg")) == []
