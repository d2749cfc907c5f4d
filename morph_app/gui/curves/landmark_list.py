"""The side list of landmark pairs: parameters (editable), matched state, crossings.

The rows come from a :class:`~morph_app.model.curves.landmark_rows.LandmarkRows` snapshot
through a Qt table model (:class:`LandmarkTableModel`): a cell is computed when a view
asks for it, so an edit among a thousand pairs builds no row (a deleted pair is one
``beginRemoveRows``/``endRemoveRows``; the views redraw the rows in sight).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from PySide6.QtCore import QAbstractTableModel, QModelIndex, Qt, Signal
from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import (
    QAbstractItemView,
    QHBoxLayout,
    QHeaderView,
    QPushButton,
    QTableView,
    QVBoxLayout,
    QWidget,
)

from ...model import palette
from ...model.curves import edits
from ...model.curves.document import Document
from ...model.curves.landmark_rows import (
    COLUMNS,
    COST,
    EDITABLE,
    STATE,
    LandmarkRows,
    removed_at,
)
from ..common.drag_throttle import DragThrottle
from .landmark_audit import BAR_ROLE, FLAG_ROLE, STALE_ROLE, CostBarDelegate

__all__ = ["LandmarkList", "LandmarkTable", "LandmarkTableModel"]

_COLS = COLUMNS
_COST = COST
_STATE = STATE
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
        self._pairs: tuple = ()  # the pairs the rows show
        self.audit = None  # the AuditView shown in the cost column (None: not audited)
        self.audit_stale = False  # it is the audit of a superseded solve (greyed)
        self.model = LandmarkTableModel(self._on_cell_edited, self)
        self.table = LandmarkTable(self)
        self.table.setModel(self.model)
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
        self.table.selectionModel().selectionChanged.connect(
            lambda *_args: self.sigSelectionChanged.emit())
        # a row removed or inserted above the selected ones moves them without a
        # selectionChanged: the selected pairs' indices changed all the same
        self.model.rowsRemoved.connect(self._rows_moved)
        self.model.rowsInserted.connect(self._rows_moved)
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

    def _rows_moved(self, _parent, first: int, _last: int) -> None:
        if any(ix.row() >= first for ix in self.table.selectionModel().selectedRows()):
            self.sigSelectionChanged.emit()

    def _refresh(self, _value=None, redo: tuple[int, ...] = ()) -> None:
        """Show the document's pairs, telling the views of the rows that changed (and
        ``redo``).

        What each row shows is compared as arrays (parameters, matched, crossing, the audit
        row, greyed) with what was shown; the views are told once, of the rows from the
        first changed to the last. A pair deleted (or put back) in the middle removes (or
        inserts) its row: the later rows move with their pairs, and only their names (by
        index) change.
        """
        doc = self.doc
        model = self.model
        lms = doc.landmarks
        n = len(lms)
        gone = removed_at(self._pairs, lms)
        came = None if gone is not None else removed_at(lms, self._pairs)
        if gone is not None and model.rowCount() == n + 1:
            model.remove_row(gone)
        elif came is not None and came < n - 1 and model.rowCount() == n - 1:
            model.insert_row(came)
        found = doc.crossings()  # exactly what the core refuses as hard landmarks
        rows = LandmarkRows.of(doc, found, self.audit, self.audit_stale)
        changed = rows.changed_from(model.rows)
        if redo:
            changed = np.union1d(changed, [i for i in redo if 0 <= i < n]).astype(int)
        model.show_rows(rows, changed)
        self._pairs = lms

    def set_audit(self, view) -> None:
        """Show an :class:`~morph_app.model.curves.audit_state.AuditView` (None clears the bars)."""
        self.audit = view
        self._refresh()

    def set_audit_stale(self, stale: bool) -> None:
        """Grey the shown audit (its solve was superseded) or show it plainly again."""
        if bool(stale) != self.audit_stale:
            self.audit_stale = bool(stale)
            self._refresh()

    def _on_cell_edited(self, i: int, col: int, text: str) -> None:
        """A number typed in row ``i``'s ``s0`` or ``s1`` cell."""
        if i >= len(self.doc.landmarks) or col not in EDITABLE:
            return
        try:
            value = float(text)
        except ValueError:
            self.sigMessage.emit(f"landmark {palette.label_for(i)}: {text!r} is not a "
                                 "number")
            self._refresh(redo=(i,))  # the cell goes back
            return
        if not 0.0 <= value <= 1.0:
            self.sigMessage.emit(f"landmark {palette.label_for(i)}: parameters lie in [0, 1], "
                                 f"got {value}")
            self._refresh(redo=(i,))
            return
        s0, s1 = self.doc.pair_params(i)
        if col == EDITABLE[0]:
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


# a cell's flags, made once
_SHOWN = Qt.ItemFlag.ItemIsSelectable | Qt.ItemFlag.ItemIsEnabled
_EDITABLE = _SHOWN | Qt.ItemFlag.ItemIsEditable
_DISPLAY = int(Qt.ItemDataRole.DisplayRole)
_EDIT = int(Qt.ItemDataRole.EditRole)
_TOOLTIP = int(Qt.ItemDataRole.ToolTipRole)
_FOREGROUND = int(Qt.ItemDataRole.ForegroundRole)
_ROLES = frozenset((_DISPLAY, _EDIT, _TOOLTIP, _FOREGROUND, BAR_ROLE, FLAG_ROLE, STALE_ROLE))
_HEADER = {k: name for k, name in enumerate(_COLS)}
_N_COLS = len(_COLS)
_HORIZONTAL = Qt.Orientation.Horizontal


class LandmarkTableModel(QAbstractTableModel):
    """The landmark list's rows as a Qt model of a
    :class:`~morph_app.model.curves.landmark_rows.LandmarkRows` snapshot.

    Each cell is computed when a view asks for it (text, tooltip, colour, and the cost
    column's bar roles ``BAR_ROLE``, ``FLAG_ROLE``, ``STALE_ROLE``), so showing new rows
    costs the rows in sight. A number typed in an ``s0``/``s1`` cell goes to
    ``edited(row, column, text)``; the cell shows the snapshot, so a refused number
    goes back by itself.

    Parameters
    ----------
    edited : callable
        ``edited(row, column, text)``, called for text typed in an editable cell.
    """

    def __init__(self, edited: Callable[[int, int, str], None], parent=None):
        super().__init__(parent)
        self._edited = edited
        self.rows = LandmarkRows.empty()  # what the rows show
        self._brushes: dict[tuple[int, int, int], QBrush] = {}

    # -- changes --------------------------------------------------------------------------
    def remove_row(self, i: int) -> None:
        """Row ``i`` goes (its pair was deleted); the later rows move up and are renamed."""
        n = len(self.rows)
        self.beginRemoveRows(QModelIndex(), i, i)
        self.rows = self.rows.without(i)
        self.endRemoveRows()
        if i < n - 1:
            self.dataChanged.emit(self.index(i, 0), self.index(n - 2, 0))

    def insert_row(self, i: int) -> None:
        """An empty row ``i`` before the others from ``i`` on (a pair put back), which
        :meth:`show_rows` fills; the later rows move down and are renamed."""
        n = len(self.rows)
        self.beginInsertRows(QModelIndex(), i, i)
        self.rows = self.rows.with_new_row(i)
        self.endInsertRows()
        if i < n:
            self.dataChanged.emit(self.index(i + 1, 0), self.index(n, 0))

    def show_rows(self, rows: LandmarkRows, changed) -> None:
        """Show ``rows``: rows past the end are added or removed there, and the views are
        told once of the rows from the first to the last of ``changed``."""
        old, n = len(self.rows), len(rows)
        if n > old:
            self.beginInsertRows(QModelIndex(), old, n - 1)
            self.rows = rows
            self.endInsertRows()
        elif n < old:
            self.beginRemoveRows(QModelIndex(), n, old - 1)
            self.rows = rows
            self.endRemoveRows()
        self.rows = rows
        changed = [i for i in np.asarray(changed, dtype=int).tolist() if i < min(old, n)]
        if changed:
            self.dataChanged.emit(self.index(min(changed), 0),
                                  self.index(max(changed), len(_COLS) - 1))

    # -- QAbstractTableModel --------------------------------------------------------------
    def rowCount(self, parent=QModelIndex()) -> int:  # noqa: B008 (Qt's signature)
        return 0 if parent.isValid() else len(self.rows.matched)

    def columnCount(self, parent=QModelIndex()) -> int:  # noqa: B008
        return 0 if parent.isValid() else _N_COLS

    def headerData(self, section, orientation, role=Qt.ItemDataRole.DisplayRole):
        if orientation == _HORIZONTAL and int(role) == _DISPLAY:
            return _HEADER.get(section)
        return None

    def flags(self, index):
        return _EDITABLE if index.column() in EDITABLE else _SHOWN

    def data(self, index, role=Qt.ItemDataRole.DisplayRole):
        role = int(role)
        if role not in _ROLES:
            return None
        i, col = index.row(), index.column()
        rows = self.rows
        if not 0 <= i < len(rows.matched):
            return None
        if role == _DISPLAY or role == _EDIT:
            return rows.text(i, col)
        if role == _TOOLTIP:
            return rows.tooltip(i, col) or None
        if role == _FOREGROUND:
            rgb = rows.colour(i, col)
            if rgb is None:
                return None
            brush = self._brushes.get(rgb)
            if brush is None:
                brush = self._brushes[rgb] = QBrush(QColor(*rgb))
            return brush
        if col != _COST:
            return None
        bar, flagged, stale = rows.cost_bar(i)
        return bar if role == BAR_ROLE else flagged if role == FLAG_ROLE else stale

    def setData(self, index, value, role=Qt.ItemDataRole.EditRole) -> bool:
        if int(role) != _EDIT or index.column() not in EDITABLE:
            return False
        self._edited(index.row(), index.column(), str(value))
        return True


class LandmarkTable(QTableView):
    """The landmark list's view, with the calls of a ``QTableWidget`` that scripts and
    tests read it by: :meth:`rowCount`, :meth:`columnCount`, :meth:`item`."""

    def rowCount(self) -> int:
        return self.model().rowCount()

    def columnCount(self) -> int:
        return self.model().columnCount()

    def item(self, row: int, column: int) -> LandmarkCell | None:
        """The cell at ``row``, ``column`` (None outside the table)."""
        index = self.model().index(row, column)
        return LandmarkCell(index) if index.isValid() else None


class LandmarkCell:
    """One cell of a :class:`LandmarkTable`, read as a ``QTableWidgetItem`` (``text``,
    ``toolTip``, ``foreground``, ``flags``, ``data``; ``setText`` types a value)."""

    def __init__(self, index):
        self._index = index

    def row(self) -> int:
        return self._index.row()

    def column(self) -> int:
        return self._index.column()

    def text(self) -> str:
        return self._index.data(Qt.ItemDataRole.DisplayRole) or ""

    def toolTip(self) -> str:
        return self._index.data(Qt.ItemDataRole.ToolTipRole) or ""

    def foreground(self) -> QBrush:
        brush = self._index.data(Qt.ItemDataRole.ForegroundRole)
        return QBrush() if brush is None else QBrush(brush)

    def flags(self):
        return self._index.flags()

    def data(self, role):
        return self._index.data(role)

    def setText(self, text: str) -> None:
        self._index.model().setData(self._index, text, Qt.ItemDataRole.EditRole)
