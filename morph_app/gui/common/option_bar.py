"""A row of option controls that folds what does not fit into a "»" menu.

A ``QToolBar`` outside a ``QMainWindow`` does fold its widgets into an extension menu,
but a widget can sit in one place only, so the menu shows empty entries and the hidden
controls are out of reach. :class:`OptionBar` hides the controls that do not fit and,
when "»" is pressed, fills its menu with stand-ins bound to the real controls: a check
box becomes a checkable entry, a button an entry, a spin box or a combo box a copy of it
inside the menu that sets the original.
"""

from __future__ import annotations

from PySide6.QtCore import QSize
from PySide6.QtGui import QAction, QActionGroup
from PySide6.QtWidgets import (
    QAbstractButton,
    QCheckBox,
    QComboBox,
    QDoubleSpinBox,
    QHBoxLayout,
    QLabel,
    QMenu,
    QRadioButton,
    QSizePolicy,
    QSpinBox,
    QToolButton,
    QWidget,
    QWidgetAction,
)

__all__ = ["OptionBar"]


class _Item:
    """One control of the bar and the label in front of it (they fold together)."""

    def __init__(self, control: QWidget, label: QLabel | None):
        self.control, self.label = control, label

    def widgets(self) -> list[QWidget]:
        return [w for w in (self.label, self.control) if w is not None]

    def width(self, spacing: int) -> int:
        return sum(w.sizeHint().width() for w in self.widgets()) + spacing * len(self.widgets())

    def set_shown(self, on: bool) -> None:
        for w in self.widgets():
            w.setVisible(on)


class OptionBar(QWidget):
    """Controls in a row; those that do not fit are reachable through the "»" menu.

    Use :meth:`add_widget` (optionally with a text label that folds with it). The menu
    is built each time it opens, so it always shows the controls' current values.
    """

    def __init__(self, title: str = "", parent=None):
        super().__init__(parent)
        self.setObjectName(title)
        self._items: list[_Item] = []
        self._lay = QHBoxLayout(self)
        self._lay.setContentsMargins(4, 1, 4, 1)
        self._lay.setSpacing(6)
        self._lay.addStretch(1)
        self.more = QToolButton(self)
        self.more.setText("»")
        self.more.setToolTip("More options (the ones that do not fit)")
        self.more.setPopupMode(QToolButton.ToolButtonPopupMode.InstantPopup)
        self.menu = QMenu(self)
        self.menu.aboutToShow.connect(self._fill_menu)
        self.more.setMenu(self.menu)
        self.more.setVisible(False)
        self._lay.addWidget(self.more)
        self.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Fixed)

    def add_widget(self, control: QWidget, label: str | None = None) -> QWidget:
        """Add ``control`` (after a ``label`` text if given); returns ``control``."""
        lbl = QLabel(label, self) if label else None
        at = self._lay.count() - 2  # before the stretch and "»"
        for w in ([lbl] if lbl else []) + [control]:
            self._lay.insertWidget(at, w)
            at += 1
        self._items.append(_Item(control, lbl))
        self._relayout()
        return control

    def addWidget(self, control: QWidget) -> QWidget:  # QToolBar's name
        return self.add_widget(control)

    # -- folding --------------------------------------------------------------------------
    def hidden_controls(self) -> list[QWidget]:
        """The controls folded into the menu now."""
        return [it.control for it in self._items if not it.control.isVisibleTo(self)]

    def controls(self) -> list[QWidget]:
        return [it.control for it in self._items]

    def minimumSizeHint(self) -> QSize:
        # never force the window wider: what does not fit folds into "»"
        m = self._lay.contentsMargins()
        return QSize(self.more.sizeHint().width() + m.left() + m.right(),
                     super().minimumSizeHint().height())

    def sizeHint(self) -> QSize:
        sp = self._lay.spacing()
        m = self._lay.contentsMargins()
        w = sum(it.width(sp) for it in self._items) + m.left() + m.right()
        h = max([self.more.sizeHint().height()]
                + [x.sizeHint().height() for it in self._items for x in it.widgets()])
        return QSize(w, h + m.top() + m.bottom())

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        self._relayout()

    def _relayout(self) -> None:
        sp = self._lay.spacing()
        m = self._lay.contentsMargins()
        avail = self.width() - m.left() - m.right()
        total = sum(it.width(sp) for it in self._items)
        if total > avail:
            avail -= self.more.sizeHint().width() + sp
        used, fits = 0, True
        for it in self._items:
            used += it.width(sp)
            fits = fits and used <= avail
            it.set_shown(fits)
        self.more.setVisible(total > self.width() - m.left() - m.right())

    # -- the menu -------------------------------------------------------------------------
    def _fill_menu(self) -> None:
        self.menu.clear()
        radios: dict[int, QActionGroup] = {}
        for it in self._items:
            if it.control.isVisibleTo(self):
                continue
            text = it.label.text().rstrip(": ") if it.label is not None else ""
            self._add_entry(it.control, text, radios)

    def _add_entry(self, c: QWidget, text: str, radios: dict) -> None:
        menu = self.menu
        tip = c.toolTip()
        if isinstance(c, QCheckBox | QRadioButton):
            act = QAction(c.text(), menu)
            act.setCheckable(True)
            act.setChecked(c.isChecked())
            act.setEnabled(c.isEnabled())
            if isinstance(c, QRadioButton):  # one exclusive group per button group
                radios.setdefault(id(c.group()), QActionGroup(menu)).addAction(act)
                act.toggled.connect(lambda on, c=c: on and c.setChecked(True))
            else:
                act.toggled.connect(c.setChecked)
        elif isinstance(c, QAbstractButton):
            act = QAction(c.text(), menu)
            act.setEnabled(c.isEnabled())
            act.triggered.connect(lambda _=False, c=c: c.click())
        else:
            proxy = _proxy(c)
            holder = QWidget(menu)
            row = QHBoxLayout(holder)
            row.setContentsMargins(8, 2, 8, 2)
            if text:
                row.addWidget(QLabel(text, holder))
            row.addWidget(proxy)
            act = QWidgetAction(menu)
            act.setDefaultWidget(holder)
            act.setText(text)
        act.setToolTip(tip)
        act.setStatusTip(tip)
        act.setData(c)
        menu.addAction(act)
        menu.setToolTipsVisible(True)


def _proxy(c: QWidget) -> QWidget:
    """A copy of a spin box or combo box that sets the original as it changes."""
    p: QWidget
    if isinstance(c, QDoubleSpinBox):
        d = QDoubleSpinBox()
        d.setRange(c.minimum(), c.maximum())
        d.setSingleStep(c.singleStep())
        d.setSuffix(c.suffix())
        d.setPrefix(c.prefix())
        d.setDecimals(c.decimals())
        d.setValue(c.value())
        d.valueChanged.connect(c.setValue)
        p = d
    elif isinstance(c, QSpinBox):
        i = QSpinBox()
        i.setRange(c.minimum(), c.maximum())
        i.setSingleStep(c.singleStep())
        i.setSuffix(c.suffix())
        i.setPrefix(c.prefix())
        i.setValue(c.value())
        i.valueChanged.connect(c.setValue)
        p = i
    elif isinstance(c, QComboBox):
        box = QComboBox()
        for k in range(c.count()):
            box.addItem(c.itemText(k), c.itemData(k))
        box.setCurrentIndex(c.currentIndex())
        box.currentIndexChanged.connect(c.setCurrentIndex)
        p = box
    else:
        p = QLabel(f"({type(c).__name__})")
    p.setToolTip(c.toolTip())
    p.setEnabled(c.isEnabled())
    return p
