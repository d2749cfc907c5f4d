"""Collection folders: the files of a collection and its ``landmarks.json``, read once.

The one reader of a collection on disk, for the app's Collection mode
(:func:`morph_app.model.collection.shapes.load_folder`) and the ``morph-app distances``,
``nearest`` and ``mean`` commands (:mod:`morph_app.cli.collections`). A landmarks file is a
JSON object ``{"file name": {"label": parameter, ...}, ...}``; files it does not name carry
no labels.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

from ..core.errors import InputError
from .curve_files import CURVE_SUFFIXES, parse_json_bytes, read_input_bytes

__all__ = ["LANDMARKS_FILE", "folder_files", "collection_files", "read_landmarks",
           "load_item"]

#: a file of this name in a collection folder holds the shapes' landmarks (``morph-app
#: distances``' ``--landmarks`` format: ``{"file name": {"label": parameter}}``), not a shape
LANDMARKS_FILE = "landmarks.json"


def folder_files(folder, suffixes: Iterable[str] = CURVE_SUFFIXES, *,
                 skip: Iterable[str] = ()) -> list[Path]:
    """The files of ``folder`` with one of ``suffixes`` (any case), by name.

    Hidden files (a leading dot) and the names in ``skip`` are left out.
    """
    suffixes = tuple(s.lower() for s in suffixes)
    skip = set(skip)
    return sorted(p for p in Path(folder).iterdir()
                  if p.is_file() and not p.name.startswith(".")
                  and p.suffix.lower() in suffixes and p.name not in skip)


def collection_files(inputs: Iterable, suffixes: Iterable[str] = CURVE_SUFFIXES
                     ) -> list[Path]:
    """Files of a collection: listed files as given, folders' files by name.

    Raises
    ------
    InputError
        A folder with none of ``suffixes``, or an input that does not exist.
    """
    suffixes = tuple(suffixes)
    files: list[Path] = []
    for item in inputs:
        path = Path(item)
        if path.is_dir():
            found = folder_files(path, suffixes)
            if not found:
                raise InputError(f"{path}: no curve files ({', '.join(suffixes)}) in this "
                                 "folder")
            files.extend(found)
        elif path.exists():
            files.append(path)
        else:
            raise InputError(f"{path}: no such file or folder")
    return files


def read_landmarks(path, files: Sequence[Path], names: Sequence[str] | None = None, *,
                   member: str = "one of the inputs") -> list[dict]:
    """Each file's labels from a landmarks file, ``{}`` for a file it does not name.

    Parameters
    ----------
    path : path-like
        The landmarks file, ``{"file name": {"label": parameter}}``.
    files : sequence of Path
        The collection's files; a key may be a file's name, its path as given, or its entry
        in ``names``.
    names : sequence of str, optional
        What the collection calls each file (default: the file names).
    member : str
        What a key must be, in the error for one that is none of the files.

    Returns
    -------
    list of dict
        One ``{label: parameter}`` per file, as the file gives it (the collection checks
        the values).

    Raises
    ------
    InputError
        A file that does not read, is not a JSON object of objects, or names no file.
    """
    doc = parse_json_bytes(read_input_bytes(path, "landmarks file"))
    if not isinstance(doc, dict):
        raise InputError(f'{path}: expected a JSON object {{"file name": {{"label": '
                         "parameter}}")
    names = [f.name for f in files] if names is None else list(names)
    lookup: dict[str, int] = {}
    for k, (name, f) in enumerate(zip(names, files, strict=True)):
        for key in (name, f.name, str(f)):
            lookup.setdefault(key, k)
    out: list[dict] = [{} for _ in files]
    for key, labels in doc.items():
        if key not in lookup:
            raise InputError(f"{path}: landmarks for {key!r}, which is not {member}")
        if not isinstance(labels, dict):
            raise InputError(f'{path}: landmarks of {key!r} must be an object '
                             '{"label": parameter}')
        out[lookup[key]] = labels
    return out


def load_item(path, closed: bool = False):
    """One curve file as a collection member: a :class:`~morph_app.Curve`, or the list of
    parts of a multi-part SVG (one item of several parts, issue 31).

    ``closed=True`` closes an open curve (``--closed`` of the collection commands).
    """
    from ..core.curve import Curve
    from .curve_files import load_curve
    from .shape_files import load_shape

    path = Path(path)
    if path.suffix.lower() == ".svg":
        shape = load_shape(path)
        if len(shape) > 1:
            return list(shape.parts)
    curve = load_curve(path)
    if closed and not curve.closed:
        curve = Curve(curve.points, closed=True)
    return curve
