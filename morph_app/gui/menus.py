"""The main window's menus, built from the window's public slots."""

from __future__ import annotations

from dataclasses import dataclass

from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QMenu, QMessageBox

from . import file_actions as fa
from .help import show_about, show_getting_started

__all__ = ["Menus", "install_menus", "SHORTCUTS_TEXT"]

SHORTCUTS_TEXT = (
    "Ctrl+N new · Ctrl+O open · Ctrl+S save · Ctrl+Shift+S save as · Ctrl+E export\n"
    "Ctrl+Z undo · Ctrl+Shift+Z / Ctrl+Y redo · Del delete landmark\n"
    "E edit · D draw · P click-draw · L add landmark · M move · R rotate · "
    "S scale · T set start\nF5 solve · Esc cancel · Space play/pause · F fit")


@dataclass
class Menus:
    """The actions other code (and tests) refer to."""

    new: QAction
    open: QAction
    save: QAction
    export: QAction
    undo: QAction
    redo: QAction
    solve: QAction
    cancel: QAction
    play: QAction
    examples: QMenu
    recent: QMenu


def _action(win, menu, text, slot, shortcut=None, tip=None) -> QAction:
    act = QAction(text, win)
    if shortcut is not None:
        act.setShortcut(shortcut if isinstance(shortcut, QKeySequence)
                        else QKeySequence(shortcut))
    if tip:
        act.setStatusTip(tip)
        act.setToolTip(tip)
    act.triggered.connect(lambda _=False: slot())
    menu.addAction(act)
    return act


def install_menus(win) -> Menus:
    """File, Edit, Solve, View and Help menus of ``win`` (a MainWindow)."""
    from ..examples import list_examples

    key = QKeySequence.StandardKey
    mb = win.menuBar()
    f = mb.addMenu("&File")
    act_new = _action(win, f, "&New", win.new_document, key.New,
                      "Start an empty document (asks about unsaved changes)")
    act_open = _action(win, f, "&Open…", lambda: fa.open_dialog(win), key.Open,
                       "Open a project or curve files")
    _action(win, f, "Open curve as &source…", lambda: fa.open_curve_dialog(win, "source"))
    _action(win, f, "Open curve as &target…", lambda: fa.open_curve_dialog(win, "target"))
    _action(win, f, "Open &Folder…", lambda: fa.open_folder_dialog(win), "Ctrl+Shift+O",
            "Open a folder of curve files in Collection mode: map, mean and modes")
    examples = f.addMenu("&Examples")
    for ex in list_examples():
        act = examples.addAction(ex.name)
        act.setToolTip(ex.description)
        act.setStatusTip(ex.description)
        act.triggered.connect(lambda _=False, n=ex.name: win.open_example(n))
    recent = f.addMenu("&Recent")
    f.addSeparator()
    act_save = _action(win, f, "&Save", win.save, key.Save)
    _action(win, f, "Save &as…", lambda: fa.save_as_dialog(win), key.SaveAs)
    _action(win, f, "Save selected &curve…", lambda: fa.save_curve_dialog(win))
    act_export = _action(win, f, "&Export…", win.export_dialog, "Ctrl+E",
                         "Export the morph as frames, GIF, MP4, SVG or data")
    f.addSeparator()
    _action(win, f, "&Quit", win.close, key.Quit)

    e = mb.addMenu("&Edit")
    undo = win.undo_group.createUndoAction(win, "&Undo")  # the active mode's stack
    undo.setShortcut(key.Undo)
    redo = win.undo_group.createRedoAction(win, "&Redo")
    redo.setShortcuts([QKeySequence(key.Redo), QKeySequence("Ctrl+Y")])
    e.addAction(undo)
    e.addAction(redo)
    e.addSeparator()
    _action(win, e, "Add &landmark (tool)", lambda: win.canvas.set_tool("landmark"), None,
            "Click on the source to add a landmark pair (L)")
    _action(win, e, "&Delete landmark", win.landmark_list.delete_selected, key.Delete)
    _action(win, e, "S&uggest landmarks", win.suggest_landmarks, "Ctrl+G",
            "Suggest pairs of salient points; accept or reject each ghost pair")
    _action(win, e, "Reverse selected curve", lambda: win.canvas.curve_edit("reverse"))

    s = mb.addMenu("&Solve")
    act_solve = _action(win, s, "&Solve", win.solve, "F5", "Match the curves now")
    act_cancel = _action(win, s, "&Cancel", win.cancel_solve, "Esc", "Stop the running solve")

    v = mb.addMenu("&View")
    act_play = _action(win, v, "&Play / pause", win.toggle_play, "Space")
    _action(win, v, "&Fit curves", win.canvas.fit_view, "F")
    _action(win, v, "Fit &morph", win.morph_view.fit_view)
    for dock in win.docks.values():
        v.addAction(dock.toggleViewAction())

    h = mb.addMenu("&Help")
    _action(win, h, "&Getting started", lambda: show_getting_started(win), None,
            "What to click first, with a picture")
    _action(win, h, "&Keyboard shortcuts", lambda: _show_shortcuts(win))
    _action(win, h, "&About morph-app", lambda: show_about(win))
    return Menus(new=act_new, open=act_open, save=act_save, export=act_export, undo=undo, redo=redo,
                 solve=act_solve, cancel=act_cancel, play=act_play, examples=examples,
                 recent=recent)


def _show_shortcuts(win) -> None:
    box = QMessageBox(QMessageBox.Icon.Information, "Keyboard shortcuts", SHORTCUTS_TEXT,
                      QMessageBox.StandardButton.Ok, win)
    box.open()


def rebuild_recent(menu: QMenu, paths: list[str], open_path) -> None:
    """The File ▸ Recent entries (``open_path(path)`` on a click)."""
    menu.clear()
    if not paths:
        menu.addAction("(none)").setEnabled(False)
    for p in paths:
        act = menu.addAction(p)
        act.triggered.connect(lambda _=False, q=p: open_path(q))
