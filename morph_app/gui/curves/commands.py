"""Undo commands: every :class:`~morph_app.model.curves.edits.Edit` becomes a ``QUndoCommand``.

A command stores the document fields before and after; ``redo`` applies the after state,
``undo`` the before state. Edits of one drag share a ``merge_key``, and all commands share
one ``id()``, so ``QUndoStack`` calls :meth:`DocumentCommand.mergeWith` and a whole drag
(even "add a landmark, then slide it") is a single undo step.
"""

from __future__ import annotations

from PySide6.QtGui import QUndoCommand, QUndoStack

from ...model.curves.document import Document
from ...model.curves.edits import Edit

__all__ = [
    "DocumentCommand",
    "SetCurveCommand",
    "AddLandmarkCommand",
    "MoveLandmarkCommand",
    "SetLandmarkCommand",
    "RemoveLandmarkCommand",
    "SettingsCommand",
    "LoadProjectCommand",
    "command_for",
    "push_edit",
]

_MERGE_ID = 7301  # any constant: merging is decided by merge_key in mergeWith


class DocumentCommand(QUndoCommand):
    """Set some document fields; undo restores them."""

    def __init__(self, doc: Document, edit: Edit):
        super().__init__(edit.text)
        self.doc = doc
        self.merge_key = edit.merge_key
        self.after = dict(edit.changes)
        self.before = doc.snapshot(tuple(self.after))

    def redo(self) -> None:
        self.doc.apply(self.after)

    def undo(self) -> None:
        self.doc.apply(self.before)

    def id(self) -> int:  # Qt's name
        return _MERGE_ID if self.merge_key is not None else -1

    def mergeWith(self, other) -> bool:  # Qt's name
        if not isinstance(other, DocumentCommand) or other.merge_key != self.merge_key:
            return False
        for name, value in other.before.items():
            self.before.setdefault(name, value)
        self.after.update(other.after)
        return True


class SetCurveCommand(DocumentCommand):
    """Draw, load, move, rotate, scale, reverse, open/close a curve, or set its start."""


class AddLandmarkCommand(DocumentCommand):
    """Add a landmark pair."""


class MoveLandmarkCommand(DocumentCommand):
    """Slide a marker along its curve."""


class SetLandmarkCommand(DocumentCommand):
    """Type new parameters for a pair."""


class RemoveLandmarkCommand(DocumentCommand):
    """Delete a pair (or all)."""


class SettingsCommand(DocumentCommand):
    """Change solver settings."""


class LoadProjectCommand(DocumentCommand):
    """Replace curves, landmarks and settings by a project's."""


_KINDS = {
    "curve": SetCurveCommand,
    "add_landmark": AddLandmarkCommand,
    "move_landmark": MoveLandmarkCommand,
    "set_landmark": SetLandmarkCommand,
    "remove_landmark": RemoveLandmarkCommand,
    "settings": SettingsCommand,
    "project": LoadProjectCommand,
}


def command_for(doc: Document, edit: Edit) -> DocumentCommand:
    return _KINDS.get(edit.kind, DocumentCommand)(doc, edit)


def push_edit(stack: QUndoStack, doc: Document, edit: Edit) -> None:
    """Push ``edit`` (``QUndoStack.push`` runs its ``redo``, which applies it)."""
    stack.push(command_for(doc, edit))
