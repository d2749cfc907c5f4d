"""The bundled example projects (``resources/examples/*.morph.json``).

Qt-free: the CLI lists them (``morph-app examples``) and the app opens them (File →
Examples, ``morph-app --example NAME``). The files are built by
``resources/examples/make_examples.py``.

Examples
--------
>>> names = [ex.name for ex in list_examples()]
>>> "hands-fingertips" in names
True
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from .core.errors import InputError
from .resources import resource_dir

__all__ = ["Example", "EXAMPLES_DIR", "list_examples", "load_example", "example_path"]

EXAMPLES_DIR = resource_dir("examples")
_SUFFIX = ".morph.json"


@dataclass(frozen=True)
class Example:
    """One bundled example: its short name, a one-line description and its project file."""

    name: str
    description: str
    path: Path


def list_examples() -> list[Example]:
    """All bundled examples, sorted by name."""
    out = []
    for path in sorted(EXAMPLES_DIR.glob(f"*{_SUFFIX}")):
        name = path.name[: -len(_SUFFIX)]
        try:
            # only the description is read here; the project itself goes through io
            with open(path, encoding="utf-8") as fh:
                description = str(json.load(fh).get("description", ""))
        except (OSError, ValueError):
            description = "(unreadable example file)"
        out.append(Example(name=name, description=description, path=path))
    return out


def example_path(name: str) -> Path:
    """The project file of the example called ``name``.

    Raises
    ------
    InputError
        No example has that name; the message lists the known ones.
    """
    known = list_examples()
    for ex in known:
        if ex.name == name:
            return ex.path
    names = ", ".join(ex.name for ex in known) or "(none installed)"
    raise InputError(f"no example called {name!r}; known examples: {names}")


def load_example(name: str):
    """The example called ``name`` as a :class:`morph_app.io.Project`.

    Raises
    ------
    InputError
        Unknown name (the message lists the known ones) or an unreadable file.
    """
    from .io import load_project  # io imports core only; kept lazy so listing stays cheap

    project = load_project(example_path(name))
    if not getattr(project, "name", ""):
        project.name = name
    return project
