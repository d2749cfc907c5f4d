"""The desktop app (PySide6 + pyqtgraph). ``run_app`` opens the window (see ``app.py``).

Importing this package imports no Qt: ``document``, ``edits``, and ``mouse`` are
Qt-free and tested without a QApplication; the widgets live in their own modules.
"""

__all__ = ["run_app"]


def run_app(files=(), example=None, screenshot=None) -> int:
    from .app import run_app as _run

    return _run(list(files), example, screenshot)
