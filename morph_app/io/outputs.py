"""The one output rule of every command: all its outputs checked together before any work.

``--out``, ``--json``, ``--frames`` and its ``frames.json``: an existing file needs
``--overwrite``, an input is never replaced, two outputs may not name one file, and no file
output may be one that a frame folder's export writes or removes. It sits above
:mod:`.atomic` (one file) and :mod:`.sequence` (one frame folder), which it combines.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path

from ..core.errors import InputError
from .atomic import _same_file, check_output_file
from .sequence import check_output_folder, replaced_by_export

__all__ = ["check_outputs"]


def check_outputs(files: Mapping, *, overwrite: bool, inputs: Iterable = (),
                  folders: Mapping | None = None) -> None:
    """The one output rule of every command, applied to all its outputs before any work.

    Each file is checked by :func:`~morph_app.io.atomic.check_output_file` and each frame
    folder by :func:`morph_app.io.sequence.check_output_folder`; no two outputs may name the same
    file, and no output file may be one that a frame folder's export writes or removes.
    The caches of the collection commands add their own check
    (:func:`morph_app.collections.cache.check_cache_file`) with these files as
    ``outputs``.

    Parameters
    ----------
    files : mapping of str to path or None
        ``{"--out": path, "--json": path}``; None, ``""`` and ``"-"`` (stdout) are skipped.
    overwrite : bool
        Whether existing files (and earlier frames) may be replaced.
    inputs : iterable of paths
        Every file the command reads (curves, landmarks files, clips): never replaced,
        whatever ``overwrite`` says.
    folders : mapping of str to (path, suffix), optional
        ``{"--frames": (folder, ".png")}``.

    Raises
    ------
    InputError
        The first output that breaks the rule, named with its option.
    """
    inputs = [i for i in inputs if i is not None]
    named = {opt: Path(p) for opt, p in files.items() if p not in (None, "", "-")}
    seen: dict[str, Path] = {}
    for opt, path in named.items():
        for other, earlier in seen.items():
            if _same_file(path, earlier):
                raise InputError(f"{path}: {other} and {opt} name the same file; give "
                                 "each its own")
        seen[opt] = path
        check_output_file(path, overwrite=overwrite, inputs=inputs)
    for opt, (folder, suffix) in (folders or {}).items():
        if not folder:
            continue
        for other, path in named.items():
            if _same_file(path, Path(folder)) or replaced_by_export(path, Path(folder),
                                                                    suffix):
                raise InputError(f"{path}: {other} is a file that {opt} {folder} would "
                                 "write; give each its own place")
        check_output_folder(folder, suffix, overwrite=overwrite, inputs=inputs)
