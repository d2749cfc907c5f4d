"""What each row of the landmark list shows, Qt-free.

:class:`LandmarkRows` is a snapshot of the document's pairs as the list shows them, held as
arrays (parameters, matched, crossing, the audit row of each pair): the list's Qt model
answers every cell from it on demand (:meth:`LandmarkRows.text`,
:meth:`LandmarkRows.tooltip`, :meth:`LandmarkRows.colour`, :meth:`LandmarkRows.cost_bar`),
so an edit of one pair among a thousand builds nothing per row; it compares the new
snapshot with the shown one (:meth:`LandmarkRows.changed_from`) to tell the views which
rows to draw again. A deleted or restored pair moves the later rows
(:meth:`LandmarkRows.without`, :meth:`LandmarkRows.with_new_row`), whose names change with
their index.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import palette
from .audit_state import AuditRow

__all__ = ["COLUMNS", "PAIR", "S0", "S1", "STATE", "COST", "EDITABLE", "CROSSING_RGB",
           "PREDICTED_RGB", "STALE_RGB", "STALE_WORDS", "LandmarkRows", "cost_text",
           "state_words", "removed_at"]

COLUMNS = ("pair", "source s0", "target s1", "state", "cost")
PAIR, S0, S1, STATE, COST = range(len(COLUMNS))
EDITABLE = (S0, S1)  # the columns a number can be typed in
CROSSING_RGB = (200, 0, 0)  # the text of a crossing pair's cells
PREDICTED_RGB = (130, 130, 130)  # an unmatched pair's predicted partner
STALE_RGB = (150, 150, 150)  # the audit of a superseded solve

STALE_WORDS = ("the audit of the previous solve (greyed): the audit of the current one is "
               "on its way")
_NO_AUDIT_TIP = ("The cost bar appears after the audit of the current solve (a background "
                 "job after each solve)")
_PREDICTED_TIP = ("Predicted by the current match; drag the marker or type a value to "
                  "match it")


def cost_text(row: AuditRow | None) -> str:
    """The cost cell's text ("" before the audit; "0" for a pair that costs nothing)."""
    if row is None:
        return ""
    return "0" if row.cost == 0.0 else f"{row.cost:.3g}"


def state_words(row: AuditRow | None) -> str | None:
    """What the state column says about an audited pair, or None (nothing to add)."""
    if row is None:
        return None
    if row.flagged:
        return "costs far more!"
    if row.contradictory:
        return "contradictory?"
    return None


@dataclass(frozen=True)
class LandmarkRows:
    """What the rows show: ``params`` (n, 2) (the predicted partner of an unmatched pair),
    ``matched`` and ``crossing`` (n,), ``audited`` (each row's
    :class:`~morph_app.model.curves.audit_state.AuditRow` or None) with their ``ids`` (0
    for None), ``stale`` (the audit greyed), ``message`` (the crossing rows' tooltip) and
    ``energy`` (the audited solve's, for the cost tooltips)."""

    params: np.ndarray
    matched: np.ndarray
    crossing: np.ndarray
    audited: list
    ids: np.ndarray
    stale: bool
    message: str | None
    energy: float = 0.0

    def __len__(self) -> int:
        return len(self.matched)

    @classmethod
    def empty(cls) -> LandmarkRows:
        """No rows."""
        return cls(np.zeros((0, 2)), np.zeros(0, bool), np.zeros(0, bool), [],
                   np.zeros(0, dtype=np.int64), False, None)

    @classmethod
    def of(cls, doc, found, audit, stale: bool) -> LandmarkRows:
        """The rows of a :class:`~morph_app.model.curves.document.Document`.

        Parameters
        ----------
        doc : Document
        found : Crossings
            ``doc.crossings()`` (the pairs flagged as crossing, and why).
        audit : AuditView or None
            The audit shown in the cost column; one of other pairs than the document's
            matched ones is not shown (its rows name pairs by their former indices).
        stale : bool
            The audit is that of a superseded solve (greyed).
        """
        params, matched = doc.pair_param_array()
        n = len(params)
        if audit is not None and audit.pairs != tuple((p.s0, p.s1) for p in doc.landmarks
                                                      if p.matched):
            # the audit of other pairs: the audit controller drops it in the same event
            # (an edit's first refresh shows what its second shows)
            audit = None
        crossing = np.zeros(n, dtype=bool)
        crossing[[i for i in found.indices if i < n]] = True
        if audit is None:
            audited: list = [None] * n
            ids = np.zeros(n, dtype=np.int64)
        else:
            audited = [audit.row(i) for i in range(n)]
            ids = np.fromiter((0 if a is None else id(a) for a in audited), np.int64, n)
        return cls(params, matched, crossing, audited, ids, bool(stale),
                   found.message if crossing.any() else None,
                   float(audit.energy) if audit is not None else 0.0)

    def without(self, i: int) -> LandmarkRows:
        """The rows but row ``i`` (a deleted pair)."""
        return LandmarkRows(np.delete(self.params, i, axis=0), np.delete(self.matched, i),
                            np.delete(self.crossing, i),
                            self.audited[:i] + self.audited[i + 1:], np.delete(self.ids, i),
                            self.stale, self.message, self.energy)

    def with_new_row(self, i: int) -> LandmarkRows:
        """The rows with an empty row ``i`` before the others from ``i`` on (a pair put
        back): it differs from every row state, so :meth:`changed_from` names it."""
        return LandmarkRows(np.insert(self.params, i, np.nan, axis=0),
                            np.insert(self.matched, i, False),
                            np.insert(self.crossing, i, False),
                            self.audited[:i] + [None] + self.audited[i:],
                            np.insert(self.ids, i, -1), self.stale, self.message,
                            self.energy)

    def changed_from(self, old: LandmarkRows) -> np.ndarray:
        """Indices of the rows that show something else than in ``old`` (rows past the
        end of ``old`` are new: all of them)."""
        n, k = len(self.matched), min(len(self.matched), len(old.matched))
        diff = np.ones(n, dtype=bool)
        a, b = self.params[:k], old.params[:k]
        diff[:k] = (np.any(a != b, axis=1) | (self.matched[:k] != old.matched[:k])
                    | (self.crossing[:k] != old.crossing[:k]) | (self.ids[:k] != old.ids[:k]))
        if self.stale != old.stale:
            diff[:k] |= self.ids[:k] != 0  # the audited rows turn grey or back
        if self.message != old.message:
            diff[:k] |= self.crossing[:k]  # their tooltip
        if self.energy != old.energy:
            diff[:k] |= self.ids[:k] != 0  # their cost tooltip
        return np.flatnonzero(diff)

    # -- the cells ----------------------------------------------------------------------
    def text(self, i: int, col: int) -> str:
        """The text of row ``i``'s cell in column ``col``."""
        if col == PAIR:
            return palette.label_for(i)
        if col == S0 or col == S1:
            return f"{self.params[i, col - S0]:.4f}"
        audited = self.audited[i]
        if col == COST:
            return cost_text(audited)
        if self.crossing[i]:
            return "crossing!"
        return state_words(audited) or ("matched" if self.matched[i]
                                        else "unmatched (predicted)")

    def _stale_at(self, i: int, col: int) -> bool:
        return self.stale and (col == STATE or col == COST) and self.audited[i] is not None

    def colour(self, i: int, col: int) -> tuple[int, int, int] | None:
        """The RGB of the cell's text, None for the default."""
        if self._stale_at(i, col):
            return STALE_RGB
        if self.crossing[i]:
            return CROSSING_RGB
        if col == S1 and not self.matched[i]:
            return PREDICTED_RGB
        return None

    def tooltip(self, i: int, col: int) -> str:
        """The cell's tooltip ("" for none)."""
        if col == COST:
            row = self.audited[i]
            if row is None:
                return _NO_AUDIT_TIP
            tip = row.tooltip(self.energy)
            return (STALE_WORDS + "\n\n" + tip) if self.stale else tip
        if self._stale_at(i, col):
            return STALE_WORDS
        if self.crossing[i]:
            return (f"{self.message}: no increasing warp honours them all (soft landmarks "
                    "pull as far as they can)")
        if col == S1 and not self.matched[i]:
            return _PREDICTED_TIP
        return ""

    def cost_bar(self, i: int) -> tuple[float | None, bool, bool]:
        """The cost cell's bar: ``(fraction, flagged, stale)``; fraction None: no bar (not
        audited, or the pair costs nothing)."""
        row = self.audited[i]
        stale = self.stale and row is not None
        if row is None:
            return None, False, stale
        return (row.fraction if row.fraction > 0.0 else None), bool(row.flagged), stale


def removed_at(old: tuple, new: tuple) -> int | None:
    """The index of the one item of ``old`` missing from ``new`` (the others the same
    objects in the same order), or None."""
    if len(new) != len(old) - 1:
        return None
    i = next((k for k, (a, b) in enumerate(zip(old, new, strict=False)) if a is not b),
             len(new))
    if all(a is b for a, b in zip(old[i + 1:], new[i:], strict=True)):
        return i
    return None
