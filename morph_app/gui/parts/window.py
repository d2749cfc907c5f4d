"""A window around the parts view, with a File menu: open and save the pairing as a project.

:class:`PartsWindow` holds one :class:`~morph_app.gui.parts.view.PartsView`. File ▸ Save
writes a project file (``.morph.json``, format 2) whose ``"shapes"`` keep both shapes'
parts (with their reference parameters), which are holes, the pins and the part landmarks;
File ▸ Open reads one back (or two drawings) into a new view. Saves are atomic
(:func:`~morph_app.io.project.save_project`). The window's title marks unsaved pins
and landmarks with ``*``; closing it with unsaved work asks first (unless ``no_prompts``).
Unsaved work is autosaved every ``AUTOSAVE_MS`` beside its project (``.NAME.autosave``, or
``untitled-parts.morph.json.autosave`` in the state folder); opening a project whose
autosave is newer offers to recover it; a save or a deliberate close removes the autosaves.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QTimer
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QFileDialog, QMainWindow, QMessageBox

from ...core.errors import InputError
from ...core.options import SolveOptions
from ...io.project import (
    PROJECT_SUFFIX,
    Project,
    load_project,
    recovery_available,
    recovery_path,
    save_autosave,
    save_project,
)
from ..common import dialogs
from ..files import AUTOSAVE_MS
from .view import PartsView

__all__ = ["PartsWindow", "OPEN_FILTER", "SAVE_FILTER", "shape_settings", "open_parts_window",
           "parts_window_for_project"]

# the project settings match_shapes takes (a project may carry the main window's own too)
_SHAPE_SETTINGS = frozenset(SolveOptions.names()) | {"placement_weight", "unmatched_cost",
                                                    "screen_samples"}

OPEN_FILTER = "Projects and drawings (*.morph.json *.svg);;All files (*)"
SAVE_FILTER = "morph_app project (*.morph.json)"


class PartsWindow(QMainWindow):
    """Two shapes of several parts, their pairing, and File ▸ Open / Save / Export.

    Parameters
    ----------
    view : PartsView
        The pairing shown (the window takes it over).
    file_path : str, optional
        The project it was opened from (File ▸ Save writes there).
    name : str
        The project's display name (kept when saved).
    """

    def __init__(self, view: PartsView, file_path: str | None = None, name: str = "",
                 parent=None):
        super().__init__(parent)
        self.view: PartsView = view
        self.file_path: str | None = file_path
        self.name = name
        self.caption = "untitled"  # the title without a project file (two drawings' names)
        self.no_prompts = False
        self.last_error: str | None = None
        self._saved: tuple | None = self._work(view)
        self._autosaves: set = set()  # autosave files this window wrote (it may remove them)
        self._build_menu()
        self._set_view(view)
        self.autosave_timer = QTimer(self)
        self.autosave_timer.setInterval(AUTOSAVE_MS)
        self.autosave_timer.timeout.connect(self.autosave)
        self.autosave_timer.start()

    # -- the view ----------------------------------------------------------------------------
    @property
    def result(self):
        """The view's current pairing (:class:`~morph_app.core.parts.ShapeMatch` or None)."""
        return self.view.result

    @property
    def modified(self) -> bool:
        """Whether the pins or part landmarks differ from the ones last saved or opened."""
        return self._work(self.view) != self._saved

    @staticmethod
    def _work(view: PartsView) -> tuple:
        return (list(view.pins), view.part_landmarks())

    def _set_view(self, view: PartsView) -> None:
        old = self.centralWidget()
        self.view = view
        self.setCentralWidget(view)
        view.pinsChanged.connect(self._update_title)
        if old is not None and old is not view:
            old.close()
            old.deleteLater()
        self._saved = self._work(view)
        self._update_title()

    def _update_title(self) -> None:
        where = Path(self.file_path).name if self.file_path else self.caption
        self.setWindowTitle(f"morph-app — {where}{' *' if self.modified else ''} (parts)")

    def _build_menu(self) -> None:
        menu = self.menuBar().addMenu("&File")
        self.open_action = _action("&Open…", self, QKeySequence.StandardKey.Open)
        self.open_action.triggered.connect(self.open_dialog)
        self.save_action = _action("&Save", self, QKeySequence.StandardKey.Save)
        self.save_action.triggered.connect(self.save)
        self.save_as_action = _action("Save &As…", self, QKeySequence.StandardKey.SaveAs)
        self.save_as_action.triggered.connect(self.save_as_dialog)
        self.export_action = QAction("&Export…", self)
        self.export_action.triggered.connect(lambda: self.view._ask_export())
        close = _action("&Close", self, QKeySequence.StandardKey.Close)
        close.triggered.connect(self.close)
        for action in (self.open_action, self.save_action, self.save_as_action):
            menu.addAction(action)
        menu.addSeparator()
        menu.addAction(self.export_action)
        menu.addSeparator()
        menu.addAction(close)

    # -- files -------------------------------------------------------------------------------
    def project(self) -> Project:
        """The window's work as a project: the shapes, pins, part landmarks and settings."""
        settings = {k: v for k, v in self.view.settings.items()
                    if v is None or isinstance(v, str | bool | int | float)}
        return Project(shapes=self.view.shapes(), settings=settings, name=self.name)

    def save(self) -> bool:
        """File ▸ Save: to the file it came from, else ask for a name."""
        if not self.file_path:
            return self.save_as_dialog()
        return self.save_to(self.file_path)

    def save_as_dialog(self) -> bool:
        path, _ = QFileDialog.getSaveFileName(self, "Save the parts project",
                                              self.file_path or "", SAVE_FILTER)
        return bool(path) and self.save_to(path)

    def save_to(self, path) -> bool:
        """Write the project to ``path`` (``.morph.json`` added when missing), atomically."""
        path = str(path)
        if not path.lower().endswith(PROJECT_SUFFIX):
            path += PROJECT_SUFFIX
        try:
            save_project(path, self.project())
        except InputError as exc:
            self.show_error("Cannot save", str(exc))
            return False
        except OSError as exc:
            self.show_error("Cannot save", f"{path}: {exc.strerror or exc}")
            return False
        self.file_path = path
        self._saved = self._work(self.view)
        self._autosaves.add(recovery_path(path))  # the saved file's own is out of date now
        self.remove_autosaves()
        self._update_title()
        self.statusBar().showMessage(f"saved {path}", 5000)
        return True

    def open_dialog(self) -> bool:
        paths, _ = QFileDialog.getOpenFileNames(self, "Open a parts project or two drawings",
                                                "", OPEN_FILTER)
        return bool(paths) and self.open_paths(paths)

    def open_paths(self, paths) -> bool:
        """A project with shapes of several parts, or two drawings, replaces the view."""
        paths = [str(p) for p in paths]
        if not self.maybe_save():
            return False
        try:
            view, path, name, recovered = _view_for(paths, self.view.settings, self.ask)
        except InputError as exc:
            self.show_error("Cannot open", str(exc))
            return False
        self.remove_autosaves()  # asked about (maybe_save): what was unsaved is let go
        self.file_path, self.name = path, name
        if len(paths) == 2:
            self.caption = " → ".join(Path(p).name for p in paths)
        self._set_view(view)
        if recovered:
            self._autosaves.add(recovery_path(path))
            self.mark_recovered()
        self.statusBar().showMessage(("recovered the autosaved work of " if recovered
                                      else "opened ")
                                     + ", ".join(Path(p).name for p in paths), 5000)
        return True

    def open_project(self, path) -> bool:
        return self.open_paths([path])

    # -- autosave ----------------------------------------------------------------------------
    def recovery_target(self) -> Path:
        """Where this window's unsaved work is autosaved."""
        return recovery_path(self.file_path, untitled="untitled-parts")

    def autosave(self) -> Path | None:
        """Write the unsaved work to :meth:`recovery_target` (owner-only, atomic); None
        when there is nothing unsaved or the write failed (said in the status bar)."""
        if not self.modified:
            return None
        try:
            target = self.recovery_target()
            save_autosave(target, self.project())
        except (InputError, OSError) as exc:
            self.statusBar().showMessage(f"autosave failed: {exc}", 10_000)
            return None
        self._autosaves.add(target)
        return target

    def remove_autosaves(self) -> None:
        """Remove the autosaves this window wrote (after a save or a deliberate close)."""
        for path in list(self._autosaves):
            try:
                Path(path).unlink(missing_ok=True)
            except OSError:
                continue
            self._autosaves.discard(path)

    def ask(self, question: str) -> bool:
        """A yes/no question (``no_prompts``: no)."""
        if self.no_prompts:
            return False
        answer = QMessageBox.question(self, "morph-app", question)
        return answer == QMessageBox.StandardButton.Yes

    def mark_recovered(self) -> None:
        """The view holds recovered work: unsaved until saved."""
        self._saved = None
        self._update_title()

    # -- questions ---------------------------------------------------------------------------
    def show_error(self, title: str, message: str) -> None:
        self.last_error = message
        self.statusBar().showMessage(message, 10_000)
        if not self.no_prompts:
            QMessageBox.warning(self, title, message)

    def ask_unsaved(self) -> str:
        """'save', 'discard' or 'cancel' (``no_prompts``: discard)."""
        if self.no_prompts:
            return "discard"
        buttons = (QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Discard
                   | QMessageBox.StandardButton.Cancel)
        answer = QMessageBox.question(self, "Unsaved pairing",
                                      "The pairing has unsaved changes. Save them?", buttons)
        return {QMessageBox.StandardButton.Save: "save",
                QMessageBox.StandardButton.Discard: "discard"}.get(answer, "cancel")

    def maybe_save(self) -> bool:
        """Ask about unsaved pins; False if the user cancelled."""
        if not self.modified:
            return True
        answer = self.ask_unsaved()
        if answer == "cancel":
            return False
        return self.save() if answer == "save" else True

    def closeEvent(self, event):  # noqa: N802 (Qt's name)
        if not self.maybe_save():
            event.ignore()
            return
        # saved or discarded on purpose: no crash to recover from
        self.autosave_timer.stop()
        self.remove_autosaves()
        self.view.close()
        super().closeEvent(event)


def _action(text: str, parent, shortcut: QKeySequence.StandardKey) -> QAction:
    action = QAction(text, parent)
    action.setShortcut(shortcut)
    return action


def _ask_yes_no(question: str) -> bool:
    return dialogs.ask_yes_no(None, question)


def open_parts_window(files, ask=_ask_yes_no, **settings):
    """A :class:`PartsWindow` on two drawings when either file
    has several parts (``morph-app b.svg 8.svg``), or on a project file that keeps shapes of
    several parts; else None (the main window opens them as curves or a project, and
    reports a bad file itself). ``ask`` (a yes/no question, None: never ask) is offered a
    project's newer autosave."""
    from ...io.shape_files import load_shape

    files = [str(f) for f in files]
    if len(files) == 1 and files[0].lower().endswith(PROJECT_SUFFIX):
        try:
            project = load_project(files[0])
        except InputError:
            return None
        if project.shapes is None:
            return None
        return parts_window_for_project(project, files[0], ask=ask, **settings)
    if len(files) != 2 or not any(f.lower().endswith(".svg") for f in files):
        return None
    try:
        shapes = [load_shape(f) for f in files]
    except InputError:
        return None
    if all(len(s) == 1 for s in shapes):
        return None
    view = PartsView(shapes[0].parts, shapes[1].parts, source_holes=shapes[0].holes,
                     target_holes=shapes[1].holes, source_elements=shapes[0].elements,
                     target_elements=shapes[1].elements, **settings)
    win = PartsWindow(view)
    win.caption = f"{files[0]} → {files[1]}"
    win._update_title()
    win.resize(1100, 600)
    return win


def parts_window_for_project(project, path: str | None = None, ask=None, **settings):
    """A :class:`PartsWindow` on a project's shapes (its settings that ``match_shapes``
    takes override ``settings``). With ``ask`` (a yes/no question), a newer autosave of
    ``path`` is offered and, taken, opened instead (as unsaved work)."""
    recovered = _recovered(path, ask)
    if recovered is not None:
        project = recovered
    view = PartsView.from_shapes(project.shapes, **{**settings,
                                                    **shape_settings(project.settings)})
    win = PartsWindow(view, file_path=path, name=project.name)
    if recovered is not None:
        win._autosaves.add(recovery_path(path))
        win.mark_recovered()
    win.resize(1100, 600)
    return win


def _recovered(path, ask) -> Project | None:
    """The autosave of ``path`` when it is newer and ``ask`` says to take it, else None."""
    if path is None or ask is None:
        return None
    autosave = recovery_available(path)
    if autosave is None:
        return None
    if not ask(f"{Path(path).name} has autosaved work newer than the file (the parts "
               "window closed without saving). Recover it?"):
        return None
    try:
        project = load_project(autosave)
    except InputError:
        return None
    return project if project.shapes is not None else None


def shape_settings(settings: dict) -> dict:
    """The settings of a project that :func:`~morph_app.core.parts.match_shapes` takes."""
    return {k: v for k, v in settings.items() if k in _SHAPE_SETTINGS}


def _view_for(paths, settings: dict, ask=None):
    """``(PartsView, project path or None, name, recovered)`` for a project with shapes
    (solved with its settings; a newer autosave offered through ``ask``) or two drawings
    (with ``settings``); InputError for anything else."""
    from ...io.shape_files import load_shape

    if len(paths) == 1 and paths[0].lower().endswith(PROJECT_SUFFIX):
        project = load_project(paths[0])
        if project.shapes is None:
            raise InputError(f"{paths[0]}: this project holds two curves, not shapes of "
                             "several parts; open it in the main window")
        recovered = _recovered(paths[0], ask)
        if recovered is not None:
            project = recovered
        # a project's work is solved with its own settings, not the previous window's
        view = PartsView.from_shapes(project.shapes, **shape_settings(project.settings))
        return view, paths[0], project.name, recovered is not None
    if len(paths) == 2:
        shapes = [load_shape(p) for p in paths]
        view = PartsView(shapes[0].parts, shapes[1].parts,
                         source_holes=shapes[0].holes, target_holes=shapes[1].holes,
                         source_elements=shapes[0].elements,
                         target_elements=shapes[1].elements, **settings)
        return view, None, "", False
    raise InputError("open one project of shapes of several parts, or two drawings "
                     f"(got {len(paths)} files)")
