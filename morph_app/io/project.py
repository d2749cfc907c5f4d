"""Project files (``.morph.json``): both curves, landmarks, solver settings, a version.

Layout of format 1::

    {"format": "morph_app project", "version": 1, "name": "...",
     "source": {"points": [[x, y], ...], "closed": false, "params": [...]} | null,
     "target": {...} | null,
     "landmarks": [[s0, s1], ...],
     "settings": {"method": "dp", "lam": 0.5, ...}}

Format 0 (the layout before versions were written; still read and migrated): no
``"version"`` key, curves under ``"curve_a"``/``"curve_b"``, landmarks as
``{"source": s0, "target": s1}`` objects and settings under ``"solver"``.
"""

from __future__ import annotations

import json
import math
import os
import re
import stat
import sys
from dataclasses import dataclass, field
from pathlib import Path

from ..core.curve import Curve
from ..core.errors import InputError
from ..core.options import MAX_LANDMARKS, SolveOptions
from .atomic import atomic_write_text, private_write_bytes
from .curve_files import (
    as_floats,
    curve_from_dict,
    curve_to_dict,
    parse_json_bytes,
    read_input_bytes,
)

__all__ = ["FORMAT_VERSION", "Project", "load_project", "save_project", "save_autosave",
           "recovery_path",
           "recovery_available", "PROJECT_SUFFIX"]

FORMAT_VERSION = 1
PROJECT_SUFFIX = ".morph.json"
_FORMAT_TAG = "morph_app project"


@dataclass
class Project:
    """Everything a user's work consists of, independent of the app.

    Attributes
    ----------
    source, target : Curve or None
        The two curves, with their reference parameters (so landmarks stay valid).
    landmarks : list of (s0, s1)
        Landmark pairs in the curves' reference parameters, each in [0, 1].
    settings : dict
        Solver settings as JSON scalars: method, lam, landmark_mode, n_samples,
        neighborhood, rotation, allow_reversal, max_iter, tol, ... — every name of
        :class:`~morph_app.core.options.SolveOptions`, validated by it (same bounds and
        messages as ``match``); other names are kept as given.
    name : str
        A display name.
    description : str
        A line about the project (the bundled examples carry one).
    """

    source: Curve | None = None
    target: Curve | None = None
    landmarks: list[tuple[float, float]] = field(default_factory=list)
    settings: dict = field(default_factory=dict)
    name: str = ""
    description: str = ""


def save_project(path, project: Project) -> Path:
    """Write ``project`` to ``path`` atomically (an interrupted save keeps the old file)."""
    if not isinstance(project, Project):
        raise InputError(f"save_project needs a Project, got {type(project).__name__}")
    return atomic_write_text(Path(path), _project_text(project))


def _project_text(project: Project) -> str:
    doc = {
        "format": _FORMAT_TAG,
        "version": FORMAT_VERSION,
        "name": str(project.name),
        "description": str(project.description),
        "source": None if project.source is None else curve_to_dict(project.source),
        "target": None if project.target is None else curve_to_dict(project.target),
        "landmarks": [list(p) for p in _landmarks(project.landmarks)],
        "settings": _settings(project.settings),
    }
    return json.dumps(doc, indent=1, allow_nan=False) + "\n"


def save_autosave(path, project: Project) -> Path:
    """Write ``project`` as an autosave: atomic, owner-only (0600), following no link.

    An autosave sits beside its project, in a folder others may write: a symbolic link
    planted under the autosave's name is replaced by the autosave, never followed
    (:func:`morph_app.io.atomic.private_write_bytes`).
    """
    if not isinstance(project, Project):
        raise InputError(f"save_autosave needs a Project, got {type(project).__name__}")
    return private_write_bytes(Path(path), _project_text(project).encode("utf-8"))


def load_project(path) -> Project:
    """Read a project file, migrating older formats; refuses newer ones.

    Raises
    ------
    InputError
        Missing or corrupt file, a format newer than this morph_app reads, bad curves,
        landmarks or settings; the message names the file.
    """
    path = Path(path)
    data = read_input_bytes(path, "project file")
    try:
        doc = parse_json_bytes(data)
        if not isinstance(doc, dict):
            raise InputError("not a morph_app project (expected a JSON object)")
        doc = _migrate(doc)
        return _from_doc(doc)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def recovery_path(project_path=None) -> Path:
    """Where the app autosaves ``project_path`` (``None``: an untitled project).

    A saved project's recovery file sits beside it as ``.NAME.autosave``; an untitled one
    goes to the per-user state folder (``$MORPH_APP_RECOVERY_DIR`` overrides it), which is
    created when missing.
    """
    if project_path is not None:
        p = Path(project_path)
        return p.with_name(f".{p.name}.autosave")
    folder = _state_dir()
    folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    return folder / f"untitled{PROJECT_SUFFIX}.autosave"


def recovery_available(project_path=None) -> Path | None:
    """The recovery file if one exists that is newer than the project, else ``None``."""
    rec = recovery_path(project_path)
    if not _own_regular_file(rec):
        return None
    if project_path is not None and Path(project_path).is_file():
        if rec.stat().st_mtime <= Path(project_path).stat().st_mtime:
            return None
    return rec


def _own_regular_file(path: Path) -> bool:
    # an autosave is ours: a link or another user's file planted under its name is not
    try:
        st = os.lstat(path)
    except OSError:
        return False
    if not stat.S_ISREG(st.st_mode):
        return False
    return not hasattr(os, "getuid") or st.st_uid == os.getuid()


# -- validation and migration -----------------------------------------------------------
def _state_dir() -> Path:
    if os.environ.get("MORPH_APP_RECOVERY_DIR"):
        return Path(os.environ["MORPH_APP_RECOVERY_DIR"])
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA", Path.home() / "AppData" / "Local"))
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Application Support"
    else:
        base = Path(os.environ.get("XDG_STATE_HOME", Path.home() / ".local" / "state"))
    return base / "morph_app"


def _migrate_0_to_1(doc: dict) -> dict:
    landmarks = []
    old = doc.get("landmarks", [])
    if not isinstance(old, list):
        raise InputError("format-0 'landmarks' must be a list of {'source', 'target'} objects")
    for k, lm in enumerate(old):
        if not isinstance(lm, dict) or "source" not in lm or "target" not in lm:
            raise InputError(f"format-0 landmark {k} must be an object with "
                             "'source' and 'target'")
        landmarks.append([lm["source"], lm["target"]])
    return {
        "format": _FORMAT_TAG,
        "version": 1,
        "name": doc.get("name", ""),
        "description": doc.get("description", ""),
        "source": doc.get("curve_a"),
        "target": doc.get("curve_b"),
        "landmarks": landmarks,
        "settings": doc.get("solver", {}),
    }


_MIGRATIONS = {0: _migrate_0_to_1}


def _migrate(doc: dict) -> dict:
    # no version: format 0, unless the file already has the current layout's curves
    version = doc.get("version", 1 if ("source" in doc or "target" in doc) else 0)
    if isinstance(version, bool) or not isinstance(version, int) or version < 0:
        raise InputError(f"'version' must be a non-negative integer, got {version!r}")
    if version > FORMAT_VERSION:
        raise InputError(f"made by a newer morph_app (format {version}, this one reads up "
                         f"to {FORMAT_VERSION}); please update morph_app")
    while version < FORMAT_VERSION:
        doc = _MIGRATIONS[version](doc)
        version = doc["version"]
    if doc.get("format", _FORMAT_TAG) != _FORMAT_TAG:
        raise InputError(f"not a morph_app project (format tag {doc.get('format')!r})")
    return doc


def _from_doc(doc: dict) -> Project:
    curves = {}
    for key in ("source", "target"):
        value = doc.get(key)
        try:
            curves[key] = None if value is None else curve_from_dict(value)
        except InputError as exc:
            raise InputError(f"{key} curve: {exc}") from None
    name, description = doc.get("name", ""), doc.get("description", "")
    for key, value in (("name", name), ("description", description)):
        if not isinstance(value, str):
            raise InputError(f"'{key}' must be text, got {value!r:.40}")
    landmarks = doc.get("landmarks", [])
    if not isinstance(landmarks, list):
        raise InputError("'landmarks' must be a list of [s0, s1] pairs")
    settings = doc.get("settings", {})
    return Project(source=curves["source"], target=curves["target"],
                   landmarks=_landmarks(landmarks), settings=_settings(settings), name=name,
                   description=description)


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _landmarks(items) -> list[tuple[float, float]]:
    if len(items) > MAX_LANDMARKS:
        raise InputError(f"at most {MAX_LANDMARKS} landmark pairs, got {len(items)}")
    out = []
    for k, pair in enumerate(items):
        if not isinstance(pair, list | tuple) or len(pair) != 2 \
                or not all(_is_number(v) for v in pair):
            raise InputError(f"landmark {k} must be a pair of numbers [s0, s1], "
                             f"got {pair!r:.60}")
        s0, s1 = (float(v) for v in as_floats(pair, f"landmark {k}"))
        if not (0.0 <= s0 <= 1.0 and 0.0 <= s1 <= 1.0):
            raise InputError(f"landmark {k} ({s0:g}, {s1:g}) must lie in [0, 1]")
        out.append((s0, s1))
    return out


# the app's list of unmatched pairs (model/document.py reads it): ASCII digits and commas
PREDICTED_SETTING = "predicted_landmarks"
_INDEX_LIST = re.compile(r"\s*(\d+\s*(,\s*\d+\s*)*)?", re.ASCII)


def _settings(settings) -> dict:
    """Solver settings checked by :class:`SolveOptions`, in its canonical types.

    Only the keys given are kept (a missing one means "the default"); keys SolveOptions
    does not know (the app's own) are kept as given when they are JSON scalars.
    """
    if not isinstance(settings, dict):
        raise InputError("'settings' must be an object of name: value pairs")
    for key, value in settings.items():
        if not isinstance(key, str):
            raise InputError(f"setting name {key!r} must be text")
        if not (value is None or isinstance(value, str | bool | int | float)):
            raise InputError(f"setting {key!r} must be a number, text, true/false or null")
        if isinstance(value, float) and not math.isfinite(value):
            raise InputError(f"setting {key!r} must be finite, got {value}")
    predicted = settings.get(PREDICTED_SETTING)
    if predicted is not None and not (isinstance(predicted, str)
                                      and _INDEX_LIST.fullmatch(predicted)):
        raise InputError(f"setting {PREDICTED_SETTING!r} must list landmark pair numbers "
                         f"such as \"0,2\", got {predicted!r:.40}")
    known = {k: v for k, v in settings.items() if k in SolveOptions.names()}
    if "rotation" in known and known["rotation"] is None:
        del known["rotation"]  # null: the default (on for closed curves)
    try:
        canonical = SolveOptions.from_mapping(known).as_dict()
    except InputError as exc:
        raise InputError(f"setting {exc}") from None
    return {k: canonical[k] if k in known else v for k, v in settings.items()}
