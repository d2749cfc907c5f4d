"""Files and recovery: open, save, recent files, autosave and the crash-recovery offer.

:class:`FilesController` owns no widgets. It asks its ``host`` (the main window) the
questions — ``ask(question)``, ``ask_unsaved()``, ``offer_recovery_choice(offer)`` and
``show_error(title, message)`` are looked up at call time, so tests replace them on the
window — and tells it what happened through signals.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

from PySide6.QtCore import QObject, QSettings, QTimer, Signal
from PySide6.QtGui import QUndoStack

from ..core.errors import InputError
from ..io.project import PROJECT_SUFFIX
from ..model.curves import edits
from ..model.curves.document import Document
from ..model.recovery import RecoveryChoice, RecoveryOffer, find_recovery
from .curves.commands import push_edit

__all__ = ["FilesController", "settings_store", "AUTOSAVE_MS", "MAX_RECENT", "is_project"]

AUTOSAVE_MS = 30_000
MAX_RECENT = 8


def settings_store() -> QSettings:
    """The app's QSettings; with ``MORPH_APP_NO_SETTINGS=1`` a throwaway INI file."""
    if os.environ.get("MORPH_APP_NO_SETTINGS") == "1":
        folder = tempfile.mkdtemp(prefix="morph_app_settings_")
        return QSettings(os.path.join(folder, "settings.ini"), QSettings.Format.IniFormat)
    return QSettings("morph_app", "morph-app")


def is_project(path) -> bool:
    return str(path).lower().endswith(PROJECT_SUFFIX)


class FilesController(QObject):
    """Opening, saving, recent files, autosave and recovery for one document.

    Signals
    -------
    sigAboutToLoad() : a project replaces the document (stop solving, clear the views).
    sigLoaded() : a project or curves were loaded (fit the views).
    sigRecentChanged() : the recent-files list changed.
    sigStatus(str) : a line for the status bar.
    """

    sigAboutToLoad = Signal()
    sigLoaded = Signal()
    sigRecentChanged = Signal()
    sigStatus = Signal(str)

    def __init__(self, doc: Document, undo_stack: QUndoStack, settings: QSettings, host,
                 parent: QObject | None = None):
        super().__init__(parent)
        self.doc, self.undo_stack, self.settings, self.host = doc, undo_stack, settings, host
        # autosave files this session may delete: the ones it wrote and the ones offered
        self._owned: set[Path] = set()
        self.autosave_timer = QTimer(self)
        self.autosave_timer.setInterval(AUTOSAVE_MS)
        self.autosave_timer.timeout.connect(self.autosave)
        self.autosave_timer.start()

    @property
    def modified(self) -> bool:
        return not self.undo_stack.isClean()

    # -- opening ----------------------------------------------------------------------
    def open_paths(self, paths, role: str | None = None, current_role: str = "source") -> bool:
        """Open a project or one/two curve files (command line, drag-and-drop, menus)."""
        paths = [str(p) for p in paths]
        if not paths:
            return False
        projects = [p for p in paths if is_project(p)]
        if projects:
            if len(paths) > 1:
                self.host.show_error("Cannot open", "open one project file at a time "
                                     "(or up to two curve files)")
                return False
            return self.open_project(projects[0])
        if len(paths) > 2:
            self.host.show_error("Cannot open", f"{len(paths)} curve files given: open one "
                                 "curve, or two (source and target)")
            return False
        from ..io import load_curve

        try:
            curves = [load_curve(p) for p in paths]
        except InputError as exc:
            self.host.show_error("Cannot open curve", str(exc))
            return False
        if len(curves) == 2:
            roles = ["source", "target"]
        elif role is not None:
            roles = [role]
        elif self.doc.source is None:
            roles = ["source"]
        elif self.doc.target is None:
            roles = ["target"]
        else:
            roles = [current_role]
        self.undo_stack.beginMacro("Open curves")
        try:
            for r, c, p in zip(roles, curves, paths, strict=True):
                push_edit(self.undo_stack, self.doc,
                          edits.set_curve(self.doc, r, c, f"Open {Path(p).name} as {r}"))
        finally:
            self.undo_stack.endMacro()
        self.sigLoaded.emit()
        for p in paths:
            self.add_recent(p)
        self.sigStatus.emit(f"opened {', '.join(Path(p).name for p in paths)}")
        return True

    def maybe_save(self) -> bool:
        """Ask about unsaved changes; False if the user cancelled."""
        if not self.modified:
            return True
        ans = self.host.ask_unsaved()
        if ans == "cancel":
            return False
        if ans == "save":
            return self.save()
        return True

    def _read_project(self, path, title: str) -> dict | None:
        """The document changes a project file asks for, or None after an error dialog."""
        from ..io import load_project

        try:
            return self.doc.project_changes(load_project(path))
        except InputError as exc:
            self.host.show_error(title, str(exc))
        return None

    def open_project(self, path, *, as_untitled: bool = False) -> bool:
        """Open a project file; a newer autosave of it is offered first.

        A project that keeps shapes of several parts opens in a parts window instead
        (the host's ``open_parts_project(project, path)``); the document stays as it is.
        """
        parts = None if as_untitled else self._open_parts_project(path)
        if parts is not None:
            return parts
        if not self.maybe_save():
            return False
        path = str(path)
        source, recovered = path, None
        if not as_untitled:
            offer = self._recovery_offer(path)
            if offer is not None and not self.host.no_prompts:
                choice = RecoveryChoice(self.host.offer_recovery_choice(offer))
                if choice is RecoveryChoice.CANCEL:
                    self.sigStatus.emit(f"did not open {Path(path).name}")
                    return False
                self._owned.add(offer.autosave)  # offered: now ours to delete
                if choice is RecoveryChoice.RECOVER:
                    source, recovered = str(offer.autosave), offer.autosave
                else:
                    self._remove(offer.autosave)
        changes = self._read_project(source, "Cannot open project")
        if changes is None:
            return False
        self._load(changes, None if as_untitled else path, unsaved=recovered is not None)
        if not as_untitled:
            self.add_recent(path)
        self.sigStatus.emit(f"recovered the autosaved work of {Path(path).name}" if recovered
                            else f"opened {Path(path).name}")
        return True

    def _open_parts_project(self, path) -> bool | None:
        """True/False when ``path`` is a project of shapes of several parts (opened, or
        refused by the host), None for any other project (or an unreadable one: the
        ordinary path reports it)."""
        opener = getattr(self.host, "open_parts_project", None)
        if opener is None:
            return None
        from ..io import load_project

        try:
            project = load_project(path)
        except InputError:
            return None
        if project.shapes is None:
            return None
        ok = bool(opener(project, str(path)))
        if ok:
            self.add_recent(path)
            self.sigStatus.emit(f"opened {Path(path).name} in a parts window")
        return ok

    def _recovery_offer(self, path) -> RecoveryOffer | None:
        try:
            return find_recovery(path)
        except OSError as exc:
            self.sigStatus.emit(f"could not look for an autosave: {exc.strerror or exc}")
            return None

    def _load(self, changes: dict, file_path: str | None, unsaved: bool = False) -> None:
        self.sigAboutToLoad.emit()
        self.doc.set_output(None)
        self.doc.apply(changes)
        self.undo_stack.clear()
        self.doc.set_file_path(file_path)
        self.undo_stack.setClean()
        if unsaved:  # recovered work is unsaved work: mark it so
            self.undo_stack.resetClean()
        self.sigLoaded.emit()

    def new_document(self) -> bool:
        """An empty, untitled document with default settings; False if the user cancelled.

        Not an undoable edit: like opening a file, it starts a new history.
        """
        if not self.maybe_save():
            return False
        from ..animation.timing import Timing
        from ..core.options import SolveOptions
        from ..model.curves.key_chain import KeyChain

        self._load({"source": None, "target": None, "landmarks": (),
                    "settings": SolveOptions(), "timing": Timing(), "chain": KeyChain()}, None)
        self.sigStatus.emit("new document")
        return True

    def open_example(self, name: str) -> bool:
        if not self.maybe_save():
            return False
        from ..examples import example_path

        try:
            path = example_path(name)
        except InputError as exc:
            self.host.show_error("Unknown example", str(exc))
            return False
        self.undo_stack.setClean()  # already asked; opening it must not ask again
        return self.open_project(str(path), as_untitled=True)

    def offer_untitled_recovery(self) -> bool:
        """At start: restore the untitled project's autosave if the user wants it."""
        try:
            offer = find_recovery(None)
        except OSError:
            return False  # no state folder: nothing was autosaved there
        if offer is None or self.host.no_prompts:
            return False
        self._owned.add(offer.autosave)
        if not self.host.ask(offer.question):
            return False
        changes = self._read_project(offer.autosave, "Cannot restore")
        if changes is None:
            return False
        self._load(changes, None, unsaved=True)
        return True

    # -- saving -----------------------------------------------------------------------
    def save(self) -> bool:
        if not self.doc.file_path:
            return self.host.save_as_dialog()
        return self.save_to(self.doc.file_path)

    def save_to(self, path, *, confirm_overwrite: bool = False) -> bool:
        """Save the project to ``path`` (atomic); asks first if it would replace a file."""
        path = str(path)
        if not is_project(path):
            path += PROJECT_SUFFIX
        if confirm_overwrite and Path(path).exists() and path != self.doc.file_path:
            if not self.host.ask(f"{path} exists. Replace it?"):
                return False
        from ..io import recovery_path, save_project

        try:
            save_project(path, self.doc.to_project())
        except InputError as exc:
            self.host.show_error("Cannot save", str(exc))
            return False
        except OSError as exc:
            self.host.show_error("Cannot save", f"{path}: {exc.strerror or exc}")
            return False
        self.doc.set_file_path(path)
        self.undo_stack.setClean()
        # saved: this session's autosaves and the saved file's own are out of date
        self._owned.add(recovery_path(path))
        self.remove_owned()
        self.add_recent(path)
        self.sigStatus.emit(f"saved {path}")
        return True

    def save_curve(self, path, role: str) -> bool:
        """Write the ``role`` curve to a curve file (its format follows the suffix)."""
        from ..io import save_curve

        try:
            curve = self.doc.curve(role)
            if curve is None:
                raise InputError(f"there is no {role} curve to save")
            save_curve(path, curve)
        except (InputError, OSError) as exc:
            self.host.show_error("Cannot save curve", str(exc))
            return False
        self.sigStatus.emit(f"saved the {role} curve to {path}")
        return True

    # -- autosave ---------------------------------------------------------------------
    def recovery_target(self) -> Path | None:
        from ..io import recovery_path

        try:
            return recovery_path(self.doc.file_path)
        except OSError as exc:
            self.sigStatus.emit(f"autosave unavailable: {exc.strerror or exc}")
            return None

    def autosave(self) -> Path | None:
        """Write the recovery file if there are unsaved changes (every 30 s)."""
        if not self.modified:
            return None
        target = self.recovery_target()
        if target is None:
            return None
        from ..io import save_autosave

        try:
            save_autosave(target, self.doc.to_project())
        except (InputError, OSError) as exc:
            self.sigStatus.emit(f"autosave failed: {exc}")
            return None
        self._owned.add(target)
        return target

    def _remove(self, path: Path) -> None:
        try:
            Path(path).unlink(missing_ok=True)
        except OSError as exc:
            self.sigStatus.emit(f"could not remove the autosave {path}: {exc.strerror}")
        self._owned.discard(Path(path))

    def remove_owned(self) -> None:
        """Delete the autosaves this session wrote or offered (after a save or a clean quit)."""
        for p in list(self._owned):
            self._remove(p)

    def shutdown(self) -> None:
        """A clean quit (the user saved or discarded on purpose): no crash to recover from."""
        self.autosave_timer.stop()
        self.remove_owned()

    # -- recent files -----------------------------------------------------------------
    def recent_files(self) -> list[str]:
        v: Any = self.settings.value("recent", [])
        if isinstance(v, str):
            v = [v]
        return [str(p) for p in (v or [])]

    def add_recent(self, path) -> None:
        p = str(Path(path).resolve())
        items = [q for q in self.recent_files() if q != p]
        self.settings.setValue("recent", [p, *items][:MAX_RECENT])
        self.sigRecentChanged.emit()
