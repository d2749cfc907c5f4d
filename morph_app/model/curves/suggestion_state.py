"""Suggested landmark pairs waiting for the user's word (Qt-free).

:func:`morph_app.core.suggest.suggest_landmarks` proposes pairs; the app shows them as
ghost pairs labelled with the letters they would get, and the user accepts or rejects them
one by one. Accepting is an ordinary undoable
:func:`~morph_app.model.curves.edits.add_landmark` edit; rejecting only drops the ghost.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...core.errors import InputError
from ..palette import label_for
from . import edits
from .document import Document

__all__ = ["Ghost", "Pending", "suggest_for", "DEFAULT_COUNT"]

DEFAULT_COUNT = 4


@dataclass(frozen=True)
class Ghost:
    """A suggested pair as the canvas shows it.

    Attributes
    ----------
    s0, s1 : float
        Source and target parameters (φ(s0) ≈ s1).
    confidence : float
        In [0, 1] (the core's).
    letter : str
        The label the pair gets if accepted now.
    """

    s0: float
    s1: float
    confidence: float
    letter: str


@dataclass(frozen=True)
class Pending:
    """The suggestions not yet accepted or rejected, most confident first.

    Attributes
    ----------
    items : tuple of Suggestion
        The core's suggestions still pending.
    source, target : Curve
        The curves they were made for (a changed curve makes them stale).
    """

    items: tuple = ()
    source: object = None
    target: object = None

    def __len__(self) -> int:
        return len(self.items)

    def current(self, doc: Document) -> bool:
        """Whether the suggestions still fit the document's curves."""
        return doc.source is self.source and doc.target is self.target

    def ghosts(self, doc: Document) -> list[Ghost]:
        """The pending pairs with the letters they would get (after the existing pairs)."""
        n = len(doc.landmarks)
        return [Ghost(float(s.s0), float(s.s1), float(s.confidence), label_for(n + k))
                for k, s in enumerate(self.items)]

    def accept(self, doc: Document, k: int) -> tuple[edits.Edit, Pending]:
        """The edit that adds suggestion ``k``, and what stays pending."""
        s = self._get(k)
        edit = edits.add_landmark(doc, s.s0, s.s1)
        edit = edits.Edit(edit.kind, edit.text.replace("Add", "Accept suggested", 1),
                          edit.changes, edit.merge_key)
        return edit, self.reject(k)

    def reject(self, k: int) -> Pending:
        """What stays pending without suggestion ``k``."""
        self._get(k)
        return Pending(self.items[:k] + self.items[k + 1:], self.source, self.target)

    def _get(self, k: int):
        if not 0 <= k < len(self.items):
            raise InputError(f"there is no suggestion {k + 1}: {len(self.items)} pending")
        return self.items[k]


def suggest_for(source, target, existing, options, k: int = DEFAULT_COUNT, cancel=None,
                suggest=None) -> Pending:
    """Run the core's suggestions for the document's curves (the job body's work).

    ``existing`` are the matched pairs; ``suggest`` replaces the core's function (tests).
    """
    if suggest is None:
        from ...core.suggest import suggest_landmarks as suggest
    found = suggest(source, target, k=k, existing=list(existing), options=options,
                    cancel=cancel)
    return Pending(tuple(found), source, target)
