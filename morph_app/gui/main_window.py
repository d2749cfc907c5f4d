"""The main window: it wires the views to the document, the files and the solver.

The :class:`~morph_app.model.document.Document` is the model, the ``QUndoStack`` records
every edit, :class:`~morph_app.gui.files.FilesController` opens, saves, autosaves and offers
recovery, :class:`~morph_app.gui.scheduler.SolveScheduler` decides when to solve. The
window owns no shape state and asks the user the questions the controllers raise.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QByteArray, QSettings, Qt, QTimer, Signal
from PySide6.QtGui import QUndoStack
from PySide6.QtWidgets import QDockWidget, QLabel, QMainWindow, QSplitter, QTabWidget

from ..core.errors import InputError
from ..model import edits
from ..model.document import Document
from ..model.recovery import RecoveryOffer
from . import dialogs
from .canvas import CanvasWidget
from .commands import push_edit
from .convergence_plot import ConvergencePlot
from .export_dialog import ExportDialog
from .files import AUTOSAVE_MS, FilesController, settings_store
from .landmark_list import LandmarkList
from .menus import install_menus, rebuild_recent
from .morph_view import MorphView
from .motion_panel import MotionPanel
from .scheduler import DRAG_PREVIEW_SAMPLES, SolveScheduler
from .solver_panel import SolverPanel
from .style import configure_pyqtgraph
from .warp_plot import WarpPlot

__all__ = ["MainWindow", "settings_store", "AUTOSAVE_MS", "DRAG_PREVIEW_SAMPLES"]

SHUTDOWN_S = 1.0  # closing waits at most this long for a solve to stop


class MainWindow(QMainWindow):
    """The morph-app window.

    Questions go through ``ask``, ``ask_unsaved`` and ``offer_recovery_choice``; tests
    replace them on the instance, so no modal dialog runs.

    Signals
    -------
    sigSolved(object) : a result was shown (a SolveOutput).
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
        self.last_error: str | None = None
        self.no_prompts = False  # --screenshot: never block on a question
        self.files = FilesController(self.doc, self.undo_stack, self.settings, host=self,
                                     parent=self)
        self.scheduler = SolveScheduler(self.doc, self._dragging, solve_fn, parent=self)

        self.canvas = CanvasWidget(self.doc, self.push)
        self.morph_view = MorphView(self.doc)
        self.solver_panel = SolverPanel(self.doc, self.push)
        self.landmark_list = LandmarkList(self.doc, self.push)
        self.warp_plot = WarpPlot(self.doc)
        self.convergence = ConvergencePlot()
        self.motion_panel = MotionPanel()
        self._layout_views()
        self.result_label = QLabel("no result yet")
        self.statusBar().addPermanentWidget(self.result_label)
        self.setAcceptDrops(True)
        self.menus = install_menus(self)
        self.recent_menu = self.menus.recent
        self._rebuild_recent()
        self._connect()

        self.resize(1280, 800)
        geo = self.settings.value("window/geometry")
        if isinstance(geo, QByteArray | bytes):
            self.restoreGeometry(QByteArray(geo))
        state = self.settings.value("window/state")
        if isinstance(state, QByteArray | bytes):
            self.restoreState(QByteArray(state))
        self._update_title()
        self.status("Draw a source curve (D), a target (select Target, D), add landmarks (L)")

    # -- wiring ---------------------------------------------------------------------------
    def _layout_views(self) -> None:
        self.splitter = QSplitter(Qt.Orientation.Horizontal)
        self.splitter.addWidget(self.canvas)
        self.splitter.addWidget(self.morph_view)
        self.splitter.setSizes([500, 500])
        self.tabs = QTabWidget()
        self.tabs.addTab(self.splitter, "Curves")
        self.tabs.addTab(self.motion_panel, "Motion")
        self.setCentralWidget(self.tabs)
        self.setDockNestingEnabled(True)
        area = Qt.DockWidgetArea
        self.docks: dict[str, QDockWidget] = {}
        for name, widget, where in (("Solver", self.solver_panel, area.RightDockWidgetArea),
                                    ("Landmarks", self.landmark_list, area.BottomDockWidgetArea),
                                    ("Warp", self.warp_plot, area.BottomDockWidgetArea),
                                    ("Convergence", self.convergence,
                                     area.BottomDockWidgetArea)):
            dock = QDockWidget(name, self)
            dock.setObjectName(f"dock_{name}")
            dock.setWidget(widget)
            self.addDockWidget(where, dock)
            self.docks[name] = dock
        d = self.docks
        h = Qt.Orientation.Horizontal
        self.splitDockWidget(d["Landmarks"], d["Warp"], h)
        self.splitDockWidget(d["Warp"], d["Convergence"], h)
        self.resizeDocks([d["Landmarks"], d["Warp"], d["Convergence"]], [330, 420, 330], h)
        self.resizeDocks([d["Warp"]], [190], Qt.Orientation.Vertical)
        self.resizeDocks([d["Solver"]], [290], h)
        self._docks_shown: dict[str, bool] = {}

    def _connect(self) -> None:
        self.tabs.currentChanged.connect(self._on_tab_changed)
        self.doc.events.file_path.connect(lambda _p: self._update_title())
        # bound methods, not lambdas: Qt drops them when the window is destroyed
        self.undo_stack.cleanChanged.connect(self._update_title)
        for sig in (self.canvas.sigMessage, self.landmark_list.sigMessage,
                    self.solver_panel.sigMessage, self.files.sigStatus,
                    self.scheduler.sigStatus):
            sig.connect(self.status)
        self.files.sigAboutToLoad.connect(self.scheduler.reset)
        self.files.sigLoaded.connect(self._on_loaded)
        self.files.sigRecentChanged.connect(self._rebuild_recent)
        self.canvas.dispatcher.on_finish.append(self.scheduler.drag_finished)
        self.solver_panel.lam_slider.sliderReleased.connect(self.scheduler.drag_finished)
        self.solver_panel.sigSolve.connect(self.solve)
        self.solver_panel.sigCancel.connect(self.cancel_solve)
        s, c = self.scheduler, self.scheduler.controller
        c.sigBusy.connect(self.solver_panel.set_busy)
        c.sigStarted.connect(self.convergence.clear)
        c.sigSteps.connect(self.convergence.add_points)
        c.sigProgress.connect(lambda _rid, step, e: self.solver_panel.set_progress(step, e))
        s.sigResultText.connect(self.result_label.setText)
        s.sigSolved.connect(self._on_solved)
        s.sigSolveFailed.connect(self._on_solve_failed)

    @property
    def controller(self):
        """The solver worker (:class:`~morph_app.gui.worker.SolveController`)."""
        return self.scheduler.controller

    def _on_tab_changed(self, index: int) -> None:
        """The curve docks belong to the Curves mode: hide them in Motion mode, then restore."""
        if self.tabs.widget(index) is self.motion_panel:
            self._docks_shown = {n: d.isVisible() for n, d in self.docks.items()}
            for d in self.docks.values():
                d.hide()
        else:
            for n, d in self.docks.items():
                d.setVisible(self._docks_shown.get(n, True))

    def _dragging(self) -> bool:
        return self.canvas.dispatcher.busy or self.solver_panel.lam_slider.isSliderDown()

    def _on_loaded(self) -> None:
        self.canvas.fit_view()
        self.canvas.set_role("source")
        self._update_title()
        if not self.doc.auto_solve and self.doc.problem() is None:
            self.solve()

    def _on_solved(self, out) -> None:
        if out.result.history:
            self.convergence.set_history(out.result.history)
        self.sigSolved.emit(out)

    def _on_solve_failed(self, message: str, explicit: bool) -> None:
        if explicit:
            self.show_error("Solve failed", message)
        else:
            self.last_error = message
            self.status(message, 10000)
        self.sigSolveFailed.emit(message)

    def _update_title(self, *_args) -> None:
        name = Path(self.doc.file_path).name if self.doc.file_path else "untitled"
        self.setWindowTitle(f"morph-app — {name}[*]")
        self.setWindowModified(self.modified)

    def _rebuild_recent(self) -> None:
        rebuild_recent(self.recent_menu, self.recent_files(), lambda p: self.open_paths([p]))

    # -- messages and questions ----------------------------------------------------------
    def status(self, message: str, ms: int = 6000) -> None:
        self.statusBar().showMessage(message, ms)

    def show_error(self, title: str, message: str) -> None:
        """A dialog that says what was wrong (window-modal, does not block the caller)."""
        self.last_error = message
        self.status(message, 10000)
        if not self.no_prompts:
            dialogs.error_box(self, title, message)

    def ask(self, question: str) -> bool:
        """Yes/no question (tests replace this method)."""
        return False if self.no_prompts else dialogs.ask_yes_no(self, question)

    def ask_unsaved(self) -> str:
        """"save", "discard" or "cancel" for unsaved changes (tests replace this method)."""
        return "discard" if self.no_prompts else dialogs.ask_unsaved(self)

    def offer_recovery_choice(self, offer: RecoveryOffer) -> str:
        """Recover an autosave, open the saved version or cancel (tests replace this)."""
        return dialogs.ask_recovery(self, offer)

    # -- edits and solving -----------------------------------------------------------------
    def push(self, edit: edits.Edit) -> None:
        try:
            push_edit(self.undo_stack, self.doc, edit)
        except InputError as exc:
            self.show_error("Invalid edit", str(exc))

    @property
    def modified(self) -> bool:
        return not self.undo_stack.isClean()

    def solve(self) -> int | None:
        """Solve now (the Solve button, F5): supersedes a running solve."""
        try:
            return self.scheduler.solve()
        except InputError as exc:
            self.show_error("Cannot solve", str(exc))
            return None

    def cancel_solve(self) -> None:
        if self.controller.busy:
            self.scheduler.cancel()
        else:
            self.canvas.dispatcher.polyline.cancel()

    # -- files (see files.py) ----------------------------------------------------------------
    def open_paths(self, paths, role: str | None = None) -> bool:
        """Open a project or one/two curve files (command line, drag-and-drop, menus)."""
        return self.files.open_paths(paths, role, current_role=self.canvas.role)

    def open_project(self, path: str) -> bool:
        return self.files.open_project(path)

    def open_example(self, name: str) -> bool:
        ok = self.files.open_example(name)
        if ok:
            self.setWindowTitle(f"morph-app — example {name}[*]")
        return ok

    def save(self) -> bool:
        return self.files.save()

    def save_to(self, path: str, *, confirm_overwrite: bool = False) -> bool:
        return self.files.save_to(path, confirm_overwrite=confirm_overwrite)

    def recent_files(self) -> list[str]:
        return self.files.recent_files()

    def autosave(self) -> Path | None:
        return self.files.autosave()

    def offer_recovery(self) -> bool:
        """At start: restore the untitled project's autosave if the user wants it."""
        return self.files.offer_untitled_recovery()

    def save_as_dialog(self) -> bool:
        path = dialogs.choose_save_project(self, self.doc.file_path)
        return bool(path) and self.save_to(path)

    def open_dialog(self) -> None:
        paths = dialogs.choose_open_paths(self)
        if paths:
            self.open_paths(paths)

    def open_curve_dialog(self, role: str) -> None:
        path = dialogs.choose_curve(self, role)
        if path:
            self.open_paths([path], role=role)

    def save_curve_dialog(self) -> None:
        role = self.canvas.role
        if self.doc.curve(role) is None:
            self.show_error("Nothing to save", f"there is no {role} curve")
            return
        path = dialogs.choose_save_curve(self, role)
        if path:
            self.files.save_curve(path, role)

    def export_dialog(self) -> ExportDialog | None:
        out = self.doc.output
        if out is None:
            self.show_error("Nothing to export", "solve first: there is no morph to export")
            return None
        folder = str(Path(self.doc.file_path).parent) if self.doc.file_path else ""
        dlg = ExportDialog(out, [p.s0 for p in self.doc.landmarks], self.ask,
                           default_dir=folder, parent=self)
        dlg.open()
        return dlg

    # -- drag and drop, closing ----------------------------------------------------------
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

    def closeEvent(self, ev):  # noqa: N802
        if not self.files.maybe_save():
            ev.ignore()
            return
        self.morph_view.set_playing(False)
        self.scheduler.stop(SHUTDOWN_S)
        self.motion_panel.shutdown(SHUTDOWN_S)
        for dlg in self.findChildren(ExportDialog):  # a running export finishes first
            dlg.wait()
        # saved or discarded on purpose: the recovery files are only for crashes
        self.files.shutdown()
        self.settings.setValue("window/geometry", self.saveGeometry())
        self.settings.setValue("window/state", self.saveState())
        self.settings.sync()
        super().closeEvent(ev)
