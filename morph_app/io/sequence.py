"""Frame-sequence folders: refuse to mix with earlier frames, write ``frames.json``.

An export into a folder writes beside the old frames and swaps at the end
(:func:`write_frame_folder`): a failed export never leaves a partial one, nor removes the
earlier frames.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..core.errors import InputError
from .atomic import atomic_write_text, check_name_length, check_not_input, os_errors

__all__ = ["prepare_folder", "write_frame_folder", "replaced_by_export", "check_output_folder",
           "existing_frames", "frame_name",
           "write_frames_json", "check_times", "check_fps", "INDEX_NAME", "MAX_FPS",
           "MAX_FRAMES", "MAX_FRAME_PIXELS", "check_n_frames"]

INDEX_NAME = "frames.json"
# Documented limits of an export (docs/design.md): they bound its time and memory, and are
# checked before any solve. Images are held in memory as RGBA until written, so the frame
# count times the pixels per frame is bounded too (2**28 pixels: 1 GiB).
MAX_FPS = 1000.0
MAX_FRAMES = 2000  # the export dialog offers the same range
MAX_FRAME_PIXELS = 2**28


def check_output_folder(folder, suffix: str, *, overwrite: bool, inputs=()) -> Path:
    """Validate a frame folder before anything is computed or written.

    Parameters
    ----------
    folder : str or Path
        The folder for ``frame_NNNN{suffix}`` files and ``frames.json``; created when
        missing (its parent must exist and be writable).
    suffix : str
        The frames' suffix, e.g. ``".png"``.
    overwrite : bool
        Whether earlier frames in the folder may be replaced.
    inputs : iterable of paths
        The command's input files: none of them may be a file the export would replace
        or remove (a frame file or ``frames.json`` in the folder), whatever ``overwrite``.

    Raises
    ------
    InputError
        Not a folder, missing or read-only parent, earlier frames without ``overwrite``,
        or an input among the files to be replaced.
    """
    folder = Path(folder)
    check_not_input(folder, inputs)
    check_name_length(folder)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{folder}: exists and is not a folder")
    if not folder.exists():
        if not folder.parent.is_dir():
            raise InputError(f"{folder}: the folder {folder.parent} does not exist")
        if not os.access(folder.parent, os.W_OK | os.X_OK):
            raise InputError(f"{folder}: the folder {folder.parent} is not writable")
        return folder
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{folder}: the folder is not writable")
    for inp in inputs:
        if inp is not None and replaced_by_export(Path(inp), folder, suffix):
            raise InputError(f"{folder}: the export would replace the input {inp}; "
                             "choose another folder")
    old = _old_frames(folder, suffix)
    if old and not overwrite:
        raise InputError(f"{folder}: holds {len(old)} earlier frame file(s) "
                         "(allow overwriting, e.g. --overwrite, to replace them)")
    return folder


def prepare_folder(folder, suffix: str, *, overwrite: bool, inputs=()) -> Path:
    """Make ``folder`` ready for ``frame_NNNN{suffix}`` files.

    Checks it with :func:`check_output_folder`. A missing folder is created (its parent
    must exist). A folder that already holds ``frame_*{suffix}`` files is refused unless
    ``overwrite``, in which case the old frames and index are removed first, so no stale
    frame survives a shorter export.
    """
    folder = check_output_folder(folder, suffix, overwrite=overwrite, inputs=inputs)
    with os_errors(folder, "create or clear the folder"):
        if not folder.exists():
            folder.mkdir()
            return folder
        if overwrite:
            for f in _old_frames(folder, suffix):
                f.unlink()
            (folder / INDEX_NAME).unlink(missing_ok=True)
    return folder


def write_frame_folder(folder, suffix: str, count: int,
                       write_frame: Callable[[int, Path], None], *, times: np.ndarray,
                       fps: float, size: tuple[int, int], overwrite: bool,
                       inputs=()) -> list[Path]:
    """Write ``count`` frames and ``frames.json`` into ``folder``; old frames stay whole.

    The new frames are written into a staging folder inside ``folder`` (``.frames-*``,
    created with ``mkdtemp``: private, a fresh name no one could have planted); only when
    every one of them and the index are complete are they moved into place (each
    ``os.replace`` atomic), and only then are earlier frames beyond the new count removed.
    A failure while writing (a full disk) removes the staging folder and leaves the earlier
    export exactly as it was.

    Parameters
    ----------
    folder : str or Path
        Checked with :func:`check_output_folder` (created when missing).
    suffix : str
        The frames' suffix, e.g. ``".png"``.
    count : int
    write_frame : callable
        ``write_frame(k, path)`` writes frame ``k`` to ``path``.
    times, fps, size
        For :func:`write_frames_json`.
    overwrite : bool
    inputs : iterable of paths

    Returns
    -------
    list of Path
        The frame paths in ``folder``, then the ``frames.json`` path.
    """
    import shutil
    import tempfile

    folder = check_output_folder(folder, suffix, overwrite=overwrite, inputs=inputs)
    created = not folder.exists()
    with os_errors(folder, "create the folder"):
        if created:
            folder.mkdir()
        stage = Path(tempfile.mkdtemp(dir=folder, prefix=".frames-"))
    try:
        staged = []
        for k in range(count):
            path = stage / frame_name(k, suffix)
            with os_errors(folder / path.name):
                write_frame(k, path)
            staged.append(path)
        write_frames_json(stage, staged, times=times, fps=fps, size=size)
        with os_errors(folder, "move the new frames into"):
            new = {p.name for p in staged}
            stale = [f for f in _old_frames(folder, suffix) if f.name not in new]
            for path in staged:
                os.replace(path, folder / path.name)
            os.replace(stage / INDEX_NAME, folder / INDEX_NAME)
            for f in stale:  # only now: the new export is complete and in place
                f.unlink(missing_ok=True)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        if created:
            try:
                folder.rmdir()
            except OSError:
                pass
        raise
    shutil.rmtree(stage, ignore_errors=True)
    return [folder / p.name for p in staged] + [folder / INDEX_NAME]


def replaced_by_export(inp: Path, folder: Path, suffix: str) -> bool:
    """Whether ``inp`` is a file that a frame export into ``folder`` writes or removes."""
    real = Path(os.path.realpath(inp))
    name = real.name
    if not (name == INDEX_NAME or (name.startswith("frame_") and name.endswith(suffix))):
        return False
    try:
        return os.path.samefile(real.parent, folder)
    except OSError:
        return False


def _old_frames(folder: Path, suffix: str) -> list[Path]:
    return sorted(folder.glob(f"frame_*{suffix}"))


def existing_frames(folder, suffix: str) -> int:
    """How many ``frame_*{suffix}`` files ``folder`` holds (0 when it does not exist)."""
    folder = Path(folder)
    return len(list(folder.glob(f"frame_*{suffix}"))) if folder.is_dir() else 0


def frame_name(k: int, suffix: str) -> str:
    return f"frame_{k:04d}{suffix}"


def check_fps(fps) -> float:
    """A frame rate in (0, ``MAX_FPS``] frames per second."""
    try:
        fps = float(fps)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"fps must be a number, got {fps!r}") from None
    if not np.isfinite(fps) or fps <= 0 or fps > MAX_FPS:
        raise InputError(f"fps must be positive and at most {MAX_FPS:g}, got {fps:g}")
    return fps


def check_n_frames(n_frames, *, image_size: tuple[int, int] | None = None) -> int:
    """A frame count in [2, ``MAX_FRAMES``]; with ``image_size`` also within the pixel budget.

    Parameters
    ----------
    n_frames : int
    image_size : (width, height), optional
        For image exports: ``n_frames * width * height`` may not exceed
        ``MAX_FRAME_PIXELS`` (the frames are held in memory until written).
    """
    if isinstance(n_frames, bool) or not isinstance(n_frames, int | np.integer):
        raise InputError(f"the number of frames must be a whole number, got {n_frames!r}")
    n_frames = int(n_frames)
    if not 2 <= n_frames <= MAX_FRAMES:
        raise InputError(f"the number of frames must be between 2 and {MAX_FRAMES}, "
                         f"got {n_frames}")
    if image_size is not None:
        w, h = image_size
        if n_frames * w * h > MAX_FRAME_PIXELS:
            most = max(MAX_FRAME_PIXELS // (w * h), 1)
            raise InputError(f"{n_frames} frames of {w}x{h} pixels are too many to hold; "
                             f"at most {most} frames at that size")
    return n_frames


def check_times(times, k: int) -> np.ndarray:
    """``(K,)`` path times of the frames; ``None`` gives ``linspace(0, 1, K)``."""
    if times is None:
        return np.linspace(0.0, 1.0, k) if k > 1 else np.zeros(1)
    t = np.asarray(times, dtype=float).reshape(-1)
    if t.shape != (k,) or not np.all(np.isfinite(t)):
        raise InputError(f"times must give one finite value per frame ({k}), got {t.size}")
    return t


def write_frames_json(folder: Path, files: list[Path], *, times: np.ndarray, fps: float,
                      size: tuple[int, int]) -> Path:
    """``frames.json``: file, path time ``t`` and clock time of each frame, fps, size."""
    doc = {
        "fps": fps,
        "size": [int(size[0]), int(size[1])],
        "count": len(files),
        "frames": [{"file": f.name, "t": float(t), "time_s": k / fps}
                   for k, (f, t) in enumerate(zip(files, times, strict=True))],
    }
    return atomic_write_text(folder / INDEX_NAME, json.dumps(doc, indent=1) + "\n")
