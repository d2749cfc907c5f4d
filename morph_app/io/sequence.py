"""Frame-sequence folders: refuse to mix with earlier frames, write ``frames.json``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..core.errors import InputError
from .atomic import atomic_write_text

__all__ = ["prepare_folder", "existing_frames", "frame_name", "write_frames_json",
           "check_times", "check_fps", "INDEX_NAME"]

INDEX_NAME = "frames.json"


def prepare_folder(folder, suffix: str, *, overwrite: bool) -> Path:
    """Make ``folder`` ready for ``frame_NNNN{suffix}`` files.

    A missing folder is created (its parent must exist). A folder that already holds
    ``frame_*{suffix}`` files is refused unless ``overwrite``, in which case the old
    frames and index are removed first, so no stale frame survives a shorter export.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{folder}: exists and is not a folder")
    if not folder.exists():
        if not folder.parent.is_dir():
            raise InputError(f"{folder}: the folder {folder.parent} does not exist")
        folder.mkdir()
        return folder
    old = sorted(folder.glob(f"frame_*{suffix}"))
    if old and not overwrite:
        raise InputError(f"{folder}: holds {len(old)} earlier frame file(s) "
                         "(allow overwriting, e.g. --overwrite, to replace them)")
    if overwrite:
        for f in old:
            f.unlink()
        (folder / INDEX_NAME).unlink(missing_ok=True)
    return folder


def existing_frames(folder, suffix: str) -> int:
    """How many ``frame_*{suffix}`` files ``folder`` holds (0 when it does not exist)."""
    folder = Path(folder)
    return len(list(folder.glob(f"frame_*{suffix}"))) if folder.is_dir() else 0


def frame_name(k: int, suffix: str) -> str:
    return f"frame_{k:04d}{suffix}"


def check_fps(fps) -> float:
    try:
        fps = float(fps)
    except (TypeError, ValueError):
        raise InputError(f"fps must be a number, got {fps!r}") from None
    if not np.isfinite(fps) or fps <= 0:
        raise InputError(f"fps must be positive, got {fps}")
    return fps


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
