"""The window's layout: the three mode tabs and the Curves mode's docks.

The Curves tab holds the drawing canvas and the morph side by side; the docks (solver,
landmarks, warp, convergence, suggestions, timing) belong to the Curves mode and are
hidden in the others (see :mod:`~morph_app.gui.window_state`).
"""

from __future__ import annotations

from dataclasses import dataclass

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QDockWidget, QMainWindow, QSplitter, QTabWidget, QWidget

__all__ = ["Layout", "CurveDockWidgets", "lay_out"]


@dataclass(frozen=True)
class CurveDockWidgets:
    """The widgets that go into the Curves mode's docks."""

    solver: QWidget
    landmarks: QWidget
    warp: QWidget
    convergence: QWidget
    suggest: QWidget
    timing: QWidget


@dataclass(frozen=True)
class Layout:
    """What :func:`lay_out` built.

    Attributes
    ----------
    tabs : the central widget, one tab per mode (Curves, Motion, Collection).
    curves : the Curves tab (canvas | morph).
    docks : the Curves mode's docks by title ("Solver", "Landmarks", "Warp",
        "Convergence", "Suggest", "Timing").
    """

    tabs: QTabWidget
    curves: QSplitter
    docks: dict[str, QDockWidget]


def lay_out(window: QMainWindow, canvas: QWidget, morph_view: QWidget, motion: QWidget,
            collection: QWidget, widgets: CurveDockWidgets) -> Layout:
    """Put the mode tabs in the middle of ``window`` and the Curves docks around them."""
    curves = QSplitter(Qt.Orientation.Horizontal)
    curves.addWidget(canvas)
    curves.addWidget(morph_view)
    curves.setSizes([500, 500])
    tabs = QTabWidget()
    tabs.addTab(curves, "Curves")
    tabs.addTab(motion, "Motion")
    tabs.addTab(collection, "Collection")
    window.setCentralWidget(tabs)
    window.setDockNestingEnabled(True)
    area = Qt.DockWidgetArea
    docks: dict[str, QDockWidget] = {}
    for name, widget, where in (("Solver", widgets.solver, area.RightDockWidgetArea),
                                ("Landmarks", widgets.landmarks, area.BottomDockWidgetArea),
                                ("Warp", widgets.warp, area.BottomDockWidgetArea),
                                ("Convergence", widgets.convergence,
                                 area.BottomDockWidgetArea),
                                ("Suggest", widgets.suggest, area.BottomDockWidgetArea),
                                ("Timing", widgets.timing, area.RightDockWidgetArea)):
        dock = QDockWidget(name, window)
        dock.setObjectName(f"dock_{name}")  # saveState finds docks by object name
        dock.setWidget(widget)
        window.addDockWidget(where, dock)
        docks[name] = dock
    d = docks
    h = Qt.Orientation.Horizontal
    window.splitDockWidget(d["Landmarks"], d["Warp"], h)
    window.splitDockWidget(d["Warp"], d["Convergence"], h)
    window.resizeDocks([d["Landmarks"], d["Warp"], d["Convergence"]], [330, 420, 330], h)
    window.resizeDocks([d["Warp"]], [190], Qt.Orientation.Vertical)
    window.resizeDocks([d["Solver"]], [290], h)
    window.tabifyDockWidget(d["Landmarks"], d["Suggest"])
    d["Landmarks"].raise_()
    window.tabifyDockWidget(d["Solver"], d["Timing"])
    d["Solver"].raise_()
    return Layout(tabs=tabs, curves=curves, docks=docks)
