"""The desktop app (PySide6 + pyqtgraph): the only layer where Qt lives.

The widgets observe the Qt-free models of :mod:`morph_app.model` (the curves document,
Motion mode) and push edits on an undo stack; ``main_window`` wires them, ``files`` and
``scheduler`` are its controllers, ``docks`` lays the views out, ``modes`` follows the
Curves / Motion / Collection tabs, ``file_actions`` opens what the user gives in its mode,
``screenshot`` writes ``--screenshot`` images for every mode, ``jobs`` is the one worker
mechanism (solves, exports, motion blends), ``render`` and ``export`` draw and write export
frames. Importing this package imports no Qt; ``run_app`` opens the window (see ``app.py``).
"""

__all__ = ["run_app"]


def run_app(files=(), example=None, screenshot=None) -> int:
    from .app import run_app as _run

    return _run(list(files), example, screenshot)
