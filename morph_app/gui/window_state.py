"""The window's layout per mode: dock sizes and visibility, kept apart for Curves and Motion.

Qt's ``saveState`` is one blob for the whole window, so quitting in Motion mode (curve
docks hidden) used to bring the next session up without them. Here each mode has its
own saved state; the Curves mode always comes back whole (its four docks shown, at their
saved sizes), and a dock shown again from the View menu gets its old size back.
"""

from __future__ import annotations

from PySide6.QtCore import QByteArray, QSettings, Qt, QTimer
from PySide6.QtWidgets import QDockWidget, QMainWindow

__all__ = ["WindowStates", "MODES", "GEOMETRY_KEY", "state_key"]

MODES = ("curves", "motion")
GEOMETRY_KEY = "window/geometry"


def state_key(mode: str) -> str:
    if mode not in MODES:
        raise KeyError(f"unknown window mode {mode!r}")
    return f"window/state/{mode}"


def _blob(value) -> QByteArray | None:
    return QByteArray(value) if isinstance(value, QByteArray | bytes) else None


class WindowStates:
    """Saves and restores ``window``'s layout for each mode.

    Parameters
    ----------
    window : QMainWindow
    settings : QSettings
    curve_docks : list of QDockWidget
        The docks of the Curves mode (hidden in every other mode).
    """

    def __init__(self, window: QMainWindow, settings: QSettings,
                 curve_docks: list[QDockWidget]):
        self.window, self.settings, self.curve_docks = window, settings, list(curve_docks)
        self.mode = "curves"
        self._states: dict[str, QByteArray | None] = {m: None for m in MODES}
        self._sizes: dict[QDockWidget, tuple[int, int]] = {}
        self._switching = False
        for dock in self.curve_docks:
            dock.toggleViewAction().toggled.connect(
                lambda on, d=dock: self._on_dock_toggled(d, on))

    # -- sessions -----------------------------------------------------------------------
    def restore(self) -> None:
        """At start (always in Curves mode): the saved geometry and Curves layout, whole."""
        w = self.window
        geo = _blob(self.settings.value(GEOMETRY_KEY))
        if geo is not None:
            w.restoreGeometry(geo)
        for mode in MODES:
            self._states[mode] = _blob(self.settings.value(state_key(mode)))
        if self._states["curves"] is not None:
            w.restoreState(self._states["curves"])
        self._show_curve_docks()

    def save(self) -> None:
        """At quit: the geometry and each mode's layout (the current one as it is now)."""
        self._states[self.mode] = self.window.saveState()
        self.settings.setValue(GEOMETRY_KEY, self.window.saveGeometry())
        for mode in MODES:
            if self._states[mode] is not None:
                self.settings.setValue(state_key(mode), self._states[mode])

    def state(self, mode: str) -> QByteArray | None:
        """The layout kept for ``mode`` (None before it was ever left or saved)."""
        state_key(mode)
        return self._states[mode]

    # -- switching ----------------------------------------------------------------------
    def switch_to(self, mode: str) -> None:
        """Leave the current mode (keeping its layout) and lay the window out for ``mode``."""
        state_key(mode)
        if mode == self.mode:
            return
        w = self.window
        self._switching = True
        try:
            self._states[self.mode] = w.saveState()
            self.mode = mode
            saved = self._states[mode]
            if saved is not None:
                w.restoreState(saved)
            if mode == "curves":
                if saved is None:
                    self._show_curve_docks()
            else:
                for d in self.curve_docks:
                    d.hide()
        finally:
            self._switching = False

    def _show_curve_docks(self) -> None:
        for d in self.curve_docks:
            d.setVisible(True)

    # -- a dock shown again keeps its size ------------------------------------------------
    def _on_dock_toggled(self, dock: QDockWidget, on: bool) -> None:
        if self._switching:
            return  # restoreState puts the sizes back itself
        if not on:
            if dock.width() > 0 and dock.height() > 0:
                self._sizes[dock] = (dock.width(), dock.height())
            return
        size = self._sizes.get(dock)
        if size is not None:
            # after Qt has placed it back in its area
            QTimer.singleShot(0, lambda: self._resize(dock, size))

    def _resize(self, dock: QDockWidget, size: tuple[int, int]) -> None:
        if dock.isVisible() and not dock.isFloating():
            w = self.window
            w.resizeDocks([dock], [size[0]], Qt.Orientation.Horizontal)
            w.resizeDocks([dock], [size[1]], Qt.Orientation.Vertical)
