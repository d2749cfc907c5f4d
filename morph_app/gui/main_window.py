"""The main window: it wires the views to the document, the files and the solver.

The :class:`~morph_app.model.document.Document` is the model, the ``QUndoStack`` records
every edit, :class:`~morph_app.gui.files.FilesController` opens, saves, autosaves and offers
recovery, :class:`~morph_app.gui.scheduler.SolveScheduler` decides when to solve. The
window owns no shape state and asks the user the questions the controllers raise.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QSettings, Qt, QTimer, Signal
from PySide6.QtGui import QUndoGroup, QUndoStack
from PySide6.QtWidgets import QDockWidget, QLabel, QMainWindow, QSplitter, QTabWidget

from ..core.errors import InputError
from ..model import edits
from ..model.collection import shared_landmarks
from ..model.document import Document
from ..model.recovery import RecoveryOffer
from . import dialogs
from .canvas import CanvasWidget
from .collection_panel import CollectionPanel, choose_folder
from .commands import push_edit
from .convergence_plot import ConvergencePlot
from .correspondence import MorphOverlays
from .easing_editor import TimingPanel
from .export_dialog import ExportDialog
from .files import AUTOSAVE_MS, FilesController, settings_store
from .landmark_audit import AuditController
from .landmark_list import LandmarkList
from .menus import install_menus, rebuild_recent
from .morph_view import MorphView
from .motion_panel import MotionPanel, is_motion_file
from .scheduler import DRAG_PREVIEW_SAMPLES, SolveScheduler
from .solver_panel import SolverPanel
from .solver_warmup import PREPARING_TEXT
from .stretch import ColouringChoice
from .style import configure_pyqtgraph, plain_axes_in
from .suggestions import GhostPairs, SuggestionPanel
from .warp_plot import WarpPlot
from .window_state import WindowStates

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

    def __init__(self, solve_fn=None, settings: QSettings | None = None,
                 restore_window_state: bool = True):
        super().__init__()
        # False for --screenshot: a saved layout never changes what it renders
        self.keeps_window_state = bool(restore_window_state)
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
        # issue 20: cost bars after each solve, suggested pairs; issue 21: lines, crossings,
        # stretch colouring, timing
        self.audit = AuditController(self.doc, parent=self)
        self.suggestions = SuggestionPanel(self.doc, self.push,
                                           GhostPairs(self.canvas.plot.getPlotItem()))
        self.morph_overlays = MorphOverlays(self.morph_view)
        self.colouring = ColouringChoice(self.morph_view)
        self.timing_panel = TimingPanel(self.doc, self.push)
        self.motion_panel = MotionPanel()
        self.collection_panel = CollectionPanel()
        # one Edit > Undo for both modes; each mode's edits live on its own stack
        self.undo_group = QUndoGroup(self)
        for stack in (self.undo_stack, self.motion_panel.undo_stack):
            self.undo_group.addStack(stack)
        self.undo_group.setActiveStack(self.undo_stack)
        self._curve_result_text = "no result yet"
        self._layout_views()
        self.result_label = QLabel("no result yet")
        self.statusBar().addPermanentWidget(self.result_label)
        self.preparing_label = QLabel(PREPARING_TEXT)  # while the kernels load or compile
        self.preparing_label.setVisible(False)
        self.statusBar().addPermanentWidget(self.preparing_label)
        self.setAcceptDrops(True)
        self.menus = install_menus(self)
        self.recent_menu = self.menus.recent
        self._rebuild_recent()
        self._connect()

        self.resize(1280, 800)
        plain_axes_in(self)  # plots made outside make_plot too
        self.window_state = WindowStates(self, self.settings, list(self.docks.values()))
        if self.keeps_window_state:
            self.window_state.restore()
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
        self.tabs.addTab(self.collection_panel, "Collection")
        self.setCentralWidget(self.tabs)
        self.setDockNestingEnabled(True)
        area = Qt.DockWidgetArea
        self.docks: dict[str, QDockWidget] = {}
        for name, widget, where in (("Solver", self.solver_panel, area.RightDockWidgetArea),
                                    ("Landmarks", self.landmark_list, area.BottomDockWidgetArea),
                                    ("Warp", self.warp_plot, area.BottomDockWidgetArea),
                                    ("Convergence", self.convergence,
                                     area.BottomDockWidgetArea),
                                    ("Suggest", self.suggestions, area.BottomDockWidgetArea),
                                    ("Timing", self.timing_panel, area.RightDockWidgetArea)):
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
        self.tabifyDockWidget(d["Landmarks"], d["Suggest"])
        d["Landmarks"].raise_()
        self.tabifyDockWidget(d["Solver"], d["Timing"])
        d["Solver"].raise_()

    def _connect(self) -> None:
        self.tabs.currentChanged.connect(self._on_tab_changed)
        self.doc.events.file_path.connect(lambda _p: self._update_title())
        # bound methods, not lambdas: Qt drops them when the window is destroyed
        self.undo_stack.cleanChanged.connect(self._update_title)
        for sig in (self.canvas.sigMessage, self.landmark_list.sigMessage,
                    self.solver_panel.sigMessage, self.files.sigStatus,
                    self.scheduler.sigStatus, self.suggestions.sigMessage,
                    self.morph_overlays.sigMessage):
            sig.connect(self.status)
        self.files.sigAboutToLoad.connect(self.scheduler.reset)
        self.files.sigAboutToLoad.connect(self._on_about_to_load)
        self.landmark_list.table.itemSelectionChanged.connect(self._on_landmark_selected)
        self.files.sigLoaded.connect(self._on_loaded)
        self.files.sigRecentChanged.connect(self._rebuild_recent)
        self.canvas.dispatcher.on_finish.append(self.scheduler.drag_finished)
        self.solver_panel.lam_slider.sliderReleased.connect(self.scheduler.drag_finished)
        self.solver_panel.sigSolve.connect(self.solve)
        self.solver_panel.sigCancel.connect(self.cancel_solve)
        s, c = self.scheduler, self.scheduler.controller
        c.sigBusy.connect(self.solver_panel.set_busy)
        c.sigBusy.connect(self.morph_view.set_busy)
        c.sigStarted.connect(self.convergence.clear)
        c.sigStarted.connect(self._on_solve_started)
        c.sigStarted.connect(self.audit.on_solve_started)
        self.audit.sigAudit.connect(self.landmark_list.set_audit)
        c.sigSteps.connect(self.convergence.add_points)
        c.sigProgress.connect(lambda _rid, step, e: self.solver_panel.set_progress(step, e))
        s.sigResultText.connect(self._on_curve_result_text)
        s.sigPreparing.connect(self.preparing_label.setVisible)
        self.motion_panel.sigStatus.connect(self._on_motion_status)
        self.collection_panel.sigStatus.connect(self._on_collection_status)
        self.collection_panel.sigOpenPair.connect(self.open_pair_in_curves)
        s.sigSolved.connect(self._on_solved)
        s.sigSolved.connect(self.audit.on_solved)
        s.sigSolveFailed.connect(self._on_solve_failed)

    @property
    def controller(self):
        """The solver worker (:class:`~morph_app.gui.worker.SolveController`)."""
        return self.scheduler.controller

    @property
    def in_motion_mode(self) -> bool:
        return self.tabs.currentWidget() is self.motion_panel

    @property
    def in_collection_mode(self) -> bool:
        return self.tabs.currentWidget() is self.collection_panel

    def _on_about_to_load(self) -> None:
        """A new document: the old result's words and traces go at once."""
        self.convergence.clear()
        self._on_curve_result_text("solving…")

    def _on_solve_started(self, _rid=None) -> None:
        hard = self.doc.settings.landmark_mode == "hard" and any(
            p.matched for p in self.doc.landmarks)
        self.convergence.set_method(self.solver_panel.method_run(), hard)

    def _on_landmark_selected(self) -> None:
        rows = self.landmark_list.selected_rows()
        self.canvas.selected_landmark = rows[-1] if rows else None

    def _on_curve_result_text(self, text: str) -> None:
        self._curve_result_text = text
        if not (self.in_motion_mode or self.in_collection_mode):
            self.result_label.setText(text)

    def _on_motion_status(self, text: str) -> None:
        if self.in_motion_mode:
            self.result_label.setText(text)

    def _on_collection_status(self, text: str) -> None:
        if self.in_collection_mode:
            self.result_label.setText(text)

    def _on_tab_changed(self, index: int) -> None:
        """The curve docks belong to the Curves mode: hide them in Motion mode, then restore.
        Undo and the status bar's result follow the mode."""
        motion = self.tabs.widget(index) is self.motion_panel
        collection = self.tabs.widget(index) is self.collection_panel
        # Collection mode makes no edits: Undo is off there rather than undoing unseen curves
        self.undo_group.setActiveStack(self.motion_panel.undo_stack if motion
                                       else None if collection else self.undo_stack)
        self.result_label.setText(self.motion_panel.status_text if motion
                                  else self.collection_panel.status_text if collection
                                  else self._curve_result_text)
        # each mode keeps its own layout; the curve docks belong to the Curves mode
        # (Collection mode, dockless too, shares Motion mode's layout)
        self.window_state.switch_to("motion" if motion or collection else "curves")
        plain_axes_in(self.tabs.widget(index))  # plots a mode made since: no SI prefixes

    def _dragging(self) -> bool:
        return self.canvas.dispatcher.busy or self.solver_panel.lam_slider.isSliderDown()

    def _on_loaded(self) -> None:
        if self.doc.problem() is not None:
            self._on_curve_result_text("no result yet")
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
        """Open a project, one/two curve files or one/two BVH clips (Motion mode) (command
        line, drag-and-drop, menus)."""
        paths = [str(p) for p in paths]
        if any(Path(p).is_dir() for p in paths):
            if len(paths) > 1:
                self.show_error("Cannot open", "open one folder at a time (Collection mode), "
                                "or up to two curve files")
                return False
            return self.open_folder(paths[0])
        if any(is_motion_file(p) for p in paths):
            return self.open_motion(paths)
        return self.files.open_paths(paths, role, current_role=self.canvas.role)

    def open_folder(self, folder) -> bool:
        """Open a folder of curve files in Collection mode: map, distances, mean."""
        self.tabs.setCurrentWidget(self.collection_panel)
        try:
            self.collection_panel.open_folder(folder)
        except InputError as exc:
            self.show_error("Cannot open folder", str(exc))
            return False
        self.files.add_recent(folder)
        self.status(f"opened {Path(folder).name} in Collection mode: "
                    f"{len(self.collection_panel.model)} shapes")
        return True

    def open_folder_dialog(self) -> None:
        folder = choose_folder(self)
        if folder:
            self.open_folder(folder)

    def open_pair_in_curves(self, source, target) -> bool:
        """Two shapes picked in Collection mode become the source and the target, with the
        labels both carry as landmark pairs (one undoable step)."""
        self.tabs.setCurrentWidget(self.splitter)
        self.undo_stack.beginMacro(f"Open {source.name} and {target.name} from the collection")
        try:
            ok = self.files.open_paths([str(source.path), str(target.path)])
            if ok and self.doc.landmarks:  # the old pairs belong to the old curves
                self.push(edits.clear_landmarks(self.doc))
            for s0, s1 in shared_landmarks(source, target) if ok else ():
                self.push(edits.add_landmark(self.doc, s0, s1))
        finally:
            self.undo_stack.endMacro()
        return ok

    def open_motion(self, paths) -> bool:
        """Open one or two BVH clips in Motion mode (two: clips A and B)."""
        paths = [str(p) for p in paths]
        if not all(is_motion_file(p) for p in paths):
            self.show_error("Cannot open", "open BVH clips (Motion mode) or curve files, "
                            "not both at once")
            return False
        self.tabs.setCurrentWidget(self.motion_panel)
        try:
            self.motion_panel.open_clips(paths)
        except InputError as exc:
            self.show_error("Cannot open motion", str(exc))
            return False
        for p in paths:
            self.files.add_recent(p)
        self.status(f"opened {', '.join(Path(p).name for p in paths)} in Motion mode")
        return True

    def toggle_play(self) -> None:
        """Play / pause the mode's animation (Space)."""
        if self.in_motion_mode:
            self.motion_panel.toggle_play()
        elif self.in_collection_mode:
            self.collection_panel.toggle_play()
        else:
            self.morph_view.toggle_play()

    def new_document(self) -> bool:
        """File ▸ New: an empty document (asks about unsaved changes first)."""
        ok = self.files.new_document()
        if ok:
            self.canvas.set_tool("draw")
            self.status("New document: draw a source curve (drag on the left view), then "
                        "select Target and draw the target")
        return ok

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

    def suggest_landmarks(self) -> int | None:
        """Edit ▸ Suggest landmarks: ghost pairs to accept or reject one by one."""
        self.docks["Suggest"].show()
        self.docks["Suggest"].raise_()
        return self.suggestions.suggest()

    def export_dialog(self) -> ExportDialog | None:
        out = self.doc.output
        if out is None:
            self.show_error("Nothing to export", "solve first: there is no morph to export")
            return None
        folder = str(Path(self.doc.file_path).parent) if self.doc.file_path else ""
        dlg = ExportDialog(out, [p.s0 for p in self.doc.landmarks], self.ask,
                           default_dir=folder, parent=self,
                           anchor=self.morph_view.anchor_mode, timing=self.doc.timing,
                           correspondence_step=self.morph_overlays.correspondence_step,
                           mark_crossings=self.morph_overlays.crossings.isChecked())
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
        self.audit.shutdown(SHUTDOWN_S)
        self.suggestions.shutdown(SHUTDOWN_S)
        self.motion_panel.shutdown(SHUTDOWN_S)
        self.collection_panel.shutdown(SHUTDOWN_S)
        for dlg in self.findChildren(ExportDialog):  # a running export finishes first
            dlg.wait()
        # saved or discarded on purpose: the recovery files are only for crashes
        self.files.shutdown()
        if self.keeps_window_state:
            self.window_state.save()
        self.settings.sync()
        super().closeEvent(ev)
