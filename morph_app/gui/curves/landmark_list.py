"""The side list of landmark pairs: parameters (editable), matched state, crossings."""

from __future__ import annotations

from collections.abc import Callable
from collections.abc import Set as AbstractSet
from dataclasses import dataclass

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import (
    QAbstractItemView,
    QHBoxLayout,
    QHeaderView,
    QPushButton,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from ...model import palette
from ...model.curves import edits
from ...model.curves.document import Document
from ..common.drag_throttle import DragThrottle
from .landmark_audit import (
    STALE_WORDS,
    CostBarDelegate,
    cost_text,
    decorate_cost,
    state_words,
)

__all__ = ["LandmarkList"]

_COLS = ("pair", "source s0", "target s1", "state", "cost")
_COST = _COLS.index("cost")
_STATE = _COLS.index("state")
_ALL_COLS = tuple(range(len(_COLS)))
_AUDIT_COLS = (_STATE, _COST)  # what the audit changes in a row
COST_COLUMN_PX = 76


class LandmarkList(QWidget):
    """A table of the document's landmark pairs.

    Editing an ``s0``/``s1`` cell pushes an edit; a bad number is refused with a message
    (``sigMessage``) and the cell goes back. Crossing pairs are shown in red: hard
    landmarks cannot honour them. Unmatched pairs show the predicted partner in grey.
    The cost column shows the latest audit (:meth:`set_audit`): a bar of each pair's cost
    (red for a pair that costs far more than the others), the numbers in its tooltip.

    ``dragging()`` says whether a drag is under way: then the table follows the document
    at most ten times a second (:class:`~morph_app.gui.common.drag_throttle.DragThrottle`), and
    :meth:`flush` brings it up to date when the drag ends.
    """

    sigMessage = Signal(str)
    sigSelectionChanged = Signal()  # the selected rows changed (see selected_rows)

    def __init__(self, doc: Document, push: Callable[[edits.Edit], None], parent=None,
                 dragging: Callable[[], bool] = lambda: False):
        super().__init__(parent)
        self.doc = doc
        self._push = push
        self._updating = False
        self._shown = _RowState.empty()  # what the rows show now
        self._pairs: tuple = ()  # the pairs they show
        self.audit = None  # the AuditView shown in the cost column (None: not audited)
        self.audit_stale = False  # it is the audit of a superseded solve (greyed)
        self.table = QTableWidget(0, len(_COLS), self)
        self.table.setHorizontalHeaderLabels(list(_COLS))
        # numbers and labels as wide as they need, the state words the rest; one line a
        # row (a wrapped "costs far more!" doubled the rows: 2.5 showed at 1280×800)
        header = self.table.horizontalHeader()
        header.setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        header.setSectionResizeMode(_STATE, QHeaderView.ResizeMode.Stretch)
        header.setSectionResizeMode(_COST, QHeaderView.ResizeMode.Fixed)
        header.resizeSection(_COST, COST_COLUMN_PX)  # room for the bar beside the number
        header.setMinimumSectionSize(36)
        # fit the columns to the rows in view, not to every row: with 1 000 pairs each
        # changed cell re-measured the whole column (70 ms for a one-row edit, now 4 ms);
        # labels and numbers are narrow and fixed-format, and the minimum above fits them
        header.setResizeContentsPrecision(0)
        self.table.setWordWrap(False)
        self.table.setTextElideMode(Qt.TextElideMode.ElideRight)
        rows = self.table.verticalHeader()
        rows.setSectionResizeMode(QHeaderView.ResizeMode.Fixed)
        rows.setDefaultSectionSize(self.fontMetrics().height() + 6)
        self.table.verticalHeader().setVisible(False)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setToolTip("Landmark pairs in the curves' reference parameters [0, 1]; "
                              "double-click a number to type a new one")
        self.table.itemChanged.connect(self._on_item_changed)
        self.table.itemSelectionChanged.connect(self.sigSelectionChanged)
        self.table.setItemDelegateForColumn(_COST, CostBarDelegate(self.table))
        self.delete_btn = QPushButton("Delete")
        self.delete_btn.setToolTip("Delete the selected pair (Del)")
        self.delete_btn.clicked.connect(self.delete_selected)
        self.clear_btn = QPushButton("Delete all")
        self.clear_btn.clicked.connect(self._clear)
        buttons = QHBoxLayout()
        buttons.addWidget(self.delete_btn)
        buttons.addWidget(self.clear_btn)
        buttons.addStretch(1)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addWidget(self.table)
        lay.addLayout(buttons)
        self._follow = DragThrottle(self._refresh, dragging, parent=self)
        doc.events.landmarks.connect(self._follow)
        doc.events.output.connect(self._follow)
        doc.events.source.connect(self._follow)
        self._refresh()

    def flush(self) -> None:
        """Show the document as it is now (the end of a drag)."""
        self._follow.flush()

    def _refresh(self, _value=None, redo: tuple[int, ...] = ()) -> None:
        """Show the document's pairs, rebuilding only the rows that changed (and ``redo``).

        What each row shows is compared as arrays (parameters, matched, crossing, the audit
        row, greyed) with what was shown: an edit of one pair among a thousand rebuilds
        one row, and the comparison costs no Python loop over the pairs.
        """
        self._updating = True
        try:
            doc = self.doc
            lms = doc.landmarks
            n = len(lms)
            gone = _removed_at(self._pairs, lms)
            came = None if gone is not None else _removed_at(lms, self._pairs)
            if gone is not None and self.table.rowCount() == n + 1:
                # one pair deleted: its row goes, the later rows move up with their
                # pairs and only their names (by index) change
                self.table.removeRow(gone)
                self._shown = self._shown.without(gone)
                self._rename(gone, n)
            elif came is not None and came < n - 1 and self.table.rowCount() == n - 1:
                # one pair put back in the middle (undo of a deletion): a new row, the
                # later ones move down with their pairs and are renamed
                self.table.insertRow(came)
                self._shown = self._shown.with_new_row(came)
                self._rename(came + 1, n)
            if self.table.rowCount() != n:
                self.table.setRowCount(n)
            found = doc.crossings()  # exactly what the core refuses as hard landmarks
            shown = _RowState.of(doc, found, self.audit, self.audit_stale)
            changed = shown.changed_from(self._shown)
            # rows whose audit alone changed (bars that came, went or greyed) get their
            # state and cost cells again, the other three stay
            audit_only = set(np.intersect1d(changed, shown.audit_only_from(self._shown))
                             .tolist()) - set(redo)
            if redo:
                changed = np.union1d(changed, [i for i in redo if 0 <= i < n]).astype(int)
            self._set_rows(changed.tolist(), shown, found, audit_only)
            self._shown = shown
            self._pairs = lms
        finally:
            self._updating = False

    def _rename(self, start: int, stop: int) -> None:
        """Name rows ``start`` to ``stop - 1`` by their index, telling the views once."""
        if start >= stop:
            return
        model = self.table.model()
        quiet = model.blockSignals(True)
        try:
            for k in range(start, stop):
                item = self.table.item(k, 0)
                if item is not None:
                    item.setText(palette.label_for(k))
        finally:
            model.blockSignals(quiet)
        model.dataChanged.emit(model.index(start, 0), model.index(stop - 1, 0))

    def _set_rows(self, rows: list[int], shown: _RowState, found,
                  audit_only: AbstractSet[int] = frozenset()) -> None:
        """Build the cells of ``rows``, then tell the views once.

        Each cell's change told the table's views on its own (a repaint request and the
        header's look at the column): 0.25 ms a cell, 1.4 s when an edit greys or clears
        a thousand audited rows. The model is quiet while the cells are set, then says
        once that the rows from the first to the last changed (what the views do for
        every cell, done once for the range).
        """
        if len(rows) <= 1:
            for i in rows:
                self._set_row(i, shown, found, _AUDIT_COLS if i in audit_only else _ALL_COLS)
            return
        model = self.table.model()
        quiet = model.blockSignals(True)
        try:
            for i in rows:
                self._set_row(i, shown, found, _AUDIT_COLS if i in audit_only else _ALL_COLS)
        finally:
            model.blockSignals(quiet)
        model.dataChanged.emit(model.index(min(rows), 0),
                               model.index(max(rows), self.table.columnCount() - 1))

    def _set_row(self, i: int, shown: _RowState, found,
                 cols: tuple[int, ...] = _ALL_COLS) -> None:
        """Build row ``i``'s cells (those of the columns ``cols``)."""
        pair = self.doc.landmarks[i]
        s0, s1 = shown.params[i]
        crossing = bool(shown.crossing[i])
        audited = shown.audited[i]
        state = "matched" if pair.matched else "unmatched (predicted)"
        state = state_words(audited) or state
        if crossing:
            state = "crossing!"
        cells = [palette.label_for(i), f"{s0:.4f}", f"{s1:.4f}", state, cost_text(audited)]
        stale = self.audit_stale and audited is not None
        for col in cols:
            it = QTableWidgetItem(cells[col])
            it.setFlags(_EDITABLE if col in (1, 2) else _SHOWN)
            if crossing:
                it.setForeground(QBrush(QColor(200, 0, 0)))
                it.setToolTip(f"{found.message}: no increasing warp honours "
                              "them all (soft landmarks pull as far as they can)")
            elif col == 2 and not pair.matched:
                it.setForeground(QBrush(QColor(130, 130, 130)))
                it.setToolTip("Predicted by the current match; drag the marker or "
                              "type a value to match it")
            if stale and col in (_STATE, _COST):
                it.setForeground(QBrush(QColor(150, 150, 150)))
                it.setToolTip(STALE_WORDS)
            if col == _COST:
                energy = self.audit.energy if audited and self.audit is not None else 0.0
                decorate_cost(it, audited, energy, stale)
            self.table.setItem(i, col, it)

    def set_audit(self, view) -> None:
        """Show an :class:`~morph_app.model.curves.audit_state.AuditView` (None clears the bars)."""
        self.audit = view
        self._refresh()

    def set_audit_stale(self, stale: bool) -> None:
        """Grey the shown audit (its solve was superseded) or show it plainly again."""
        if bool(stale) != self.audit_stale:
            self.audit_stale = bool(stale)
            self._refresh()

    def _on_item_changed(self, item: QTableWidgetItem) -> None:
        if self._updating:
            return
        i, col = item.row(), item.column()
        if i >= len(self.doc.landmarks) or col not in (1, 2):
            return
        try:
            value = float(item.text())
        except ValueError:
            self.sigMessage.emit(f"landmark {palette.label_for(i)}: {item.text()!r} is not a "
                                 "number")
            self._refresh(redo=(i,))  # the cell goes back
            return
        if not 0.0 <= value <= 1.0:
            self.sigMessage.emit(f"landmark {palette.label_for(i)}: parameters lie in [0, 1], "
                                 f"got {value}")
            self._refresh(redo=(i,))
            return
        s0, s1 = self.doc.pair_params(i)
        if col == 1:
            s0 = value
            s1 = self.doc.landmarks[i].s1  # editing s0 keeps an unmatched pair unmatched
        else:
            s1 = value
        self._push(edits.set_landmark(self.doc, i, s0, s1))

    def selected_rows(self) -> list[int]:
        return sorted({ix.row() for ix in self.table.selectedIndexes()})

    def delete_selected(self) -> None:
        rows = self.selected_rows()
        if not rows:
            self.sigMessage.emit("select a landmark pair in the list to delete it")
            return
        for i in reversed(rows):
            self._push(edits.remove_landmark(self.doc, i))

    def _clear(self) -> None:
        if self.doc.landmarks:
            self._push(edits.clear_landmarks(self.doc))


# a cell's flags, made once (enum arithmetic cost a fifth of building a row)
_SHOWN = Qt.ItemFlag.ItemIsSelectable | Qt.ItemFlag.ItemIsEnabled
_EDITABLE = _SHOWN | Qt.ItemFlag.ItemIsEditable


@dataclass(frozen=True)
class _RowState:
    """What the rows show, as arrays: ``params`` (n, 2) (the predicted partner of an
    unmatched pair), ``matched`` and ``crossing`` (n,), ``audited`` (each row's audit row
    or None) with their ``ids`` (0 for None), ``stale`` (the audit greyed) and
    ``message`` (the crossing rows' tooltip)."""

    params: np.ndarray
    matched: np.ndarray
    crossing: np.ndarray
    audited: list
    ids: np.ndarray
    stale: bool
    message: str | None

    @classmethod
    def empty(cls) -> _RowState:
        return cls(np.zeros((0, 2)), np.zeros(0, bool), np.zeros(0, bool), [],
                   np.zeros(0, dtype=np.int64), False, None)

    @classmethod
    def of(cls, doc: Document, found, audit, stale: bool) -> _RowState:
        params, matched = doc.pair_param_array()
        n = len(params)
        if audit is not None and audit.pairs != tuple((p.s0, p.s1) for p in doc.landmarks
                                                      if p.matched):
            # the audit of other pairs: its rows name pairs by their former indices, and
            # the audit controller drops it in the same event (an edit's first refresh
            # shows what its second shows, instead of rebuilding a thousand rows twice)
            audit = None
        crossing = np.zeros(n, dtype=bool)
        crossing[[i for i in found.indices if i < n]] = True
        if audit is None:
            audited = [None] * n
            ids = np.zeros(n, dtype=np.int64)
        else:
            audited = [audit.row(i) for i in range(n)]
            ids = np.fromiter((0 if a is None else id(a) for a in audited), np.int64, n)
        return cls(params, matched, crossing, audited, ids, bool(stale),
                   found.message if crossing.any() else None)

    def without(self, i: int) -> _RowState:
        """The rows but row ``i`` (a deleted pair)."""
        return _RowState(np.delete(self.params, i, axis=0), np.delete(self.matched, i),
                         np.delete(self.crossing, i), self.audited[:i] + self.audited[i + 1:],
                         np.delete(self.ids, i), self.stale, self.message)

    def with_new_row(self, i: int) -> _RowState:
        """The rows with an empty row ``i`` before the others from ``i`` on (a pair put
        back): it differs from every row state, so it is built."""
        return _RowState(np.insert(self.params, i, np.nan, axis=0),
                         np.insert(self.matched, i, False), np.insert(self.crossing, i, False),
                         self.audited[:i] + [None] + self.audited[i:],
                         np.insert(self.ids, i, -1), self.stale, self.message)

    def audit_only_from(self, old: _RowState) -> np.ndarray:
        """Indices of the rows that show what they showed in ``old`` but for the audit
        (its row, greyed): only their state and cost cells differ."""
        k = min(len(self.matched), len(old.matched))
        same = (np.all(self.params[:k] == old.params[:k], axis=1)
                & (self.matched[:k] == old.matched[:k])
                & (self.crossing[:k] == old.crossing[:k]))
        if self.message != old.message:
            same &= ~self.crossing[:k]  # their tooltip names the crossing
        return np.flatnonzero(same)

    def changed_from(self, old: _RowState) -> np.ndarray:
        """Indices of the rows that show something else than in ``old``."""
        n, k = len(self.matched), min(len(self.matched), len(old.matched))
        diff = np.ones(n, dtype=bool)
        a, b = self.params[:k], old.params[:k]
        diff[:k] = (np.any(a != b, axis=1) | (self.matched[:k] != old.matched[:k])
                    | (self.crossing[:k] != old.crossing[:k]) | (self.ids[:k] != old.ids[:k]))
        if self.stale != old.stale:
            diff[:k] |= self.ids[:k] != 0  # the audited rows turn grey or back
        if self.message != old.message:
            diff[:k] |= self.crossing[:k]  # their tooltip
        return np.flatnonzero(diff)


def _removed_at(old: tuple, new: tuple) -> int | None:
    """The index of the one pair of ``old`` missing from ``new`` (the others the same
    objects in the same order), or None."""
    if len(new) != len(old) - 1:
        return None
    i = next((k for k, (a, b) in enumerate(zip(old, new, strict=False)) if a is not b),
             len(new))
    if all(a is b for a, b in zip(old[i + 1:], new[i:], strict=True)):
        return i
    return None
