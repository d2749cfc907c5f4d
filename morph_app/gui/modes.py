"""The window's three modes (Curves, Motion, Collection): which one shows, and what follows it.

Switching the tab moves Edit ▸ Undo to the mode's stack, puts the mode's result line in
the status bar and asks for the mode's window layout (:attr:`Modes.sigLayout`). Each mode
reports its result line; only the showing mode's line is seen.
"""

from __future__ import annotations

from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoGroup, QUndoStack
from PySide6.QtWidgets import QLabel, QStatusBar, QTabWidget, QWidget

from .common.style import plain_axes_in

__all__ = ["Modes", "NO_RESULT"]

NO_RESULT = "no result yet"


class Modes(QObject):
    """Follows ``tabs``: the Curves view, the Motion panel and the Collection panel.

    Parameters
    ----------
    tabs : QTabWidget
        The mode tabs.
    curves : QWidget
        The Curves tab.
    motion, collection : MotionPanel, CollectionPanel
        The other two tabs (each has ``status_text``, ``toggle_play`` and, Motion,
        ``undo_stack``).
    curves_stack : QUndoStack
        The Curves mode's undo stack.
    status_bar : QStatusBar
        Where the result line (:attr:`result_label`) goes.

    Signals
    -------
    sigLayout(str) : the window layout the new mode wants ("curves" or "motion";
        Collection mode, dockless too, shares Motion mode's).
    """

    sigLayout = Signal(str)

    def __init__(self, tabs: QTabWidget, curves: QWidget, motion, collection,
                 curves_stack: QUndoStack, status_bar: QStatusBar, parent=None):
        super().__init__(parent)
        self.tabs, self.curves, self.motion, self.collection = tabs, curves, motion, collection
        self.curves_stack = curves_stack
        self.result_label = QLabel(NO_RESULT)
        status_bar.addPermanentWidget(self.result_label)
        self._curve_result_text = NO_RESULT
        # one Edit > Undo for both modes; each mode's edits live on its own stack
        self.undo_group = QUndoGroup(self)
        for stack in (curves_stack, motion.undo_stack):
            self.undo_group.addStack(stack)
        self.undo_group.setActiveStack(curves_stack)
        tabs.currentChanged.connect(self._on_tab_changed)
        motion.sigStatus.connect(self._on_motion_status)
        collection.sigStatus.connect(self._on_collection_status)

    @property
    def in_motion(self) -> bool:
        return self.tabs.currentWidget() is self.motion

    @property
    def in_collection(self) -> bool:
        return self.tabs.currentWidget() is self.collection

    def show_curves(self) -> None:
        self.tabs.setCurrentWidget(self.curves)

    def show_motion(self) -> None:
        self.tabs.setCurrentWidget(self.motion)

    def show_collection(self) -> None:
        self.tabs.setCurrentWidget(self.collection)

    def set_curve_result(self, text: str) -> None:
        """The Curves mode's result line (shown now if that mode shows)."""
        self._curve_result_text = text
        if not (self.in_motion or self.in_collection):
            self.result_label.setText(text)

    def toggle_play(self, curves_player) -> None:
        """Play / pause the showing mode's animation (``curves_player`` in Curves mode)."""
        if self.in_motion:
            self.motion.toggle_play()
        elif self.in_collection:
            self.collection.toggle_play()
        else:
            curves_player.toggle_play()

    def _on_motion_status(self, text: str) -> None:
        if self.in_motion:
            self.result_label.setText(text)

    def _on_collection_status(self, text: str) -> None:
        if self.in_collection:
            self.result_label.setText(text)

    def _on_tab_changed(self, index: int) -> None:
        widget = self.tabs.widget(index)
        motion, collection = widget is self.motion, widget is self.collection
        # Collection mode makes no edits: Undo is off there rather than undoing unseen curves
        # PySide6's stubs omit that None clears the active stack
        self.undo_group.setActiveStack(self.motion.undo_stack if motion  # type: ignore[arg-type]
                                       else None if collection else self.curves_stack)
        self.result_label.setText(self.motion.status_text if motion
                                  else self.collection.status_text if collection
                                  else self._curve_result_text)
        # each mode keeps its own layout; the curve docks belong to the Curves mode
        self.sigLayout.emit("motion" if motion or collection else "curves")
        plain_axes_in(widget)  # plots a mode made since: no SI prefixes
