"""Project files (``.morph.json``): both curves, landmarks, solver settings, a version.

Layout of format 2::

    {"format": "morph_app project", "version": 2, "name": "...",
     "source": {"points": [[x, y], ...], "closed": false, "params": [...]} | null,
     "target": {...} | null,
     "landmarks": [[s0, s1], ...],
     "settings": {"method": "dp", "lam": 0.5, ...},
     "shapes": null | {
         "source": [{"points": ..., "closed": true, "params": ..., "hole": false,
                     "element": 0}, ...],
         "target": [...],
         "pins": [[i | null, j | null], ...],
         "part_landmarks": [[[i, s0], [j, s1]], ...]},
     "chain": null | {"keys": [{"points": ..., "closed": ..., "params": ...}, ...],
                      "landmarks": [[[s0, s1], ...], ...]}}

``"shapes"`` holds two shapes of several parts (the parts view's work): every part with
its reference parameters, whether it is a hole and which drawn element it came from, the
pairings the user pinned and the landmarks that name parts. ``"chain"`` holds the keys of a
keyframe chain (the app's Keys dock) and the landmarks of each neighbouring pair (one list
per pair, key ``k`` to key ``k + 1``). Format 1 is format 2 without ``"shapes"`` and
``"chain"`` (read as ``null``).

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
from ..core.parts import check_pairing
from ..core.problem import as_curve
from .atomic import atomic_write_text, private_write_bytes
from .curve_files import (
    as_floats,
    curve_from_dict,
    curve_to_dict,
    parse_json_bytes,
    read_input_bytes,
)
from .svg import MAX_SVG_PARTS, ShapeParts

__all__ = ["FORMAT_VERSION", "Project", "ProjectShapes", "ProjectChain", "MAX_CHAIN_KEYS",
           "load_project", "save_project",
           "save_autosave", "recovery_path", "recovery_available", "PROJECT_SUFFIX"]

FORMAT_VERSION = 2
PROJECT_SUFFIX = ".morph.json"
_FORMAT_TAG = "morph_app project"


@dataclass
class ProjectShapes:
    """Two shapes of several parts and how the user wants them paired.

    Attributes
    ----------
    source, target : ShapeParts
        The parts of each shape (``.parts`` Curves with their reference parameters,
        ``.holes`` and ``.elements``), as :func:`~morph_app.io.load_shape` gives them.
    pins : list of (int or None, int or None)
        Pairings the user fixed (``(i, None)``: source part ``i`` vanishes, ``(None, j)``:
        target part ``j`` appears), as :func:`~morph_app.core.parts.match_shapes` takes them.
    part_landmarks : list of ((int, float), (int, float))
        Landmarks that name parts, ``((i, s0), (j, s1))``.
    """

    source: ShapeParts
    target: ShapeParts
    pins: list = field(default_factory=list)
    part_landmarks: list = field(default_factory=list)


#: most keys a project's chain holds (each neighbouring pair is one solve)
MAX_CHAIN_KEYS = 200


@dataclass
class ProjectChain:
    """The keys of a keyframe chain and the landmarks of each neighbouring pair.

    Attributes
    ----------
    keys : list of Curve
        All open or all closed, of one dimension.
    landmarks : list of list of (float, float)
        ``landmarks[k]``: the pairs ``(s0, s1)`` of key ``k`` to key ``k + 1``
        (``len(keys) - 1`` lists, possibly empty).
    """

    keys: list = field(default_factory=list)
    landmarks: list = field(default_factory=list)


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
    shapes : ProjectShapes or None
        Two shapes of several parts with their pins and part landmarks (the parts view's
        work); None in a project of two curves.
    chain : ProjectChain or None
        A keyframe chain (the Keys dock's); None when there is none.
    """

    source: Curve | None = None
    target: Curve | None = None
    landmarks: list[tuple[float, float]] = field(default_factory=list)
    settings: dict = field(default_factory=dict)
    name: str = ""
    description: str = ""
    shapes: ProjectShapes | None = None
    chain: ProjectChain | None = None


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
        "shapes": _shapes_to_doc(project.shapes),
        "chain": _chain_to_doc(project.chain),
    }
    # what is written must read back: the shapes and chain go through the reader's checks
    _shapes_from_doc(doc["shapes"])
    _chain_from_doc(doc["chain"])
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


def recovery_path(project_path=None, *, untitled: str = "untitled") -> Path:
    """Where the app autosaves ``project_path`` (``None``: an untitled project).

    A saved project's recovery file sits beside it as ``.NAME.autosave``; an untitled one
    goes to the per-user state folder (``$MORPH_APP_RECOVERY_DIR`` overrides it), which is
    created when missing, named ``untitled`` (the parts window's: ``"untitled-parts"``).
    """
    if project_path is not None:
        p = Path(project_path)
        return p.with_name(f".{p.name}.autosave")
    if not re.fullmatch(r"[A-Za-z0-9_-]{1,40}", untitled):
        raise InputError(f"an untitled autosave's name is letters, digits, - and _, got "
                         f"{untitled!r:.60}")
    folder = _state_dir()
    folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    return folder / f"{untitled}{PROJECT_SUFFIX}.autosave"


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


def _migrate_1_to_2(doc: dict) -> dict:
    return {**doc, "version": 2, "shapes": None, "chain": None}


_MIGRATIONS = {0: _migrate_0_to_1, 1: _migrate_1_to_2}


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
                   description=description, shapes=_shapes_from_doc(doc.get("shapes")),
                   chain=_chain_from_doc(doc.get("chain")))


# -- keyframe chains ---------------------------------------------------------------------
def _chain_to_doc(chain: ProjectChain | None):
    if chain is None:
        return None
    if not isinstance(chain, ProjectChain):
        raise InputError(f"Project.chain must be a ProjectChain or None, got "
                         f"{type(chain).__name__}")
    return {"keys": [curve_to_dict(as_curve(c, f"key {k}")) for k, c in enumerate(chain.keys)],
            "landmarks": [[[_json_number(a), _json_number(b)] for a, b in pairs]
                          for pairs in chain.landmarks]}


def _chain_from_doc(doc) -> ProjectChain | None:
    if doc is None:
        return None
    if not isinstance(doc, dict):
        raise InputError("'chain' must be an object with 'keys' and 'landmarks', or null")
    items = doc.get("keys")
    if not isinstance(items, list) or not items:
        raise InputError("'chain' needs a non-empty list of 'keys'")
    if len(items) > MAX_CHAIN_KEYS:
        raise InputError(f"the chain has {len(items)} keys (at most {MAX_CHAIN_KEYS})")
    keys = []
    for k, item in enumerate(items):
        try:
            keys.append(curve_from_dict(item))
        except InputError as exc:
            raise InputError(f"chain key {k}: {exc}") from None
    for k, c in enumerate(keys):
        if c.closed != keys[0].closed or c.dim != keys[0].dim:
            raise InputError(f"chain key {k} is not of the first key's kind (open or "
                             "closed, dimension)")
    pairs = doc.get("landmarks", [[] for _ in keys[1:]])
    if not isinstance(pairs, list) or len(pairs) != len(keys) - 1:
        raise InputError(f"the chain's 'landmarks' must hold one list per neighbouring "
                         f"pair ({len(keys) - 1}), got {pairs!r:.60}")
    landmarks = []
    for k, rows in enumerate(pairs):
        if not isinstance(rows, list):
            raise InputError(f"chain pair {k}: landmarks must be a list of [s0, s1]")
        try:
            landmarks.append(_landmarks(rows))
        except InputError as exc:
            raise InputError(f"chain pair {k}: {exc}") from None
    return ProjectChain(keys=keys, landmarks=landmarks)


# -- shapes of several parts ------------------------------------------------------------
def _shapes_to_doc(shapes: ProjectShapes | None):
    if shapes is None:
        return None
    if not isinstance(shapes, ProjectShapes):
        raise InputError(f"Project.shapes must be a ProjectShapes or None, got "
                         f"{type(shapes).__name__}")
    out: dict[str, list] = {}
    for key in ("source", "target"):
        side = getattr(shapes, key)
        if not isinstance(side, ShapeParts):
            raise InputError(f"the {key} shape must be a ShapeParts, got {type(side).__name__}")
        if not len(side.holes) == len(side.elements) == len(side.parts):
            raise InputError(f"the {key} shape has {len(side.parts)} parts but "
                             f"{len(side.holes)} hole flags and {len(side.elements)} elements")
        out[key] = [{**curve_to_dict(as_curve(c, f"{key} part {k}")), "hole": h,
                     "element": _json_index(e)}
                    for k, (c, h, e) in enumerate(zip(side.parts, side.holes, side.elements,
                                                      strict=True))]
    out["pins"] = [[_json_index(i), _json_index(j)] for i, j in shapes.pins]
    out["part_landmarks"] = [[[_json_index(i), _json_number(s0)],
                              [_json_index(j), _json_number(s1)]]
                             for (i, s0), (j, s1) in shapes.part_landmarks]
    return out


def _json_index(v):
    # numpy integers as JSON integers; anything else as given, for the reader to refuse
    if v is None or isinstance(v, bool) or not hasattr(v, "__index__"):
        return v
    return int(v)


def _json_number(v):
    return float(v) if _is_number(v) or hasattr(v, "__float__") else v


def _is_index(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _shapes_from_doc(doc) -> ProjectShapes | None:
    if doc is None:
        return None
    if not isinstance(doc, dict):
        raise InputError("'shapes' must be an object with 'source' and 'target' parts, or null")
    sides = {}
    for key in ("source", "target"):
        items = doc.get(key)
        if not isinstance(items, list) or not items:
            raise InputError(f"'shapes' needs a non-empty list of {key} parts")
        if len(items) > MAX_SVG_PARTS:
            raise InputError(f"the {key} shape has {len(items)} parts (at most "
                             f"{MAX_SVG_PARTS})")
        parts, holes, elements = [], [], []
        for k, item in enumerate(items):
            try:
                curve = curve_from_dict(item)
            except InputError as exc:
                raise InputError(f"{key} part {k}: {exc}") from None
            hole, element = item.get("hole", False), item.get("element", 0)
            if not isinstance(hole, bool):
                raise InputError(f"{key} part {k}: 'hole' must be true or false, "
                                 f"got {hole!r:.40}")
            if not _is_index(element) or element < 0:
                raise InputError(f"{key} part {k}: 'element' must be a whole number >= 0, "
                                 f"got {element!r:.40}")
            parts.append(curve)
            holes.append(hole)
            elements.append(element)
        sides[key] = ShapeParts(parts=parts, holes=holes, elements=elements)
    dims = {c.dim for side in sides.values() for c in side.parts}
    if len(dims) > 1:
        raise InputError(f"the shapes' parts mix dimensions {sorted(dims)}")
    pins = doc.get("pins", [])
    if not isinstance(pins, list):
        raise InputError("'pins' must be a list of [i, j] pairs (null: vanish / appear)")
    pin_pairs = []
    for k, entry in enumerate(pins):
        if not (isinstance(entry, list) and len(entry) == 2
                and all(v is None or _is_index(v) for v in entry)):
            raise InputError(f"pin {k} must be [i, j] with whole part numbers or null, "
                             f"got {entry!r:.60}")
        pin_pairs.append((entry[0], entry[1]))
    rows = doc.get("part_landmarks", [])
    if not isinstance(rows, list):
        raise InputError("'part_landmarks' must be a list of [[i, s0], [j, s1]] rows")
    if len(rows) > MAX_LANDMARKS:
        raise InputError(f"at most {MAX_LANDMARKS} part landmarks, got {len(rows)}")
    landmarks = []
    for k, row in enumerate(rows):
        ok = (isinstance(row, list) and len(row) == 2
              and all(isinstance(e, list) and len(e) == 2 and _is_index(e[0])
                      and _is_number(e[1]) for e in row))
        if not ok:
            raise InputError(f"part landmark {k} must be [[i, s0], [j, s1]] (part numbers "
                             f"and parameters), got {row!r:.60}")
        (i, s0), (j, s1) = row
        s0, s1 = (float(v) for v in as_floats([s0, s1], f"part landmark {k}"))
        if not (0.0 <= s0 <= 1.0 and 0.0 <= s1 <= 1.0):
            raise InputError(f"part landmark {k} ({s0:g}, {s1:g}) must lie in [0, 1]")
        landmarks.append(((i, s0), (j, s1)))
    check_pairing(pin_pairs, landmarks, len(sides["source"]), len(sides["target"]))
    return ProjectShapes(source=sides["source"], target=sides["target"], pins=pin_pairs,
                         part_landmarks=landmarks)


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


# the app's list of unmatched pairs (model/curves/document.py reads it): ASCII digits and commas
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
