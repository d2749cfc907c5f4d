"""The main window: it wires the views to the document, the files and the solver.

The :class:`~morph_app.model.curves.document.Document` is the model, the ``QUndoStack`` records
every edit, :class:`~morph_app.gui.files.FilesController` opens, saves, autosaves and offers
recovery, :class:`~morph_app.gui.curves.scheduler.SolveScheduler` decides when to solve,
:class:`~morph_app.gui.modes.Modes` follows the mode tabs and :func:`~morph_app.gui.docks.lay_out`
places the views. The window owns no shape state and asks the user the questions the
controllers raise.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QSettings, QTimer, Signal
from PySide6.QtGui import QUndoStack
from PySide6.QtWidgets import QApplication, QMainWindow

from ..core.errors import InputError
from ..model.curves import edits
from ..model.curves.document import Document
from ..model.recovery import RecoveryOffer
from . import file_actions
from .collection.panel import CollectionPanel
from .common import dialogs
from .common.drag_throttle import DragThrottle
from .common.heap import IdleHeap, collect_on_ui_thread
from .common.solver_warmup import PREPARING_TEXT, STARTING_TEXT, preparing_label
from .common.style import configure_pyqtgraph, plain_axes_in, use_jumping_sliders
from .curves.canvas import CanvasWidget
from .curves.commands import push_edit
from .curves.convergence_plot import ConvergencePlot
from .curves.correspondence import MorphOverlays
from .curves.easing_editor import TimingPanel
from .curves.export_dialog import ExportDialog, finish_exports, open_export_dialog
from .curves.key_strip import install_key_strip
from .curves.landmark_audit import AuditController
from .curves.landmark_list import LandmarkList
from .curves.morph_view import MorphView
from .curves.scheduler import DRAG_PREVIEW_SAMPLES, SolveScheduler
from .curves.seed_strip import SeedStrip
from .curves.solver_panel import SolverPanel
from .curves.stretch import ColouringChoice
from .curves.suggestions import GhostPairs, SuggestionPanel
from .curves.warp_plot import WarpPlot
from .docks import CurveDockWidgets, lay_out
from .files import AUTOSAVE_MS, FilesController, settings_store
from .menus import install_menus, rebuild_recent
from .modes import NO_RESULT, Modes
from .motion.panel import MotionPanel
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
        app = QApplication.instance()
        assert isinstance(app, QApplication)  # a window needs the QApplication
        use_jumping_sliders(app)  # the Motion slider as the morph one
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
        self.seed_strip = SeedStrip(self.doc, self.push)  # closed curves: why this start
        self.morph_view.add_strip(self.seed_strip)
        self.solver_panel = SolverPanel(self.doc, self.push)
        self.landmark_list = LandmarkList(self.doc, self.push, dragging=self._dragging)
        self.warp_plot = WarpPlot(self.doc)
        self.convergence = ConvergencePlot()
        # issue 20: cost bars after each solve, suggested pairs; issue 21: lines, crossings,
        # stretch colouring, timing
        self.audit = AuditController(self.doc, parent=self)
        collect_on_ui_thread()  # no collection in a solver thread (see heap.py)
        self.heap = IdleHeap(lambda: self.scheduler.idle and not self.audit.runner.busy,
                             parent=self)
        self.suggestions = SuggestionPanel(self.doc, self.push,
                                           GhostPairs(self.canvas.plot_item))
        self.morph_overlays = MorphOverlays(self.morph_view)
        self.colouring = ColouringChoice(self.morph_view)
        self.timing_panel = TimingPanel(self.doc, self.push)
        self.motion_panel = MotionPanel()
        self.collection_panel = CollectionPanel()
        layout = lay_out(self, self.canvas, self.morph_view, self.motion_panel,
                         self.collection_panel, CurveDockWidgets(
                             solver=self.solver_panel, landmarks=self.landmark_list,
                             warp=self.warp_plot, convergence=self.convergence,
                             suggest=self.suggestions, timing=self.timing_panel))
        self.tabs, self.splitter, self.docks = layout.tabs, layout.curves, layout.docks
        self.key_strip = install_key_strip(self)  # issue 31: a keyframe chain (a "Keys" dock)
        self.modes = Modes(self.tabs, self.splitter, self.motion_panel, self.collection_panel,
                           self.undo_stack, self.statusBar(), parent=self)
        self.result_label = self.modes.result_label
        self.preparing_label = preparing_label(self.statusBar())
        self.undo_group = self.modes.undo_group  # Edit ▸ Undo follows the mode
        self.setAcceptDrops(True)
        self.menus = install_menus(self)
        self.recent_menu = self.menus.recent
        self._rebuild_recent()
        self._connect()

        self.resize(1280, 800)
        plain_axes_in(self)  # plots made outside make_plot too
        self.window_state = WindowStates(self, self.settings, list(self.docks.values()))
        self.modes.sigLayout.connect(self.window_state.switch_to)
        if self.keeps_window_state:
            self.window_state.restore()
        self._update_title()
        self.status("Draw a source curve (D), a target (select Target, D), add landmarks (L)")

    # -- wiring ---------------------------------------------------------------------------
    def _connect(self) -> None:
        self.doc.events.file_path.connect(lambda _p: self._update_title())
        # bound methods, not lambdas: Qt drops them when the window is destroyed
        self.undo_stack.cleanChanged.connect(self._update_title)
        for sig in (self.canvas.sigMessage, self.landmark_list.sigMessage,
                    self.solver_panel.sigMessage, self.files.sigStatus,
                    self.scheduler.sigStatus, self.suggestions.sigMessage,
                    self.morph_overlays.sigMessage, self.seed_strip.sigMessage):
            sig.connect(self.status)
        self.files.sigAboutToLoad.connect(self.scheduler.reset)
        self.files.sigAboutToLoad.connect(self._on_about_to_load)
        self.landmark_list.sigSelectionChanged.connect(self._on_landmark_selected)
        self.files.sigLoaded.connect(self._on_loaded)
        self.files.sigRecentChanged.connect(self._rebuild_recent)
        self.canvas.on_interaction_finished(self._drag_finished)
        self.solver_panel.sigLamReleased.connect(self._drag_finished)
        self.solver_panel.sigSolve.connect(self.solve)
        self.solver_panel.sigCancel.connect(self.cancel_solve)
        s, c = self.scheduler, self.scheduler.controller
        c.sigBusy.connect(self.solver_panel.set_busy)
        c.sigBusy.connect(self.morph_view.set_busy)
        self.convergence.follow(c, s.sigSolved, self.doc, self.solver_panel.method_run)
        c.sigStarted.connect(self.audit.on_solve_started)
        self.audit.sigAudit.connect(self.landmark_list.set_audit)
        self.audit.sigStale.connect(self.landmark_list.set_audit_stale)
        c.sigProgress.connect(lambda _rid, step, e: self.solver_panel.set_progress(step, e))
        # the result line follows a drag at a readable rate (each new text is a re-layout)
        self._result_text = DragThrottle(self.modes.set_curve_result, self._dragging,
                                         parent=self)
        s.sigResultText.connect(self._result_text)
        s.sigPreparing.connect(self.preparing_label.set_preparing)
        s.sigCompiling.connect(self.preparing_label.set_compiling)
        # the Solver panel and an empty morph view say what the status bar says
        s.sigPreparing.connect(lambda on: self._show_preparing(STARTING_TEXT if on else None))
        s.sigCompiling.connect(lambda: self._show_preparing(PREPARING_TEXT))
        # an empty cache: the audit and the other solvers compile after the first solve's
        s.sigPreparing.connect(self._after_preparing)
        s.sigLoaded.connect(lambda _cold: self.preparing_label.set_rest(False))
        self.collection_panel.sigOpenPair.connect(self.open_pair_in_curves)
        s.sigSolved.connect(self.sigSolved)
        s.sigSolved.connect(self.audit.on_solved)
        s.sigSolved.connect(self.heap.poke)
        self.audit.sigAudit.connect(self.heap.poke)
        s.sigSolveFailed.connect(self._on_solve_failed)

    @property
    def controller(self):
        """The solver worker (:class:`~morph_app.gui.curves.worker.SolveController`)."""
        return self.scheduler.controller

    @property
    def in_motion_mode(self) -> bool:
        return self.modes.in_motion

    @property
    def in_collection_mode(self) -> bool:
        return self.modes.in_collection

    def _after_preparing(self, preparing: bool) -> None:
        s = self.scheduler
        if not preparing and s.warm_up_cold and not s.loaded:
            self.preparing_label.set_rest(True)

    def _show_preparing(self, text: str | None) -> None:
        if self.scheduler.ready and text is not None:
            return  # a late word from a warm-up that has finished
        self.solver_panel.set_preparing(text)
        self.morph_view.set_preparing(text)

    def _on_about_to_load(self) -> None:
        """A new document: the old result's words and traces go at once."""
        self.convergence.clear()
        # (through the throttle: it drops a held-back text); while the solvers start the
        # status bar's note says what happens instead
        self._result_text("solving…" if self.scheduler.ready else "")

    def _on_landmark_selected(self) -> None:
        rows = self.landmark_list.selected_rows()
        self.canvas.selected_landmark = rows[-1] if rows else None

    def _dragging(self) -> bool:
        return self.canvas.interacting() or self.solver_panel.lam_dragging()

    def _drag_finished(self) -> None:
        self.scheduler.drag_finished()
        # the side views show the drag's end at once
        self.landmark_list.flush()
        self._result_text.flush()

    def _on_loaded(self) -> None:
        if self.doc.problem() is not None:
            self._result_text(NO_RESULT)
        self.canvas.fit_view()
        self.canvas.set_role("source")
        self._update_title()
        if not self.doc.auto_solve and self.doc.problem() is None:
            self.solve()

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

    def save_as_dialog(self) -> bool:
        """Ask where to save, then save (Save as; Save of an untitled project)."""
        return file_actions.save_as_dialog(self)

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
            self.canvas.cancel_stroke()

    def toggle_play(self) -> None:
        """Play / pause the mode's animation (Space)."""
        self.modes.toggle_play(self.morph_view)

    def show_panel(self, name: str, switch_mode: bool = True) -> bool:
        """Show the Curves panel (dock) ``name`` and raise it in front of the panels that
        share its place; ``switch_mode``: go to the Curves mode first if another one is
        shown (its panels are hidden there). False if no panel has that name."""
        dock = self.docks.get(name)
        if dock is None:
            return False
        if switch_mode and (self.in_motion_mode or self.in_collection_mode):
            self.tabs.setCurrentIndex(0)
        dock.show()
        dock.raise_()
        return True

    def suggest_landmarks(self) -> int | None:
        """Edit ▸ Suggest landmarks: ghost pairs to accept or reject one by one."""
        self.docks["Suggest"].show()
        self.docks["Suggest"].raise_()
        return self.suggestions.suggest()

    def export_dialog(self) -> ExportDialog | None:
        """File ▸ Export (see :func:`~morph_app.gui.curves.export_dialog.open_export_dialog`)."""
        return open_export_dialog(self)

    # -- files (see files.py and file_actions.py) -------------------------------------------------
    def open_paths(self, paths, role: str | None = None) -> bool:
        """Open a project, one/two curve files, one/two BVH clips (Motion mode) or a folder
        (Collection mode) (command line, drag-and-drop, menus)."""
        return file_actions.open_paths(self, paths, role)

    def open_pair_in_curves(self, source, target) -> bool:
        return file_actions.open_pair_in_curves(self, source, target)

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

    def open_parts_project(self, project, path: str) -> bool:
        """A project of shapes of several parts: a parts window (FilesController asks)."""
        return file_actions.open_parts_project(self, project, path)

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

    # -- drag and drop, closing ----------------------------------------------------------
    def dragEnterEvent(self, ev):
        file_actions.accept_file_drag(ev)

    def dropEvent(self, ev):
        paths = file_actions.dropped_paths(ev)
        if paths:
            # after the drop returns: a dialog inside a drop handler blocks the source app
            QTimer.singleShot(0, lambda: self.open_paths(paths))

    def closeEvent(self, ev):
        if not self.files.maybe_save():
            ev.ignore()
            return
        self.morph_view.set_playing(False)
        self.scheduler.stop(SHUTDOWN_S)
        for part in (self.audit, self.suggestions, self.motion_panel, self.collection_panel):
            part.shutdown(SHUTDOWN_S)
        finish_exports(self)  # a running export finishes first
        # saved or discarded on purpose: the recovery files are only for crashes
        self.files.shutdown()
        if self.keeps_window_state:
            self.window_state.save()
        self.settings.sync()
        super().closeEvent(ev)
