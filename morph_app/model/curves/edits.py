"""Edits of the document as plain values (undoable commands, Qt-free).

Every user action builds an :class:`Edit`: the new values of some document fields, a
name for the Edit menu, and an optional ``merge_key`` (all edits of one drag share it, so
the undo stack merges them into one step). :mod:`morph_app.gui.curves.commands` turns an Edit
into a ``QUndoCommand``; tests apply them straight to a :class:`Document`.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.curve import Curve
from ...core.errors import InputError
from ..palette import label_for
from ..words import settings_text
from .document import Document, LandmarkPair

__all__ = [
    "Edit",
    "new_merge_key",
    "set_curve",
    "transform_curve",
    "reverse_curve",
    "set_start",
    "set_closed",
    "add_landmark",
    "move_landmark",
    "set_landmark",
    "remove_landmark",
    "clear_landmarks",
    "force_start",
    "change_settings",
    "set_timing",
    "set_chain",
    "load_project",
]

_keys = itertools.count(1)


def new_merge_key() -> int:
    """A fresh key for the edits of one drag."""
    return next(_keys)


@dataclass(frozen=True)
class Edit:
    """New values for document fields.

    Attributes
    ----------
    kind : str
        Which command class wraps it (``"curve"``, ``"add_landmark"``, ``"move_landmark"``,
        ``"remove_landmark"``, ``"set_landmark"``, ``"settings"``, ``"project"``).
    text : str
        Shown in the Edit menu ("Undo Move landmark b").
    changes : dict
        Field name -> new value, as :meth:`Document.apply` takes them.
    merge_key : object or None
        Edits with equal non-None keys merge into one undo step.
    """

    kind: str
    text: str
    changes: dict[str, Any]
    merge_key: Any = None


def _label(i: int) -> str:
    return label_for(i)


def _need(doc: Document, role: str) -> Curve:
    c = doc.curve(role)
    if c is None:
        raise InputError(f"there is no {role} curve yet")
    return c


# -- curves --------------------------------------------------------------------------------
def set_curve(doc: Document, role: str, curve: Curve | None, text: str | None = None) -> Edit:
    """Replace a curve (drawn, loaded, resampled); landmarks keep their parameters."""
    return Edit("curve", text or f"Set the {role} curve", {role: curve})


def transform_curve(doc: Document, role: str, base: Curve, matrix=None, offset=None,
                    text: str = "Transform", merge_key=None) -> Edit:
    """``base`` moved/rotated/scaled (``points @ matrix.T + offset``); parameters kept.

    A drag passes the curve as it was at the press as ``base`` each time, so the merged
    edit is one transform of the original.
    """
    return Edit("curve", f"{text} {role}", {role: base.transformed(matrix, offset)},
                merge_key)


def rotation_about(center, angle: float, scale: float = 1.0):
    """``(matrix, offset)`` rotating by ``angle`` (radians) and scaling about ``center``."""
    c, s = np.cos(angle), np.sin(angle)
    m = scale * np.array([[c, -s], [s, c]])
    center = np.asarray(center, dtype=float)
    return m, center - m @ center


def _remap(doc: Document, role: str, fn) -> tuple[LandmarkPair, ...]:
    side = 0 if role == "source" else 1
    out = []
    for p in doc.landmarks:
        if side == 0:
            out.append(LandmarkPair(float(fn(p.s0)), p.s1))
        else:
            out.append(LandmarkPair(p.s0, None if p.s1 is None else float(fn(p.s1))))
    return tuple(out)


def reverse_curve(doc: Document, role: str) -> Edit:
    """Traverse a curve backwards; its landmarks follow (``s -> 1 - s``)."""
    c = _need(doc, role)
    if c.closed:
        def fn(s):
            return (1.0 - s) % 1.0
    else:
        def fn(s):
            return 1.0 - s
    return Edit("curve", f"Reverse {role}",
                {role: c.reversed(), "landmarks": _remap(doc, role, fn)})


def set_start(doc: Document, role: str, s: float) -> Edit:
    """Make parameter ``s`` the start of a closed curve; landmarks follow."""
    c = _need(doc, role)
    if not c.closed:
        raise InputError("only a closed curve has a start point to move; this one is open")
    s = float(s) % 1.0
    return Edit("curve", f"Set start of {role}",
                {role: c.with_start(s), "landmarks": _remap(doc, role, lambda u: (u - s) % 1.0)})


def set_closed(doc: Document, role: str, closed: bool) -> Edit:
    """Open or close a curve: the same points (closing adds the chord back to the start,
    opening removes it), so closing and opening again gives the curve back. Landmarks stay
    on the same material points: a parameter between points k and k+1 keeps its place on
    that segment."""
    c = _need(doc, role)
    closed = bool(closed)
    if closed == c.closed:
        return Edit("curve", ("Close " if closed else "Open ") + role, {role: c})
    new = Curve(c.points, closed=closed)
    old_nodes = c.nodes()[1]
    new_nodes = new.nodes()[1]
    if closed:
        # open [0, 1] becomes the first N-1 segments of the closed curve
        def fn(u):
            return float(np.interp(u, old_nodes, new_nodes[:-1]))
    else:
        # the closing segment disappears: landmarks on it go to the new end point
        def fn(u):
            return float(np.interp(min(u % 1.0, old_nodes[-2]), old_nodes[:-1], new_nodes))
    lms = _remap(doc, role, fn)
    return Edit("curve", ("Close " if closed else "Open ") + role, {role: new, "landmarks": lms})


# -- landmarks -----------------------------------------------------------------------------
def add_landmark(doc: Document, s0: float, s1: float | None = None) -> Edit:
    """A new pair; ``s1=None`` leaves it unmatched (partner at the predicted φ(s0))."""
    pair = LandmarkPair(float(s0), None if s1 is None else float(s1))
    i = len(doc.landmarks)
    return Edit("add_landmark", f"Add landmark {_label(i)}",
                {"landmarks": doc.landmarks + (pair,)})


def move_landmark(doc: Document, i: int, side: int, s: float, merge_key=None) -> Edit:
    """Move marker ``side`` (0 source, 1 target) of pair ``i`` to parameter ``s``.

    Moving the target marker of an unmatched pair matches it.
    """
    p = doc.landmarks[i]
    new = LandmarkPair(float(s), p.s1) if side == 0 else LandmarkPair(p.s0, float(s))
    lms = doc.landmarks[:i] + (new,) + doc.landmarks[i + 1:]
    return Edit("move_landmark", f"Move landmark {_label(i)}", {"landmarks": lms}, merge_key)


def set_landmark(doc: Document, i: int, s0: float, s1: float | None) -> Edit:
    """Set both parameters of pair ``i`` (the side list's editable cells)."""
    new = LandmarkPair(float(s0), None if s1 is None else float(s1))
    lms = doc.landmarks[:i] + (new,) + doc.landmarks[i + 1:]
    return Edit("set_landmark", f"Edit landmark {_label(i)}", {"landmarks": lms})


def remove_landmark(doc: Document, i: int) -> Edit:
    lms = doc.landmarks[:i] + doc.landmarks[i + 1:]
    return Edit("remove_landmark", f"Delete landmark {_label(i)}", {"landmarks": lms})


def clear_landmarks(doc: Document) -> Edit:
    return Edit("remove_landmark", "Delete all landmarks", {"landmarks": ()})


# -- settings and projects -----------------------------------------------------------------
def force_start(doc: Document, s1: float) -> Edit:
    """Make a closed match start at target parameter ``s1``: the pair at the source's start
    moves there, or one is added.

    Soft landmarks pull with λ; with λ = 0 a soft pair would do nothing, so then the
    landmarks become hard in the same step (one undo takes both back).
    """
    s1 = float(np.mod(s1, 1.0))
    at_start = [i for i, p in enumerate(doc.landmarks)
                if abs(float(np.mod(p.s0 + 0.5, 1.0)) - 0.5) < 1e-9]
    if at_start:
        i = at_start[0]
        pairs = (doc.landmarks[:i] + (LandmarkPair(doc.landmarks[i].s0, s1),)
                 + doc.landmarks[i + 1:])
    else:
        pairs = doc.landmarks + (LandmarkPair(0.0, s1),)
    changes: dict[str, Any] = {"landmarks": pairs}
    if doc.settings.landmark_mode.value == "soft" and doc.settings.lam == 0.0:
        changes["settings"] = doc.settings.replace(landmark_mode="hard")
    return Edit("set_landmark", f"Start the morph at {s1:.3f}", changes)


def change_settings(doc: Document, merge_key=None, **changes) -> Edit:
    """New solver options (validated by ``SolveOptions``: a bad value raises InputError).

    ``auto_solve`` (re-solve after every edit) is the app's preference beside the options
    and may be changed in the same edit.
    """
    names = set(changes)
    out = {}
    if "auto_solve" in changes:
        auto = changes.pop("auto_solve")
        if not isinstance(auto, bool):
            raise InputError(f"auto_solve must be True or False, got {auto!r}")
        out["auto_solve"] = auto
    if changes:
        out["settings"] = doc.settings.replace(**changes)
    # the words use the validated values ("Set landmarks to hard")
    shown = {n: out["auto_solve"] if n == "auto_solve" else getattr(out["settings"], n)
             for n in names}
    text = settings_text(shown)
    return Edit("settings", text, out, merge_key)


def set_timing(doc: Document, timing, merge_key=None) -> Edit:
    """New easing and holds (a :class:`~morph_app.animation.timing.Timing`); never re-solves.

    A drag of a custom easing curve's point passes one ``merge_key``: one undo step.
    """
    from ...animation.timing import Timing

    if not isinstance(timing, Timing):
        raise InputError(f"timing must be a Timing, got {type(timing).__name__}")
    return Edit("settings", "Change timing", {"timing": timing}, merge_key)


def set_chain(doc: Document, chain, text: str, **changes) -> Edit:
    """A new keyframe chain (:class:`~morph_app.model.curves.key_chain.KeyChain`), with any other
    field ``changes`` in the same undo step (adding a key makes the target the source)."""
    return Edit("chain", text, {"chain": chain, **changes})


def load_project(doc: Document, project, text: str = "Open project") -> Edit:
    return Edit("project", text, doc.project_changes(project))
