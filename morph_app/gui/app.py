"""Starting the app: ``run_app(files, example, screenshot)`` (called by ``morph-app``)."""

from __future__ import annotations

import gc
import os
import sys

from .screenshot import SCREENSHOT_SIZE

__all__ = ["run_app", "make_app", "SCREENSHOT_SIZE"]

SCREENSHOT_TIMEOUT_S = 300.0


_QT_NOISE = ("propagateSizeHints",)


def _quiet_qt_noise() -> None:
    """Drop Qt's known harmless platform chatter; pass every other message through."""
    from PySide6.QtCore import qInstallMessageHandler

    def handler(_mode, _context, message):
        if not any(n in message for n in _QT_NOISE):
            print(message, file=sys.stderr)

    qInstallMessageHandler(handler)


def make_app():
    """The QApplication (created once)."""
    from PySide6.QtWidgets import QApplication

    # the solver thread runs Python between its numba kernels; a shorter GIL switch
    # interval (default 5 ms) hands the UI thread the GIL sooner, so the window stays smooth
    sys.setswitchinterval(0.0002)
    app = QApplication.instance()
    if app is None:
        _quiet_qt_noise()
        from .motion.skeleton_view3d import share_gl_contexts

        share_gl_contexts()  # before the QApplication, or only the first 3-D view draws
        app = QApplication(sys.argv[:1])
        app.setApplicationName("morph-app")
        app.setOrganizationName("morph_app")
    from .common.heap import collect_on_ui_thread

    collect_on_ui_thread()
    return app


def _fail(message: str) -> int:
    print(f"morph-app: error: {message}", file=sys.stderr)
    return 2


def run_app(files: list[str], example: str | None = None, screenshot: str | None = None) -> int:
    """Open the window (optionally with files or an example) and run until it closes.

    With ``screenshot``: open the window at 1280×800, solve to completion, write the
    window to that PNG and return 0; on any failure print one line and return non-zero
    (2 for a user mistake such as a bad file, 1 otherwise).
    """
    if screenshot and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    files = list(files or [])
    if example and files:
        return _fail("give either files or --example, not both")
    if screenshot:
        from pathlib import Path

        out = Path(screenshot)
        if out.is_dir():
            return _fail(f"{out} is a folder; give the screenshot a file name")
        if out.suffix.lower() not in (".png", ".jpg", ".jpeg", ".bmp"):
            return _fail(f"{out}: the screenshot needs a .png, .jpg or .bmp name")
        if not out.parent.is_dir():
            return _fail(f"{out}: the folder {out.parent} does not exist")
        if not files and not example:
            return _fail("--screenshot needs curve/project files, two BVH clips, a folder "
                         "of curve files or --example NAME")
    app = make_app()
    if not screenshot and not example:  # two drawings of several parts (issue 31)
        from .parts.window import open_parts_window

        parts_window = open_parts_window(files)
        if parts_window is not None:
            parts_window.show()
            return app.exec()
    from .main_window import MainWindow

    # a screenshot never reads (or writes) the saved window layout: it renders the same
    # whatever the last interactive session left
    win = MainWindow(restore_window_state=not screenshot)
    win.no_prompts = bool(screenshot)
    win.resize(*SCREENSHOT_SIZE)
    win.show()
    # the kernels load (or, on an empty numba cache, compile) in the background; solves
    # asked for meanwhile wait for them. Loading them on the first solve instead would
    # freeze the window mid-interaction
    win.scheduler.start_warm_up()
    if example:
        ok = win.open_example(example)
    elif files:
        ok = win.open_paths(files)
    else:
        ok = True
        win.offer_recovery()
    if not ok:
        msg = win.last_error or "could not open the input"
        if screenshot:
            win.close()
            return _fail(msg)
        # interactive: the error dialog is showing; keep the window open
    if not screenshot:
        rc = app.exec()
        # the window is closed and everything it saves is saved: leave the heap out of the
        # interpreter's last collection (a second and a half of tearing down Qt and numba
        # objects one by one), so the process ends within a second of closing
        gc.freeze()
        return rc
    from .screenshot import take_screenshot

    return take_screenshot(app, win, screenshot, SCREENSHOT_TIMEOUT_S)
