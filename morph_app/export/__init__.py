"""Export orchestration, Qt-free: what is written, checked before anything is.

:mod:`.geodesic` validates an export (format, frames, fps, size, the destination), then
writes it through the writers of :mod:`morph_app.io`; image frames are drawn by a renderer
the caller passes in (the app's offscreen one, :func:`morph_app.gui.render.render_frames`).

The layer sits below ``gui/`` and above ``model/`` (it reads the palette and the frame
overlays there); it never imports Qt or the gui (import-linter contracts in pyproject.toml).
"""

from .geodesic import (
    EXPORT_FORMATS,
    FOLDER_FORMATS,
    IMAGE_FORMATS,
    Renderer,
    check_export_options,
    export_geodesic,
    suffix_for_format,
)

__all__ = ["export_geodesic", "check_export_options", "EXPORT_FORMATS", "FOLDER_FORMATS",
           "IMAGE_FORMATS", "Renderer", "suffix_for_format"]
