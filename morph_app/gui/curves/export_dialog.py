"""File → Export: the geodesic as PNG/SVG frames, GIF, MP4, Lottie, animated SVG or data,
off the UI thread."""

from __future__ import annotations

from pathlib import Path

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

from ...animation.timing import Timing
from ...export import suffix_for_format
from ...model.curves.anchor import Anchor, anchor_frames
from ...model.curves.solve import SolveOutput
from ...model.curves.timing_state import eased_frames, timing_words
from ..common.jobs import JobContext, JobRunner

__all__ = ["ExportDialog", "ExportOptions", "destination_has_files", "export_job",
           "name_for_format", "open_export_dialog", "finish_exports", "other_export_files",
           "unused_destination", "default_export_folder"]

_FORMATS = [("png", "PNG frames (folder)"), ("gif", "GIF animation"), ("mp4", "MP4 video"),
            ("svg", "SVG frames (folder)"), ("npy", "NumPy data (.npy)"), ("csv", "CSV data"),
            ("lottie", "Lottie animation (.json)"), ("animated-svg", "Animated SVG (.svg)")]
_FOLDER = {"png", "svg"}
_FILE_SUFFIXES = tuple(suffix_for_format(key) for key, _ in _FORMATS if key not in _FOLDER)
_DEFAULT_FOLDER, _DEFAULT_FILE = "morph_frames", "morph"


def name_for_format(path: str, fmt: str) -> str:
    """``path`` with the suffix ``fmt`` needs: a folder name for frames, ``.fmt`` for files.

    The name the user typed is kept; only a known export suffix is replaced, so choosing
    GIF after PNG never offers to overwrite the PNG folder, and SVG frames never go into a
    folder named ``wave.mp4``.
    """
    p = Path(path.strip() or _DEFAULT_FOLDER)
    stem = p.name
    for suffix in _FILE_SUFFIXES:
        if stem.lower().endswith(suffix):
            stem = stem[: -len(suffix)]
            break
    if fmt in _FOLDER:
        stem = _DEFAULT_FOLDER if stem in ("", _DEFAULT_FILE) else stem
        return str(p.with_name(stem))
    stem = _DEFAULT_FILE if stem in ("", _DEFAULT_FOLDER) else stem
    return str(p.with_name(stem + suffix_for_format(fmt)))


def destination_has_files(out: str, fmt: str) -> bool:
    """Whether exporting to ``out`` would replace earlier files of the same kind (asked
    before overwriting; see :func:`other_export_files` for another kind's)."""
    p = Path(out)
    if fmt in _FOLDER:
        return p.is_dir() and any(p.glob(f"frame_*.{fmt}"))
    return p.exists()


def other_export_files(out: str, fmt: str) -> list[Path]:
    """The files of another export that a frame export into folder ``out`` would mix with
    or rewrite: frames of another format, and a ``frames.json`` when the folder holds no
    ``fmt`` frames (then it is that export's manifest). Empty for file formats."""
    p = Path(out)
    if fmt not in _FOLDER or not p.is_dir():
        return []
    others = sorted(f for f in p.glob("frame_*.*") if f.suffix.lower() != f".{fmt}")
    index = p / "frames.json"
    if index.exists() and not any(p.glob(f"frame_*.{fmt}")):
        others.append(index)
    return others


def unused_destination(out: str, fmt: str) -> str:
    """``out``, or ``out`` with ``-2``, ``-3``… added to its stem, whichever is not there
    yet (a folder for frames, a file otherwise): an export that replaces nothing."""
    p = Path(out)
    stem, suffix = (p.name, "") if fmt in _FOLDER else (p.stem, p.suffix)
    k = 1
    while p.exists():
        k += 1
        p = p.with_name(f"{stem}-{k}{suffix}")
    return str(p)


def default_export_folder() -> str:
    """Where untitled work is exported: the user's Pictures folder if there is one, else
    the home folder (never the process's working directory, which the user cannot see)."""
    from PySide6.QtCore import QStandardPaths

    for kind in (QStandardPaths.StandardLocation.PicturesLocation,
                 QStandardPaths.StandardLocation.HomeLocation):
        folder = QStandardPaths.writableLocation(kind)
        if folder and Path(folder).is_dir():
            return folder
    return str(Path.home())


class ExportOptions:
    """What the dialog collected (plain attributes, handed to ``export_geodesic``)."""

    def __init__(self, out, fmt, n_frames, fps, size, transparent, pingpong, hold_end_s,
                 timing=None, correspondence_step=0, mark_crossings=False, loop=False,
                 colouring="parameter"):
        self.out, self.fmt, self.n_frames, self.fps = out, fmt, n_frames, fps
        self.size, self.transparent, self.pingpong = size, transparent, pingpong
        self.hold_end_s = hold_end_s
        # the document's Timing (easing, held frames; None: linear), lines every k points
        # (0: none), red marks on in-betweens that cross themselves
        self.timing, self.correspondence_step = timing, correspondence_step
        self.mark_crossings = mark_crossings
        self.loop = loop  # the animated SVG repeats forever
        self.colouring = colouring  # "parameter" or "stretch" (|φ′|), as the morph view


def export_job(output: SolveOutput, landmark_params, opts: ExportOptions,
               overwrite: bool, anchor: Anchor = Anchor.CENTROID):
    """The job body exporting ``output`` with ``opts`` (runs on a :class:`JobRunner`).

    ``anchor`` places the in-betweens as the morph view does
    (:func:`~morph_app.model.curves.anchor.anchor_frames`). Progress items are
    ``(frames done, total)``; a cancel stops between two frames.
    """
    landmark_params = list(landmark_params)

    def body(ctx: JobContext) -> list[str]:
        from ...export import export_geodesic
        from ..render import render_frames

        def progress(done, total):
            ctx.check()
            ctx.progress((done, total))

        closed = output.request.source.closed
        bins = None  # by parameter
        if opts.colouring == "stretch":
            from ...model.curves.frame_overlays import stretch_bins

            bins = stretch_bins(output.result.warp, output.frame_params, closed)
        times = None
        if opts.timing is None or opts.timing == Timing():  # uniform: the path as it is
            frames = anchor_frames(output.result.path(int(opts.n_frames)), anchor, closed)
        else:  # the eased schedule: the geodesic at each frame's t, holds included
            schedule = opts.timing.schedule(int(opts.n_frames), float(opts.fps))
            frames = eased_frames(output.result, schedule, anchor, closed)
            times = schedule.t
        paths = export_geodesic(
            frames, opts.out, fmt=opts.fmt, params=output.frame_params,
            closed=output.request.source.closed, landmark_params=landmark_params,
            fps=opts.fps, size=opts.size, transparent=opts.transparent,
            pingpong=opts.pingpong, overwrite=overwrite, hold_end_s=opts.hold_end_s,
            times=times, correspondence_step=int(opts.correspondence_step),
            mark_crossings=bool(opts.mark_crossings), loop=bool(opts.loop), colour_bins=bins,
            progress=progress, renderer=render_frames)
        return [str(p) for p in paths]

    return body


class ExportDialog(QDialog):
    """Options, a progress bar, and Export. ``ask(question) -> bool`` confirms overwrites."""

    def __init__(self, output: SolveOutput, landmark_params, ask, default_dir: str = "",
                 parent=None, anchor: Anchor = Anchor.CENTROID, timing=None,
                 correspondence_step: int = 0, mark_crossings: bool = False,
                 colouring: str = "parameter"):
        super().__init__(parent)
        self.anchor = Anchor(anchor)
        self.timing = timing
        self.setWindowTitle("Export morph")
        self.output = output
        self.landmark_params = list(landmark_params)
        self.ask = ask
        self.runner = JobRunner("export", parent=self)
        self.written: list[str] = []
        self.error: str | None = None

        self.fmt = QComboBox()
        for key, text in _FORMATS:
            self.fmt.addItem(text, key)
        # an absolute path the user can find again, and one no earlier export holds
        folder = Path(default_dir or default_export_folder()).absolute()
        self.path = QLineEdit(unused_destination(str(folder / _DEFAULT_FOLDER), "png"))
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
        self.transparent = QCheckBox("Transparent background (PNG, GIF, SVG, Lottie)")
        self.pingpong = QCheckBox("Ping-pong (GIF, MP4, Lottie, animated SVG)")
        self.loop = QCheckBox("Loop forever (animated SVG; Lottie players loop by default)")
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
        form.addRow("", self.loop)
        form.addRow("Hold the target for", self.hold)
        self.lines = QCheckBox("Correspondence lines (PNG, GIF, MP4), every")
        self.lines.setChecked(correspondence_step > 0)
        self.lines_step = QSpinBox()
        self.lines_step.setRange(1, 100)
        self.lines_step.setValue(correspondence_step or 8)
        self.lines_step.setSuffix(" points")
        lrow = QHBoxLayout()
        lrow.addWidget(self.lines)
        lrow.addWidget(self.lines_step)
        form.addRow("", lrow)
        self.crossings = QCheckBox("Mark in-betweens that cross themselves (PNG, GIF, MP4)")
        self.crossings.setChecked(mark_crossings)
        form.addRow("", self.crossings)
        self.colouring = QComboBox()
        self.colouring.addItem("Parameter (equal colours are matched points)", "parameter")
        self.colouring.addItem("Stretch |φ′| (red stretched, blue compressed)", "stretch")
        self.colouring.setCurrentIndex(max(self.colouring.findData(colouring), 0))
        self.colouring.setToolTip("The curve's colours, as the morph view's \"Colour by\"")
        form.addRow("Colour by", self.colouring)
        if timing is not None:
            form.addRow("Timing", QLabel(timing_words(timing) + " (the Timing panel)"))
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
        self.fmt.currentIndexChanged.connect(self._on_format)
        r = self.runner
        r.sigProgress.connect(lambda _rid, batch: self._on_progress(*batch[-1]))
        r.sigResult.connect(lambda _rid, paths: self._on_done(paths))
        r.sigFailed.connect(lambda _rid, message: self._fail(message))
        r.sigCancelled.connect(lambda _rid: self._fail("cancelled"))
        r.sigBusy.connect(lambda busy: self.export_btn.setEnabled(not busy))

    def options(self) -> ExportOptions:
        return ExportOptions(out=self.path.text().strip(), fmt=self.fmt.currentData(),
                             n_frames=self.n_frames.value(), fps=self.fps.value(),
                             size=(self.width_.value(), self.height_.value()),
                             transparent=self.transparent.isChecked(),
                             pingpong=self.pingpong.isChecked(), hold_end_s=self.hold.value(),
                             timing=self.timing,
                             correspondence_step=(self.lines_step.value()
                                                  if self.lines.isChecked() else 0),
                             mark_crossings=self.crossings.isChecked(),
                             loop=self.loop.isChecked(),
                             colouring=self.colouring.currentData())

    def _on_format(self, _index: int) -> None:
        self.path.setText(name_for_format(self.path.text(), self.fmt.currentData()))

    def _browse(self) -> None:
        fmt = self.fmt.currentData()
        if fmt in _FOLDER:
            path = QFileDialog.getExistingDirectory(self, "Export frames to folder")
        else:
            path, _ = QFileDialog.getSaveFileName(self, "Export to file",
                                                  filter=f"*{suffix_for_format(fmt)}")
        if path:
            self.path.setText(name_for_format(path, fmt))

    def start(self) -> bool:
        """Validate, ask before replacing earlier files, then export in a thread."""
        if self.runner.busy:
            return False
        o = self.options()
        if not o.out:
            self._fail("choose where to export to")
            return False
        overwrite = False
        others = other_export_files(o.out, o.fmt)
        if others:  # never mix with (or rewrite the manifest of) another export
            fresh = unused_destination(o.out, o.fmt)
            kinds = sorted({f.suffix.lstrip(".").upper() for f in others
                            if f.name.startswith("frame_")})
            what = (f"{len(others)} files of another export"
                    + (f" ({', '.join(kinds)} frames)" if kinds else " (its frames.json)"))
            if not self.ask(f"{o.out} holds {what}. Exporting there would mix with it and "
                            f"rewrite its frames.json.\n\nExport to the new folder {fresh} "
                            "instead?"):
                self.status.setText("export cancelled: nothing was written")
                return False
            self.path.setText(fresh)
            o = self.options()
        elif destination_has_files(o.out, o.fmt):
            what = "earlier frames" if o.fmt in _FOLDER else "a file"
            if not self.ask(f"{o.out} already holds {what}. Replace?"):
                self.status.setText("export cancelled: nothing was overwritten")
                return False
            overwrite = True
        self.error = None
        self.progress.setValue(0)
        self.status.setText("exporting…")
        self.runner.submit(export_job(self.output, self.landmark_params, o, overwrite,
                                      self.anchor))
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
        """Wait for a running export to finish (closing the window lets it complete)."""
        return self.runner.wait(ms / 1000.0)

    def done(self, r: int) -> None:  # closing waits for a running export
        self.wait()
        super().done(r)


def open_export_dialog(win) -> ExportDialog | None:
    """File ▸ Export for ``win`` (a MainWindow): the dialog, with the morph as it is shown
    (anchor, timing, correspondence lines, crossings); None, said, if nothing is solved."""
    doc = win.doc
    if doc.output is None:
        win.show_error("Nothing to export", "solve first: there is no morph to export")
        return None
    folder = str(Path(doc.file_path).parent) if doc.file_path else ""
    overlays = win.morph_overlays
    dlg = ExportDialog(doc.output, [p.s0 for p in doc.landmarks], win.ask,
                       default_dir=folder, parent=win, anchor=win.morph_view.anchor_mode,
                       timing=doc.timing, correspondence_step=overlays.correspondence_step,
                       mark_crossings=overlays.marks_crossings,
                       colouring=win.morph_view.colouring)
    dlg.open()
    return dlg


def finish_exports(parent) -> None:
    """Wait for the exports that ``parent``'s dialogs are running (closing the window)."""
    for dlg in parent.findChildren(ExportDialog):
        dlg.wait()
