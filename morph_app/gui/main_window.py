"""The main window: canvas, morph view, side panels, menus, files, autosave.

It wires the pieces and owns no shape state: the :class:`Document` is the model, the
``QUndoStack`` records every edit, the :class:`SolveController` solves in the background.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from PySide6.QtCore import QByteArray, QSettings, Qt, QTimer, Signal
from PySide6.QtGui import QAction, QKeySequence, QUndoStack
from PySide6.QtWidgets import (
    QDockWidget,
    QFileDialog,
    QLabel,
    QMainWindow,
    QMessageBox,
    QSplitter,
    QTabWidget,
)

from ..core.errors import InputError
from . import edits
from .canvas import CanvasWidget
from .commands import push_edit
from .convergence_plot import ConvergencePlot
from .document import Document, SolveOutput
from .export_dialog import ExportDialog
from .landmark_list import LandmarkList
from .morph_view import MorphView
from .solver_panel import SolverPanel
from .style import configure_pyqtgraph
from .warp_plot import WarpPlot
from .worker import SolveController

__all__ = ["MainWindow", "settings_store", "AUTOSAVE_MS"]

AUTOSAVE_MS = 30_000
DRAG_PREVIEW_SAMPLES = 80  # solver grid while a drag is in progress (see worker.py)
MAX_RECENT = 8
_PROJECT_SUFFIX = ".morph.json"
_CURVE_FILTER = "Curves (*.csv *.txt *.npy *.json *.svg);;All files (*)"
_PROJECT_FILTER = "morph_app projects (*.morph.json);;All files (*)"


def settings_store() -> QSettings:
    """The app's QSettings; with ``MORPH_APP_NO_SETTINGS=1`` a throwaway INI file."""
    if os.environ.get("MORPH_APP_NO_SETTINGS") == "1":
        folder = tempfile.mkdtemp(prefix="morph_app_settings_")
        return QSettings(os.path.join(folder, "settings.ini"), QSettings.Format.IniFormat)
    return QSettings("morph_app", "morph-app")


def _is_project(path: str) -> bool:
    return str(path).lower().endswith(_PROJECT_SUFFIX)


class MainWindow(QMainWindow):
    """The morph-app window.

    Signals
    -------
    sigSolved(object) : a result was shown (a :class:`SolveOutput`).
    sigSolveFailed(str) : the newest solve failed, with the message shown.
    """

    sigSolved = Signal(object)
    sigSolveFailed = Signal(str)

    def __init__(self, solve_fn=None, settings: QSettings | None = None):
        super().__init__()
        configure_pyqtgraph()
        self.doc = Document()
        self.undo_stack = QUndoStack(self)
        self.settings = settings if settings is not None else settings_store()
        self.controller = SolveController(**({"solve_fn": solve_fn} if solve_fn else {}),
                                          parent=self)
        self.controller.preview_samples = DRAG_PREVIEW_SAMPLES
        self.last_error: str | None = None
        self._explicit_solve = False
        self._closing = False
        self._recovery_file: Path | None = None
        self.no_prompts = False  # --screenshot: never block on a question

        self.canvas = CanvasWidget(self.doc, self.push)
        self.morph_view = MorphView(self.doc)
        self.solver_panel = SolverPanel(self.doc, self.push)
        self.landmark_list = LandmarkList(self.doc, self.push)
        self.warp_plot = WarpPlot(self.doc)
        self.convergence = ConvergencePlot()

        self.splitter = QSplitter(Qt.Orientation.Horizontal)
        self.splitter.addWidget(self.canvas)
        self.splitter.addWidget(self.morph_view)
        self.splitter.setSizes([500, 500])
        self.tabs = QTabWidget()
        self.tabs.addTab(self.splitter, "Curves")
        self.motion_panel = self._make_motion_panel()
        self.setCentralWidget(self.tabs)
        self.setDockNestingEnabled(True)
        self.docks = {}
        for name, widget, area in (
                ("Solver", self.solver_panel, Qt.DockWidgetArea.RightDockWidgetArea),
                ("Landmarks", self.landmark_list, Qt.DockWidgetArea.BottomDockWidgetArea),
                ("Warp", self.warp_plot, Qt.DockWidgetArea.BottomDockWidgetArea),
                ("Convergence", self.convergence, Qt.DockWidgetArea.BottomDockWidgetArea)):
            dock = QDockWidget(name, self)
            dock.setObjectName(f"dock_{name}")
            dock.setWidget(widget)
            self.addDockWidget(area, dock)
            self.docks[name] = dock
        self.splitDockWidget(self.docks["Landmarks"], self.docks["Warp"],
                             Qt.Orientation.Horizontal)
        self.splitDockWidget(self.docks["Warp"], self.docks["Convergence"],
                             Qt.Orientation.Horizontal)
        self.resizeDocks([self.docks["Landmarks"], self.docks["Warp"],
                          self.docks["Convergence"]], [330, 420, 330], Qt.Orientation.Horizontal)
        self._docks_shown: dict[str, bool] = {}
        self.tabs.currentChanged.connect(self._on_tab_changed)
        self.resizeDocks([self.docks["Warp"]], [190], Qt.Orientation.Vertical)
        self.resizeDocks([self.docks["Solver"]], [290], Qt.Orientation.Horizontal)

        self.result_label = QLabel("no result yet")
        self.statusBar().addPermanentWidget(self.result_label)
        self.setAcceptDrops(True)
        self._make_menus()

        # auto re-solve: a throttle (not a debounce), so dragging keeps producing results
        self._solve_timer = QTimer(self)
        self._solve_timer.setSingleShot(True)
        self._solve_timer.setInterval(12)
        self._solve_timer.timeout.connect(self._auto_solve)
        self.doc.events.changed.connect(self._on_doc_changed)
        self.doc.events.file_path.connect(lambda _p: self._update_title())
        # bound methods, not lambdas: Qt drops them when the window is destroyed
        self.undo_stack.cleanChanged.connect(self._update_title)
        for sig in (self.canvas.sigMessage, self.landmark_list.sigMessage,
                    self.solver_panel.sigMessage):
            sig.connect(self.status)
        self.canvas.dispatcher.on_finish.append(self._on_drag_finished)
        self.solver_panel.lam_slider.sliderReleased.connect(self._on_drag_finished)
        self.solver_panel.sigSolve.connect(self.solve)
        self.solver_panel.sigCancel.connect(self.cancel_solve)
        c = self.controller
        c.sigBusy.connect(self.solver_panel.set_busy)
        c.sigStarted.connect(self.convergence.clear)
        c.sigSteps.connect(self.convergence.add_points)
        c.sigProgress.connect(self._on_progress)
        c.sigResult.connect(self._on_result)
        c.sigFailed.connect(self._on_failed)
        c.sigCancelled.connect(self._on_cancelled)

        self.autosave_timer = QTimer(self)
        self.autosave_timer.setInterval(AUTOSAVE_MS)
        self.autosave_timer.timeout.connect(self.autosave)
        self.autosave_timer.start()

        self.resize(1280, 800)
        geo = self.settings.value("window/geometry")
        if isinstance(geo, QByteArray | bytes):
            self.restoreGeometry(QByteArray(geo))
        state = self.settings.value("window/state")
        if isinstance(state, QByteArray | bytes):
            self.restoreState(QByteArray(state))
        self._update_title()
        self.status("Draw a source curve (D), a target (select Target, D), add landmarks (L)")

    # -- pieces ---------------------------------------------------------------------------
    def _on_tab_changed(self, index: int) -> None:
        """The curve docks belong to the Curves mode: hide them in Motion mode, then restore."""
        motion = self.motion_panel is not None and self.tabs.widget(index) is self.motion_panel
        if motion:
            self._docks_shown = {n: d.isVisible() for n, d in self.docks.items()}
            for d in self.docks.values():
                d.hide()
        else:
            for n, d in self.docks.items():
                d.setVisible(self._docks_shown.get(n, True))

    def _make_motion_panel(self):
        try:
            from .motion_panel import MotionPanel  # the motion engineer's panel, if present
        except ImportError:
            return None
        try:
            panel = MotionPanel()
        except Exception as exc:  # a broken optional panel must not stop the app
            self.statusBar().showMessage(f"motion panel unavailable: {exc}", 8000)
            return None
        self.tabs.addTab(panel, "Motion")
        return panel

    def _action(self, menu, text, slot, shortcut=None, tip=None) -> QAction:
        act = QAction(text, self)
        if shortcut is not None:
            act.setShortcut(shortcut if isinstance(shortcut, QKeySequence)
                            else QKeySequence(shortcut))
        if tip:
            act.setStatusTip(tip)
            act.setToolTip(tip)
        act.triggered.connect(lambda _=False: slot())
        menu.addAction(act)
        return act

    def _make_menus(self) -> None:
        mb = self.menuBar()
        f = mb.addMenu("&File")
        self.act_open = self._action(f, "&Open…", self.open_dialog, QKeySequence.StandardKey.Open,
                                     "Open a project or curve files")
        self._action(f, "Open curve as &source…", lambda: self.open_curve_dialog("source"))
        self._action(f, "Open curve as &target…", lambda: self.open_curve_dialog("target"))
        self.examples_menu = f.addMenu("&Examples")
        from ..examples import list_examples

        for ex in list_examples():
            act = self.examples_menu.addAction(ex.name)
            act.setToolTip(ex.description)
            act.setStatusTip(ex.description)
            act.triggered.connect(lambda _=False, n=ex.name: self.open_example(n))
        self.recent_menu = f.addMenu("&Recent")
        self._rebuild_recent()
        f.addSeparator()
        self.act_save = self._action(f, "&Save", self.save, QKeySequence.StandardKey.Save)
        self._action(f, "Save &as…", self.save_as_dialog, QKeySequence.StandardKey.SaveAs)
        self._action(f, "Save selected &curve…", self.save_curve_dialog)
        self.act_export = self._action(f, "&Export…", self.export_dialog, "Ctrl+E",
                                       "Export the morph as frames, GIF, MP4, SVG or data")
        f.addSeparator()
        self._action(f, "&Quit", self.close, QKeySequence.StandardKey.Quit)

        e = mb.addMenu("&Edit")
        self.act_undo = self.undo_stack.createUndoAction(self, "&Undo")
        self.act_undo.setShortcut(QKeySequence.StandardKey.Undo)
        self.act_redo = self.undo_stack.createRedoAction(self, "&Redo")
        self.act_redo.setShortcuts([QKeySequence(QKeySequence.StandardKey.Redo),
                                    QKeySequence("Ctrl+Y")])
        e.addAction(self.act_undo)
        e.addAction(self.act_redo)
        e.addSeparator()
        self._action(e, "Add &landmark (tool)", lambda: self.canvas.set_tool("landmark"), None,
                     "Click on the source to add a landmark pair (L)")
        self._action(e, "&Delete landmark", self.landmark_list.delete_selected,
                     QKeySequence.StandardKey.Delete)
        self._action(e, "Reverse selected curve", lambda: self.canvas._curve_edit("reverse"))

        s = mb.addMenu("&Solve")
        self.act_solve = self._action(s, "&Solve", self.solve, "F5", "Match the curves now")
        self.act_cancel = self._action(s, "&Cancel", self.cancel_solve, "Esc",
                                       "Stop the running solve")

        v = mb.addMenu("&View")
        self.act_play = self._action(v, "&Play / pause", self.morph_view.toggle_play, "Space")
        self._action(v, "&Fit curves", self.canvas.fit_view, "F")
        self._action(v, "Fit &morph", self.morph_view.fit_view)
        for dock in self.docks.values():
            v.addAction(dock.toggleViewAction())

        h = mb.addMenu("&Help")
        self._action(h, "&Keyboard shortcuts", self._show_shortcuts)

    def _show_shortcuts(self) -> None:
        text = ("Ctrl+O open · Ctrl+S save · Ctrl+Shift+S save as · Ctrl+E export\n"
                "Ctrl+Z undo · Ctrl+Shift+Z / Ctrl+Y redo · Del delete landmark\n"
                "E edit · D draw · P click-draw · L add landmark · M move · R rotate · "
                "S scale · T set start\nF5 solve · Esc cancel · Space play/pause · F fit")
        box = QMessageBox(QMessageBox.Icon.Information, "Keyboard shortcuts", text,
                          QMessageBox.StandardButton.Ok, self)
        box.open()

    # -- messages and questions ----------------------------------------------------------
    def status(self, message: str, ms: int = 6000) -> None:
        self.statusBar().showMessage(message, ms)

    def show_error(self, title: str, message: str) -> None:
        """A dialog that says what was wrong (window-modal, does not block the caller)."""
        self.last_error = message
        self.status(message, 10000)
        if self.no_prompts:
            return
        box = QMessageBox(QMessageBox.Icon.Warning, title, message,
                          QMessageBox.StandardButton.Ok, self)
        box.setObjectName("error_dialog")
        box.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        box.open()

    def ask(self, question: str) -> bool:
        """Yes/no question (tests replace this method)."""
        if self.no_prompts:
            return False
        ans = QMessageBox.question(self, "morph-app", question)
        return ans == QMessageBox.StandardButton.Yes

    def ask_unsaved(self) -> str:
        """"save", "discard" or "cancel" for unsaved changes (tests replace this method)."""
        if self.no_prompts:
            return "discard"
        b = QMessageBox.StandardButton
        ans = QMessageBox.question(self, "Unsaved changes",
                                   "The project has unsaved changes. Save them first?",
                                   b.Save | b.Discard | b.Cancel, b.Save)
        return {b.Save: "save", b.Discard: "discard"}.get(ans, "cancel")

    # -- edits ----------------------------------------------------------------------------
    def push(self, edit: edits.Edit) -> None:
        try:
            push_edit(self.undo_stack, self.doc, edit)
        except InputError as exc:
            self.show_error("Invalid edit", str(exc))

    @property
    def modified(self) -> bool:
        return not self.undo_stack.isClean()

    def _on_progress(self, _rid: int, step: int, energy: float) -> None:
        self.solver_panel.set_progress(step, energy)

    def _on_cancelled(self, _rid: int) -> None:
        self.status("solve cancelled")

    def _update_title(self, *_args) -> None:
        name = Path(self.doc.file_path).name if self.doc.file_path else "untitled"
        self.setWindowTitle(f"morph-app — {name}[*]")
        self.setWindowModified(self.modified)

    # -- solving --------------------------------------------------------------------------
    def _dragging(self) -> bool:
        return self.canvas.dispatcher.busy or self.solver_panel.lam_slider.isSliderDown()

    def _on_doc_changed(self, names: set) -> None:
        if not names & {"source", "target", "landmarks", "settings"}:
            return
        st = self.doc.settings
        if "landmarks" in names and self.doc.landmarks and st.lam == 0.0 \
                and st.landmark_mode == "soft":
            self.status("λ is 0, so soft landmarks have no effect yet: raise λ in the Solver "
                        "panel (or choose hard landmarks)", 8000)
        if names == {"settings"} and not self.doc.settings.auto_solve:
            return
        if self.doc.settings.auto_solve and not self._solve_timer.isActive():
            self._solve_timer.start()

    def _auto_solve(self) -> None:
        if self._closing or not self.doc.settings.auto_solve:
            return
        if self.doc.problem() is not None:
            self.status(self.doc.problem())
            return
        self._submit(supersede=not self._dragging())

    def _on_drag_finished(self) -> None:
        # results during the drag may be coarse previews: finish with the full grid
        if self.controller.previewing and self.doc.settings.auto_solve and not self._closing:
            self._solve_timer.stop()
            self._submit(supersede=True)

    def solve(self) -> int | None:
        """Solve now (the Solve button, F5): supersedes a running solve."""
        why = self.doc.problem()
        if why is not None:
            self.show_error("Cannot solve", why)
            return None
        self._explicit_solve = True
        return self._submit(supersede=True)

    def _submit(self, supersede: bool) -> int | None:
        try:
            req = self.doc.solve_request(with_baseline=True)
        except InputError as exc:
            self.status(str(exc))
            return None
        return self.controller.submit(req, supersede=supersede)

    def cancel_solve(self) -> None:
        if self.controller.busy:
            self.controller.cancel()
        else:
            self.canvas.dispatcher.polyline.cancel()

    def _on_result(self, out: SolveOutput) -> None:
        self.doc.set_output(out)
        r = out.result
        hist = getattr(r, "history", None)
        if hist:
            self.convergence.set_history(hist)
        self.result_label.setText(
            f"E = {r.energy:.5g} (elastic {r.elastic_energy:.5g} + landmark "
            f"{r.landmark_energy:.5g})   distance {r.distance:.4g}   "
            f"{r.method}, {r.seconds * 1000:.0f} ms" + ("   reversed" if r.reversed else ""))
        self._explicit_solve = False
        self.sigSolved.emit(out)

    def _on_failed(self, _rid: int, message: str) -> None:
        # the views keep the last good result; say plainly that it is not the current one
        shown = " (the views show the previous result)" if self.doc.output is not None else ""
        self.result_label.setText(f"solve failed: {message}{shown}")
        if self._explicit_solve:
            self.show_error("Solve failed", message)
        else:
            self.last_error = message
            self.status(message, 10000)
        self._explicit_solve = False
        self.sigSolveFailed.emit(message)

    # -- files ----------------------------------------------------------------------------
    def open_paths(self, paths: list[str], role: str | None = None) -> bool:
        """Open a project or one/two curve files (command line, drag-and-drop, menu)."""
        paths = [str(p) for p in paths]
        if not paths:
            return False
        projects = [p for p in paths if _is_project(p)]
        if projects:
            if len(paths) > 1:
                self.show_error("Cannot open", "open one project file at a time "
                                "(or up to two curve files)")
                return False
            return self.open_project(projects[0])
        if len(paths) > 2:
            self.show_error("Cannot open", f"{len(paths)} curve files given: open one curve, "
                            "or two (source and target)")
            return False
        from ..io import load_curve

        try:
            curves = [load_curve(p) for p in paths]
        except InputError as exc:
            self.show_error("Cannot open curve", str(exc))
            return False
        except Exception as exc:
            self.show_error("Cannot open curve", f"{type(exc).__name__}: {exc}")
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
            roles = [self.canvas.role]
        self.undo_stack.beginMacro("Open curves")
        for r, c, p in zip(roles, curves, paths, strict=True):
            self.push(edits.set_curve(self.doc, r, c, f"Open {Path(p).name} as {r}"))
        self.undo_stack.endMacro()
        self.canvas.fit_view()
        for p in paths:
            self._add_recent(p)
        self.status(f"opened {', '.join(Path(p).name for p in paths)}")
        return True

    def _maybe_save(self) -> bool:
        """Ask about unsaved changes; False if the user cancelled."""
        if not self.modified:
            return True
        ans = self.ask_unsaved()
        if ans == "cancel":
            return False
        if ans == "save":
            return self.save()
        return True

    def _read_project(self, path, title: str):
        """The document changes a project file asks for, or None after an error dialog."""
        from ..io import load_project

        try:
            return self.doc.project_changes(load_project(path))
        except InputError as exc:
            self.show_error(title, str(exc))
        except Exception as exc:  # a bug reading a file must not lose the open work
            self.show_error(title, f"{path}: {type(exc).__name__}: {exc}")
        return None

    def open_project(self, path: str, *, as_untitled: bool = False) -> bool:
        if not self._maybe_save():
            return False
        changes = self._read_project(path, "Cannot open project")
        if changes is None:
            return False
        self._load_changes(changes, None if as_untitled else str(path))
        if not as_untitled:
            self._add_recent(path)
        self.status(f"opened {Path(path).name}")
        return True

    def _load_changes(self, changes: dict, file_path: str | None) -> None:
        self.controller.cancel()
        self.doc.set_output(None)
        self.doc.apply(changes)
        self.undo_stack.clear()
        self.doc.set_file_path(file_path)
        self.undo_stack.setClean()
        self.canvas.fit_view()
        self.canvas.set_role("source")
        self._update_title()
        if not self.doc.settings.auto_solve and self.doc.problem() is None:
            self.solve()

    def open_example(self, name: str) -> bool:
        if not self._maybe_save():
            return False
        from ..examples import example_path

        try:
            path = example_path(name)
        except InputError as exc:
            self.show_error("Unknown example", str(exc))
            return False
        self.undo_stack.setClean()  # already asked; opening it must not ask again
        ok = self.open_project(str(path), as_untitled=True)
        if ok:
            self.setWindowTitle(f"morph-app — example {name}[*]")
        return ok

    def save(self) -> bool:
        if not self.doc.file_path:
            return self.save_as_dialog()
        return self.save_to(self.doc.file_path)

    def save_to(self, path: str, *, confirm_overwrite: bool = False) -> bool:
        """Save the project to ``path`` (atomic); asks first if it would replace a file."""
        path = str(path)
        if not _is_project(path):
            path += _PROJECT_SUFFIX
        if confirm_overwrite and Path(path).exists() and path != self.doc.file_path:
            if not self.ask(f"{path} exists. Replace it?"):
                return False
        from ..io import save_project

        try:
            save_project(path, self.doc.to_project())
        except InputError as exc:
            self.show_error("Cannot save", str(exc))
            return False
        except OSError as exc:
            self.show_error("Cannot save", f"{path}: {exc.strerror or exc}")
            return False
        old_recovery = self._recovery_target()
        self.doc.set_file_path(path)
        self.undo_stack.setClean()
        self._remove_recovery(old_recovery)
        self._add_recent(path)
        self.status(f"saved {path}")
        return True

    def save_as_dialog(self) -> bool:
        path, _ = QFileDialog.getSaveFileName(self, "Save project", self.doc.file_path or "",
                                              _PROJECT_FILTER)
        # the dialog already asked about replacing an existing file
        return bool(path) and self.save_to(path)

    def open_dialog(self) -> None:
        paths, _ = QFileDialog.getOpenFileNames(
            self, "Open project or curves", "",
            "Projects and curves (*.morph.json *.csv *.txt *.npy *.json *.svg);;All files (*)")
        if paths:
            self.open_paths(paths)

    def open_curve_dialog(self, role: str) -> None:
        path, _ = QFileDialog.getOpenFileName(self, f"Open {role} curve", "", _CURVE_FILTER)
        if path:
            self.open_paths([path], role=role)

    def save_curve_dialog(self) -> None:
        role = self.canvas.role
        c = self.doc.curve(role)
        if c is None:
            self.show_error("Nothing to save", f"there is no {role} curve")
            return
        path, _ = QFileDialog.getSaveFileName(self, f"Save {role} curve", "", _CURVE_FILTER)
        if not path:
            return
        from ..io import save_curve

        try:
            save_curve(path, c)
        except (InputError, OSError) as exc:
            self.show_error("Cannot save curve", str(exc))
        else:
            self.status(f"saved the {role} curve to {path}")

    def export_dialog(self):
        out = self.doc.output
        if out is None:
            self.show_error("Nothing to export", "solve first: there is no morph to export")
            return None
        dlg = ExportDialog(out, [p.s0 for p in self.doc.landmarks], self.ask,
                           default_dir=str(Path(self.doc.file_path).parent)
                           if self.doc.file_path else "", parent=self)
        dlg.open()
        return dlg

    # -- recent files ---------------------------------------------------------------------
    def recent_files(self) -> list[str]:
        v = self.settings.value("recent", [])
        if isinstance(v, str):
            v = [v]
        return [str(p) for p in (v or [])]

    def _add_recent(self, path) -> None:
        p = str(Path(path).resolve())
        items = [q for q in self.recent_files() if q != p]
        self.settings.setValue("recent", [p, *items][:MAX_RECENT])
        self._rebuild_recent()

    def _rebuild_recent(self) -> None:
        self.recent_menu.clear()
        items = self.recent_files()
        if not items:
            self.recent_menu.addAction("(none)").setEnabled(False)
        for p in items:
            act = self.recent_menu.addAction(p)
            act.triggered.connect(lambda _=False, q=p: self.open_paths([q]))

    # -- drag and drop --------------------------------------------------------------------
    def dragEnterEvent(self, ev):  # noqa: N802
        if ev.mimeData().hasUrls() and all(u.isLocalFile() for u in ev.mimeData().urls()):
            ev.acceptProposedAction()
        else:
            ev.ignore()

    def dropEvent(self, ev):  # noqa: N802
        paths = [u.toLocalFile() for u in ev.mimeData().urls() if u.isLocalFile()]
        if paths:
            ev.acceptProposedAction()
            # after the drop returns: a dialog inside a drop handler blocks the source app
            QTimer.singleShot(0, lambda: self.open_paths(paths))

    # -- autosave -------------------------------------------------------------------------
    def _recovery_target(self) -> Path | None:
        from ..io import recovery_path

        try:
            return recovery_path(self.doc.file_path)
        except Exception:
            return None

    def autosave(self) -> Path | None:
        """Write the recovery file if there are unsaved changes (every 30 s)."""
        if not self.modified:
            return None
        target = self._recovery_target()
        if target is None:
            return None
        from ..io import save_project

        try:
            save_project(target, self.doc.to_project())
        except (InputError, OSError) as exc:
            self.status(f"autosave failed: {exc}")
            return None
        self._recovery_file = target
        return target

    def _remove_recovery(self, path: Path | None = None) -> None:
        for p in {path, self._recovery_file}:
            if p is not None:
                try:
                    Path(p).unlink(missing_ok=True)
                except OSError:
                    pass
        self._recovery_file = None

    def offer_recovery(self) -> bool:
        """At start: restore the untitled project's autosave if the user wants it."""
        from ..io.project import recovery_available

        try:
            rec = recovery_available(None)
        except Exception:
            return False
        if rec is None:
            return False
        if not self.ask(f"morph-app did not close cleanly. Restore the autosaved work from "
                        f"{rec}?"):
            return False
        changes = self._read_project(rec, "Cannot restore")
        if changes is None:
            return False
        self._load_changes(changes, None)
        # restored work is unsaved work: mark it so (and keep it in the recovery file)
        self.undo_stack.resetClean()
        self._recovery_file = rec
        self._update_title()
        return True

    # -- closing --------------------------------------------------------------------------
    def closeEvent(self, ev):  # noqa: N802
        if not self._maybe_save():
            ev.ignore()
            return
        self._closing = True
        self._solve_timer.stop()
        self.autosave_timer.stop()
        self.morph_view.set_playing(False)
        self.controller.shutdown()
        for dlg in self.findChildren(ExportDialog):  # a running export finishes first
            dlg.wait()
        # saved or discarded on purpose: the recovery file is only for crashes
        self._remove_recovery(self._recovery_target())
        self.settings.setValue("window/geometry", self.saveGeometry())
        self.settings.setValue("window/state", self.saveState())
        self.settings.sync()
        super().closeEvent(ev)

