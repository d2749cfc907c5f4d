"""Help ▸ Getting started and Help ▸ About."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import Qt
from PySide6.QtGui import QPixmap
from PySide6.QtWidgets import (
    QDialog,
    QDialogButtonBox,
    QLabel,
    QMessageBox,
    QScrollArea,
    QVBoxLayout,
    QWidget,
)

__all__ = ["GETTING_STARTED_HTML", "PICTURE", "GettingStartedDialog", "show_getting_started",
           "show_about", "about_text"]

# a screenshot of the app after the steps below (File ▸ Examples ▸ fig3-merge-last)
PICTURE = Path(__file__).with_name("getting_started.png")

GETTING_STARTED_HTML = """
<h3>Getting started</h3>
<p>morph-app finds the best correspondence between two curves and shows the morph
between them (the elastic shape-space geodesic). Two ways to begin:</p>
<ol>
<li><b>Look at an example first:</b> <i>File ▸ Examples ▸ fig3-merge-last</i>. The left
view shows the source (blue) and target (orange) with their landmarks, the right view the
morph; drag the time slider under it, or press <b>Space</b> to play.</li>
<li><b>Draw your own:</b> <i>File ▸ New</i> (Ctrl+N), pick <b>Draw</b> (D) in the left
view's tool bar and drag to draw the source. Select <b>Target</b> under the tool bar and
draw the target. The morph appears on the right as soon as both exist.</li>
</ol>
<p><b>Landmarks</b> say which points must correspond: choose <b>Landmark</b> (L), click on
the source (a dashed partner "a?" appears where the match puts it), then click on the
target where the partner belongs. Raise <b>λ</b> in the <a href="panel:Solver">Solver
panel</a> to make soft landmarks pull harder, or choose <b>Hard</b> to pass exactly through
them. The <a href="panel:Landmarks">Landmarks</a> list audits every pair: in
fig3-merge-last it says pair b "costs far more!", the merge of two extrema that the shapes
resist.</p>
<p><b>Export</b> the morph with <i>File ▸ Export</i> (Ctrl+E): PNG or SVG frames, GIF, MP4
or data. <i>Help ▸ Keyboard shortcuts</i> lists every key.</p>
"""


def about_text() -> str:
    from .. import __version__

    return (f"<h3>morph-app {__version__}</h3>"
            "<p>Landmark-guided elastic morphing of curves: the square-root velocity "
            "transform, matched by dynamic programming and gradient descent, with soft or "
            "hard landmarks.</p>"
            "<p>Built with NumPy, Numba, PySide6 (Qt) and pyqtgraph.</p>")


class GettingStartedDialog(QDialog):
    """The steps of a first session beside a screenshot of where they lead."""

    def __init__(self, parent: QWidget | None = None,
                 show_panel: Callable[[str], object] | None = None):
        """``show_panel(name)`` shows and raises the window's panel (dock) of that name: the
        text's links to panels call it."""
        super().__init__(parent)
        self.setWindowTitle("Getting started")
        self.text = QLabel(GETTING_STARTED_HTML)
        self.text.setWordWrap(True)
        self.text.setTextFormat(Qt.TextFormat.RichText)
        self.text.setOpenExternalLinks(False)
        self._show_panel = show_panel
        self.text.linkActivated.connect(self._on_link)
        self.picture = QLabel()
        self.picture.setAlignment(Qt.AlignmentFlag.AlignCenter)
        pix = QPixmap(str(PICTURE)) if PICTURE.is_file() else QPixmap()
        if not pix.isNull():
            self.picture.setPixmap(pix.scaledToWidth(
                720, Qt.TransformationMode.SmoothTransformation))
            self.picture.setToolTip("The app after File ▸ Examples ▸ fig3-merge-last")
        else:
            self.picture.setText("(the picture is not installed)")
        body = QWidget()
        lay = QVBoxLayout(body)
        lay.addWidget(self.text)
        lay.addWidget(self.picture)
        scroll = QScrollArea()
        scroll.setWidget(body)
        scroll.setWidgetResizable(True)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        buttons.rejected.connect(self.reject)
        outer = QVBoxLayout(self)
        outer.addWidget(scroll)
        outer.addWidget(buttons)
        self.resize(780, 720)

    def _on_link(self, link: str) -> None:
        if link.startswith("panel:") and self._show_panel is not None:
            self._show_panel(link.removeprefix("panel:"))

    @property
    def has_picture(self) -> bool:
        p = self.picture.pixmap()
        return p is not None and not p.isNull()


def show_getting_started(win) -> GettingStartedDialog:
    """Help ▸ Getting started: the dialog, with the Solver panel it points to raised in
    front of the Timing panel that shares its place (in the Curves mode)."""
    dlg = GettingStartedDialog(win, show_panel=win.show_panel)
    if not (win.in_motion_mode or win.in_collection_mode):
        win.show_panel("Solver", switch_mode=False)
    dlg.open()
    return dlg


def show_about(win) -> QMessageBox:
    box = QMessageBox(QMessageBox.Icon.NoIcon, "About morph-app", about_text(),
                      QMessageBox.StandardButton.Ok, win)
    box.setTextFormat(Qt.TextFormat.RichText)
    box.open()
    return box
