"""Curve files: ``.csv``/``.txt``, ``.npy``, ``.json`` and ``.svg`` (docs/design.md §4).

Every reader turns every problem with the file into an :class:`InputError` that names the
file and says what is wrong (with the line number where there is one). Text and NumPy
files carry no closedness flag: a curve whose last point repeats its first is read as
closed, and closed curves are written that way.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np

from ..core.curve import Curve
from ..core.errors import InputError
from ..core.options import check_int
from . import svg as _svg
from .atomic import atomic_target, atomic_write_text
from .table import parse_table

__all__ = ["load_curve", "save_curve", "curve_to_dict", "curve_from_dict", "parse_json_bytes",
           "read_input_bytes", "as_floats", "CURVE_SUFFIXES", "MAX_INPUT_BYTES"]

CURVE_SUFFIXES = (".csv", ".txt", ".npy", ".json", ".svg")
MAX_SVG_SAMPLES = _svg.MAX_SVG_SAMPLES
MAX_POINTS = 10_000_000


def load_curve(path, *, svg_element=None, svg_samples: int = 200,
               max_points: int = 100_000) -> Curve:
    """Read a curve from a file.

    Parameters
    ----------
    path : str or Path
        A ``.csv``/``.txt`` (two or more numeric columns, optional header row, separated by
        commas, semicolons or whitespace), ``.npy`` (an ``(N, d)`` numeric array, never
        unpickled), ``.json`` (``{"points": [[x, y], ...], "closed": false}``, optional
        ``"params"``) or ``.svg`` file.
    svg_element : str or int, optional
        For SVG files: the id or the index of the shape to read (default: the first).
    svg_samples : int
        For SVG shapes with curved segments: number of points, uniform in arc length
        (3 to ``MAX_SVG_SAMPLES`` = 100 000).
    max_points : int
        Larger curves are resampled to this many points (uniform in arc length) with a
        warning, so an enormous file never stalls the solver (2 to ``MAX_POINTS``).

    Returns
    -------
    Curve

    Raises
    ------
    InputError
        Unknown extension, missing, empty, corrupt or truncated file, ragged rows, text
        where numbers belong, non-finite values.
    """
    path = Path(path)
    svg_samples = check_int("svg_samples", svg_samples, 3, MAX_SVG_SAMPLES)
    max_points = check_int("max_points", max_points, 2, MAX_POINTS)
    suffix = path.suffix.lower()
    if suffix not in CURVE_SUFFIXES:
        raise InputError(
            f"{path}: unknown curve file type {suffix or '(none)'!r}; "
            f"use one of {', '.join(CURVE_SUFFIXES)}"
        )
    data = read_input_bytes(path)
    try:
        if suffix == ".svg":
            curve = _svg.curve_from_svg(data, element=svg_element, samples=svg_samples)
        elif suffix == ".npy":
            curve = _curve_from_npy(data)
        elif suffix == ".json":
            curve = curve_from_dict(parse_json_bytes(data))
        else:
            pts = parse_table(data)
            curve = _curve_from_points(pts)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
    if len(curve) > max_points:
        warnings.warn(
            f"{path}: {len(curve)} points resampled to {max_points} (uniform in arc length)",
            stacklevel=2,
        )
        curve = curve.resampled(max_points)
    return curve


def save_curve(path, curve: Curve) -> Path:
    """Write ``curve`` to ``path`` (format by extension), atomically.

    ``.json`` keeps points, closedness and parameters; ``.csv``/``.txt``/``.npy`` keep the
    points (a closed curve repeats its first point at the end); ``.svg`` writes one
    ``<path>`` with y negated back (2-D curves only).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if not isinstance(curve, Curve):
        raise InputError(f"save_curve needs a Curve, got {type(curve).__name__}")
    pts = curve.nodes()[0] if curve.closed else curve.points
    if suffix in (".csv", ".txt"):
        sep = "," if suffix == ".csv" else " "
        header = sep.join(_column_names(curve.dim))
        body = "\n".join(sep.join(repr(float(v)) for v in row) for row in pts)
        atomic_write_text(path, header + "\n" + body + "\n")
    elif suffix == ".npy":
        with atomic_target(path) as tmp, open(tmp, "wb") as fh:
            np.save(fh, np.ascontiguousarray(pts, dtype=float), allow_pickle=False)
    elif suffix == ".json":
        atomic_write_text(path, json.dumps(curve_to_dict(curve), indent=1) + "\n")
    elif suffix == ".svg":
        atomic_write_text(path, _svg.curve_to_svg(curve))
    else:
        raise InputError(
            f"{path}: unknown curve file type {suffix or '(none)'!r}; "
            f"use one of {', '.join(CURVE_SUFFIXES)}"
        )
    return path


def curve_to_dict(curve: Curve) -> dict:
    """JSON-ready dict: ``points``, ``closed`` and ``params`` (so landmarks stay valid)."""
    return {
        "points": curve.points.tolist(),
        "closed": curve.closed,
        "params": curve.params.tolist(),
    }


def curve_from_dict(doc) -> Curve:
    """Inverse of :func:`curve_to_dict`; ``params`` is optional."""
    if not isinstance(doc, dict):
        raise InputError("a curve must be a JSON object with a 'points' list")
    if "points" not in doc:
        raise InputError("the curve has no 'points' list")
    closed = doc.get("closed", False)
    if not isinstance(closed, bool):
        raise InputError(f"'closed' must be true or false, got {closed!r}")
    pts = _number_rows(doc["points"], "points")
    params = doc.get("params")
    if params is not None:
        if not isinstance(params, list) or not all(_is_number(v) for v in params):
            raise InputError("'params' must be a list of numbers")
        params = as_floats(params, "params")
    return Curve(pts, closed=closed, params=params)


# -- helpers --------------------------------------------------------------------------
# Larger input files are refused before they are read whole: no curve or project needs them
# (a million-point CSV is about 40 MiB), and a link to /dev/zero must not fill the memory.
MAX_INPUT_BYTES = 64 * 2**20


def read_input_bytes(path, what: str = "file") -> bytes:
    """The bytes of a user's input file; every failure an :class:`InputError` naming it.

    At most ``MAX_INPUT_BYTES`` are read: a larger file (or an endless device) is refused.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_INPUT_BYTES + 1)
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a folder, not a {what}") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if len(data) > MAX_INPUT_BYTES:
        raise InputError(f"{path}: larger than {MAX_INPUT_BYTES // 2**20} MiB, "
                         f"too large for a {what}")
    if not data.strip():
        raise InputError(f"{path}: the file is empty")
    return data


def _column_names(d: int) -> list[str]:
    names = ["x", "y", "z"]
    return names[:d] if d <= 3 else [f"x{k}" for k in range(d)]


def _curve_from_points(pts: np.ndarray) -> Curve:
    # a repeated first point at the end is how closed curves travel in point-only formats
    closed = len(pts) > 2 and np.array_equal(pts[0], pts[-1])
    return Curve(pts, closed=closed)


def _curve_from_npy(data: bytes) -> Curve:
    import io

    _check_npy_size(data)
    try:
        arr = np.load(io.BytesIO(data), allow_pickle=False)
    except ValueError as exc:
        if "pickle" in str(exc).lower():
            raise InputError("holds pickled Python objects, which are never loaded; "
                             "save a plain numeric array") from None
        raise InputError(f"not a valid .npy array ({exc})") from None
    except Exception as exc:  # numpy raises many kinds on corrupt headers
        raise InputError(f"not a valid .npy array ({type(exc).__name__}: {exc})") from None
    if not isinstance(arr, np.ndarray):
        raise InputError("not a single .npy array")
    if arr.dtype.kind not in "iuf":
        raise InputError(f"the array must be numeric, got dtype {arr.dtype}")
    if arr.ndim != 2 or arr.shape[1] < 2:
        raise InputError(f"the array must have shape (N, d) with d >= 2, got {arr.shape}")
    pts = arr.astype(float)
    if not np.all(np.isfinite(pts)):
        bad = int(np.argwhere(~np.isfinite(pts))[0, 0])
        raise InputError(f"row {bad} is not finite (NaN or infinity)")
    return _curve_from_points(pts)


def _check_npy_size(data: bytes) -> None:
    """Refuse a header that promises more data than the file holds (before allocating)."""
    import io

    fmt = np.lib.format
    fh = io.BytesIO(data)
    try:
        version = fmt.read_magic(fh)
    except ValueError:
        if data[:1] == b"\x80":  # the pickle protocol marker
            raise InputError("holds pickled Python objects, which are never loaded; "
                             "save a plain numeric array") from None
        raise InputError("not a .npy file (bad magic bytes)") from None
    try:
        if version == (1, 0):
            shape, _, dtype = fmt.read_array_header_1_0(fh)
        else:
            shape, _, dtype = fmt.read_array_header_2_0(fh)
    except Exception as exc:  # numpy raises several kinds here
        raise InputError(f"corrupt .npy header ({exc})") from None
    if dtype.hasobject:
        raise InputError("holds pickled Python objects, which are never loaded; "
                         "save a plain numeric array")
    need = int(np.prod(shape, dtype=object)) * dtype.itemsize
    if need > len(data) - fh.tell():
        raise InputError(f"truncated: the header promises {need} bytes of data, "
                         f"the file holds {len(data) - fh.tell()}")


# Python refuses to convert integers longer than this (a guard against slow conversions);
# say so in words instead of letting its ValueError through.
_MAX_INT_DIGITS = 4300


def _parse_int(text: str) -> int:
    digits = len(text.lstrip("-"))
    if digits > _MAX_INT_DIGITS:
        raise InputError(f"holds an integer with {digits} digits (at most {_MAX_INT_DIGITS})")
    return int(text)


def parse_json_bytes(data: bytes):
    """Parse UTF-8 JSON; every problem an :class:`InputError` with line and column."""
    try:
        return json.loads(data.decode("utf-8-sig"), parse_int=_parse_int)
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text (byte {exc.start})") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"invalid JSON at line {exc.lineno}, column {exc.colno}: "
                         f"{exc.msg}") from None
    except RecursionError:
        raise InputError("JSON nested too deeply") from None


def as_floats(values, what: str) -> np.ndarray:
    """JSON numbers as a float array; an integer beyond the float range said in words."""
    try:
        return np.array(values, dtype=float)
    except OverflowError:
        raise InputError(f"'{what}' holds a number too large for a float") from None


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _number_rows(rows, what: str) -> np.ndarray:
    if not isinstance(rows, list) or not rows:
        raise InputError(f"'{what}' must be a non-empty list of [x, y, ...] rows")
    width = None
    for k, row in enumerate(rows):
        if not isinstance(row, list) or not all(_is_number(v) for v in row):
            raise InputError(f"{what}[{k}] must be a list of numbers, got {row!r:.60}")
        if width is None:
            width = len(row)
            if width < 2:
                raise InputError(f"{what}[0] has {width} coordinates; need at least 2")
        elif len(row) != width:
            raise InputError(f"{what}[{k}] has {len(row)} coordinates, {what}[0] has {width}")
    pts = as_floats(rows, what)
    if not np.all(np.isfinite(pts)):
        bad = int(np.argwhere(~np.isfinite(pts))[0, 0])
        raise InputError(f"{what}[{bad}] is not finite (NaN or infinity)")
    return pts
