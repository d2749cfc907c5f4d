"""The questions and file choosers the main window shows (each a small function).

Kept apart so the window stays wiring, and so tests can replace the window's
``ask`` / ``ask_unsaved`` / ``offer_recovery_choice`` without touching Qt dialogs.
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QFileDialog, QMessageBox, QWidget

from ...core.errors import InputError
from ...model.recovery import RecoveryChoice, RecoveryOffer

__all__ = ["error_box", "export_to_chosen_file", "ask_yes_no", "ask_unsaved", "ask_recovery",
           "choose_open_paths", "choose_curve", "choose_save_curve", "choose_save_project"]

CURVE_FILTER = "Curves (*.csv *.txt *.npy *.json *.svg);;All files (*)"
PROJECT_FILTER = "morph_app projects (*.morph.json);;All files (*)"
OPEN_FILTER = ("Projects, curves and BVH clips "
               "(*.morph.json *.csv *.txt *.npy *.json *.svg *.bvh);;"
               "All files (*)")


def error_box(parent: QWidget, title: str, message: str) -> QMessageBox:
    """A window-modal warning that does not block the caller."""
    box = QMessageBox(QMessageBox.Icon.Warning, title, message, QMessageBox.StandardButton.Ok,
                      parent)
    box.setObjectName("error_dialog")
    box.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
    box.open()
    return box


def export_to_chosen_file(parent: QWidget, title: str, default_name: str, filters: str,
                          export, status) -> None:
    """Ask for a file name, then ``export(name)`` (replacing: the dialog asked); a mistake
    in the choice is a warning, the files written a line in the label ``status``."""
    name, _ = QFileDialog.getSaveFileName(parent, title, default_name, filters)
    if not name:
        return
    try:
        written = export(name)
    except InputError as exc:
        QMessageBox.warning(parent, "Export", str(exc))
        return
    status.setText(f"wrote {len(written)} file(s) to {name}")


def ask_yes_no(parent: QWidget | None, question: str) -> bool:
    ans = QMessageBox.question(parent, "morph-app", question)
    return ans == QMessageBox.StandardButton.Yes


def ask_unsaved(parent: QWidget) -> str:
    """"save", "discard" or "cancel"."""
    b = QMessageBox.StandardButton
    ans = QMessageBox.question(parent, "Unsaved changes",
                               "The project has unsaved changes. Save them first?",
                               b.Save | b.Discard | b.Cancel, b.Save)
    return {b.Save: "save", b.Discard: "discard"}.get(ans, "cancel")


def ask_recovery(parent: QWidget, offer: RecoveryOffer) -> RecoveryChoice:
    """Recover the autosave, open the saved version, or cancel (both times shown)."""
    box = QMessageBox(QMessageBox.Icon.Question, "Recover autosaved work?", offer.question,
                      QMessageBox.StandardButton.Cancel, parent)
    recover = box.addButton("Recover autosave", QMessageBox.ButtonRole.AcceptRole)
    saved = box.addButton("Open saved version", QMessageBox.ButtonRole.DestructiveRole)
    box.setDefaultButton(recover)
    box.exec()
    clicked = box.clickedButton()
    if clicked is recover:
        return RecoveryChoice.RECOVER
    return RecoveryChoice.SAVED if clicked is saved else RecoveryChoice.CANCEL


def choose_open_paths(parent: QWidget) -> list[str]:
    paths, _ = QFileDialog.getOpenFileNames(parent, "Open project or curves", "", OPEN_FILTER)
    return list(paths)


def choose_curve(parent: QWidget, role: str) -> str:
    path, _ = QFileDialog.getOpenFileName(parent, f"Open {role} curve", "", CURVE_FILTER)
    return path


def choose_save_curve(parent: QWidget, role: str) -> str:
    path, _ = QFileDialog.getSaveFileName(parent, f"Save {role} curve", "", CURVE_FILTER)
    return path


def choose_save_project(parent: QWidget, current: str | None) -> str:
    """A project path; the dialog itself asks before replacing an existing file."""
    path, _ = QFileDialog.getSaveFileName(parent, "Save project", current or "",
                                          PROJECT_FILTER)
    return path
