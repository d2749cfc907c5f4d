"""The desktop app (PySide6 + pyqtgraph): the only layer where Qt lives.

The widgets observe the Qt-free models of :mod:`morph_app.model` (the curves document,
Motion mode, Collection mode) and push edits on an undo stack. The window's shell is at the
top: ``main_window`` wires the views, ``files`` opens and saves, ``docks`` lays the views out,
``modes`` follows the Curves / Motion / Collection tabs, ``file_actions`` opens what the user
gives in its mode, ``screenshot`` writes ``--screenshot`` images for every mode, ``render``
draws export frames offscreen. Each mode's widgets are in their subpackage (``curves``,
``motion``, ``collection``, ``parts``); what the modes share (``jobs``, the one worker
mechanism; ``style``; ``dialogs``; the solver processes) is in ``common``. Importing this
package imports no Qt; ``run_app`` opens the window (see ``app.py``).
"""

__all__ = ["run_app"]


def run_app(files=(), example=None, screenshot=None) -> int:
    from .app import run_app as _run

    return _run(list(files), example, screenshot)
