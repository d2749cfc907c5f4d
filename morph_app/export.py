"""Moved to :mod:`morph_app.gui.export` (it draws frames with the gui's renderer).

A thin lazy shim so ``from morph_app.export import export_geodesic`` keeps working; new code
imports :mod:`morph_app.gui.export`. Nothing below ``gui`` may import this module.
"""

from __future__ import annotations

_NAMES = ("export_geodesic", "check_export_options", "EXPORT_FORMATS", "FOLDER_FORMATS")


def __getattr__(name):
    if name in _NAMES:
        from .gui import export

        return getattr(export, name)
    raise AttributeError(f"module 'morph_app.export' has no attribute {name!r}")
