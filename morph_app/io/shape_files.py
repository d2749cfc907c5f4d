"""Shapes of several parts from files: every subpath of an SVG, one part for other formats.

:func:`load_shape` is :func:`~morph_app.io.curve_files.load_curve` for drawings: an SVG
gives every subpath of every shape as a part (holes known by the fill rule,
:func:`~morph_app.io.svg.shape_from_svg`); a ``.csv``/``.txt``/``.npy``/``.json`` curve file
gives its one curve as the one part.
"""

from __future__ import annotations

from pathlib import Path

from ..core.errors import InputError
from ..core.options import check_int
from . import svg as _svg
from .curve_files import load_curve, read_input_bytes

__all__ = ["load_shape"]


def load_shape(path, *, svg_samples: int = 200) -> _svg.ShapeParts:
    """Read the parts of a drawing from a curve file.

    Parameters
    ----------
    path : str or Path
        An ``.svg`` (every subpath of every shape is a part) or any curve file
        :func:`~morph_app.io.curve_files.load_curve` reads (one part).
    svg_samples : int
        Points per SVG part with curved segments (3 to ``MAX_SVG_SAMPLES``).

    Returns
    -------
    ShapeParts
        ``.parts`` (Curves), ``.holes`` (bool per part) and ``.elements``.
    """
    path = Path(path)
    svg_samples = check_int("svg_samples", svg_samples, 3, _svg.MAX_SVG_SAMPLES)
    if path.suffix.lower() != ".svg":
        return _svg.ShapeParts(parts=[load_curve(path)], holes=[False], elements=[0])
    data = read_input_bytes(path)
    try:
        return _svg.shape_from_svg(data, samples=svg_samples)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
