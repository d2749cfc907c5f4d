"""File → Export: the geodesic as PNG/SVG frames, GIF, MP4 or data, off the UI thread."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QThread, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QProgressBar,
    QPushButton,
    QSpinBox,
    QVBoxLayout,
)

from ..core.errors import InputError
from .document import SolveOutput

__all__ = ["ExportDialog", "ExportJob", "ExportOptions", "destination_has_files"]

_FORMATS = [("png", "PNG frames (folder)"), ("gif", "GIF animation"), ("mp4", "MP4 video"),
            ("svg", "SVG frames (folder)"), ("npy", "NumPy data (.npy)"), ("csv", "CSV data")]
_FOLDER = {"png", "svg"}


def destination_has_files(out: str, fmt: str) -> bool:
    """Whether exporting to ``out`` would replace earlier files (asked before overwriting)."""
    p = Path(out)
    if fmt in _FOLDER:
        return p.is_dir() and any(p.glob(f"frame_*.{fmt}"))
    return p.exists()


class ExportOptions:
    """What the dialog collected (plain attributes, handed to ``export_geodesic``)."""

    def __init__(self, out, fmt, n_frames, fps, size, transparent, pingpong, hold_end_s):
        self.out, self.fmt, self.n_frames, self.fps = out, fmt, n_frames, fps
        self.size, self.transparent, self.pingpong = size, transparent, pingpong
        self.hold_end_s = hold_end_s


class ExportJob(QThread):
    """Runs :func:`morph_app.export.export_geodesic` in a thread.

    Signals
    -------
    sigProgress(int, int) : frames done, total.
    sigDone(list) : the paths written.
    sigFailed(str) : what went wrong.
    """

    sigProgress = Signal(int, int)
    sigDone = Signal(list)
    sigFailed = Signal(str)

    def __init__(self, output: SolveOutput, landmark_params, opts: ExportOptions,
                 overwrite: bool, parent=None):
        super().__init__(parent)
        self.output, self.landmark_params, self.opts = output, list(landmark_params), opts
        self.overwrite = overwrite

    def run(self) -> None:
        try:
            from ..export import export_geodesic

            o = self.opts
            frames = self.output.result.path(int(o.n_frames))
            paths = export_geodesic(
                frames, o.out, fmt=o.fmt, params=self.output.frame_params,
                closed=self.output.request.source.closed,
                landmark_params=self.landmark_params, fps=o.fps, size=o.size,
                transparent=o.transparent, pingpong=o.pingpong, overwrite=self.overwrite,
                hold_end_s=o.hold_end_s, progress=lambda d, t: self.sigProgress.emit(d, t))
        except InputError as exc:
            self.sigFailed.emit(str(exc))
        except Exception as exc:  # shown in the dialog, never a crash
            self.sigFailed.emit(f"{type(exc).__name__}: {exc}")
        else:
            self.sigDone.emit([str(p) for p in paths])


class ExportDialog(QDialog):
    """Options, a progress bar, and Export. ``ask(question) -> bool`` confirms overwrites."""

    def __init__(self, output: SolveOutput, landmark_params, ask, default_dir: str = "",
                 parent=None):
        super().__init__(parent)
        self.setWindowTitle("Export morph")
        self.output = output
        self.landmark_params = list(landmark_params)
        self.ask = ask
        self.job: ExportJob | None = None
        self.written: list[str] = []
        self.error: str | None = None

        self.fmt = QComboBox()
        for key, text in _FORMATS:
            self.fmt.addItem(text, key)
        self.path = QLineEdit(str(Path(default_dir or ".") / "morph_frames"))
        browse = QPushButton("Browse…")
        browse.clicked.connect(self._browse)
        prow = QHBoxLayout()
        prow.addWidget(self.path, 1)
        prow.addWidget(browse)
        self.n_frames = QSpinBox()
        self.n_frames.setRange(2, 2000)
        self.n_frames.setValue(50)
        self.fps = QDoubleSpinBox()
        self.fps.setRange(0.5, 120.0)
        self.fps.setValue(25.0)
        self.width_ = QSpinBox()
        self.width_.setRange(16, 8192)
        self.width_.setValue(640)
        self.height_ = QSpinBox()
        self.height_.setRange(16, 8192)
        self.height_.setValue(480)
        srow = QHBoxLayout()
        srow.addWidget(self.width_)
        srow.addWidget(QLabel("×"))
        srow.addWidget(self.height_)
        self.transparent = QCheckBox("Transparent background (PNG, GIF, SVG)")
        self.pingpong = QCheckBox("Ping-pong (GIF, MP4)")
        self.hold = QDoubleSpinBox()
        self.hold.setRange(0.0, 30.0)
        self.hold.setSuffix(" s")
        self.progress = QProgressBar()
        self.progress.setValue(0)
        self.status = QLabel("")
        self.status.setWordWrap(True)
        form = QFormLayout()
        form.addRow("Format", self.fmt)
        form.addRow("Output", prow)
        form.addRow("Frames", self.n_frames)
        form.addRow("Frames per second", self.fps)
        form.addRow("Size (pixels)", srow)
        form.addRow("", self.transparent)
        form.addRow("", self.pingpong)
        form.addRow("Hold the target for", self.hold)
        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        self.export_btn = self.buttons.addButton("Export",
                                                 QDialogButtonBox.ButtonRole.ActionRole)
        self.export_btn.clicked.connect(self.start)
        self.buttons.rejected.connect(self.reject)
        lay = QVBoxLayout(self)
        lay.addLayout(form)
        lay.addWidget(self.progress)
        lay.addWidget(self.status)
        lay.addWidget(self.buttons)

    def options(self) -> ExportOptions:
        return ExportOptions(out=self.path.text().strip(), fmt=self.fmt.currentData(),
                             n_frames=self.n_frames.value(), fps=self.fps.value(),
                             size=(self.width_.value(), self.height_.value()),
                             transparent=self.transparent.isChecked(),
                             pingpong=self.pingpong.isChecked(), hold_end_s=self.hold.value())

    def _browse(self) -> None:
        fmt = self.fmt.currentData()
        if fmt in _FOLDER:
            path = QFileDialog.getExistingDirectory(self, "Export frames to folder")
        else:
            path, _ = QFileDialog.getSaveFileName(self, "Export to file",
                                                  filter=f"*.{fmt}")
        if path:
            self.path.setText(path)

    def start(self) -> bool:
        """Validate, ask before replacing earlier files, then export in a thread."""
        if self.job is not None and self.job.isRunning():
            return False
        o = self.options()
        if not o.out:
            self._fail("choose where to export to")
            return False
        overwrite = False
        if destination_has_files(o.out, o.fmt):
            what = "earlier frames" if o.fmt in _FOLDER else "a file"
            if not self.ask(f"{o.out} already holds {what}. Replace?"):
                self.status.setText("export cancelled: nothing was overwritten")
                return False
            overwrite = True
        self.error = None
        self.progress.setValue(0)
        self.status.setText("exporting…")
        self.export_btn.setEnabled(False)
        self.job = ExportJob(self.output, self.landmark_params, o, overwrite, self)
        self.job.sigProgress.connect(self._on_progress)
        self.job.sigDone.connect(self._on_done)
        self.job.sigFailed.connect(self._fail)
        self.job.finished.connect(lambda: self.export_btn.setEnabled(True))
        self.job.start()
        return True

    def _on_progress(self, done: int, total: int) -> None:
        self.progress.setRange(0, max(total, 1))
        self.progress.setValue(done)

    def _on_done(self, paths: list) -> None:
        self.written = paths
        self.progress.setValue(self.progress.maximum())
        self.status.setText(f"wrote {len(paths)} file(s) to {self.options().out}")

    def _fail(self, message: str) -> None:
        self.error = message
        self.status.setText(f"<b>Export failed:</b> {message}")

    def wait(self, ms: int = 60000) -> bool:
        return self.job is None or self.job.wait(ms)

    def done(self, r: int) -> None:  # closing waits for a running export
        self.wait()
        super().done(r)
