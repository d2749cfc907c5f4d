"""Public names of a package that load on first use (PEP 562), written once.

A package keeps ``{name: submodule}`` and hands a :class:`LazyExports` its module-level
``__getattr__`` and ``__dir__``, so importing the package (and ``--help``) never loads the
numerics behind its names (numba, scipy).
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Mapping

__all__ = ["LazyExports"]


class LazyExports:
    """The ``__getattr__`` and ``__dir__`` of a package with lazily loaded names.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    namespace : dict
        Its ``globals()``: a name, once loaded, is stored there and skips ``__getattr__``.
    exports : mapping of str to str
        Public name -> module defining it, relative to ``package`` (``".curve"``).
    submodules : bool
        Also reach a not yet imported submodule as an attribute (``morph_app.core.landmarks``).
    """

    def __init__(self, package: str, namespace: dict, exports: Mapping[str, str], *,
                 submodules: bool = False):
        self.package = package
        self.namespace = namespace
        self.exports = dict(exports)
        self.submodules = submodules

    def getattr(self, name: str):
        """The package's ``__getattr__``: load ``name`` from its module and keep it."""
        module = self.exports.get(name)
        if module is not None:
            value = getattr(importlib.import_module(module, self.package), name)
            self.namespace[name] = value  # later look-ups skip this function
            return value
        if self.submodules and self._is_submodule(name):
            return importlib.import_module(f".{name}", self.package)
        raise AttributeError(f"module {self.package!r} has no attribute {name!r}")

    def dir(self) -> list[str]:
        """The package's ``__dir__``: what it holds and every public name."""
        return sorted(set(self.namespace) | set(self.namespace.get("__all__", ())))

    def _is_submodule(self, name: str) -> bool:
        # found without importing it: the package itself is already imported
        return (name.isidentifier() and not name.startswith("_")
                and importlib.util.find_spec(f"{self.package}.{name}") is not None)
