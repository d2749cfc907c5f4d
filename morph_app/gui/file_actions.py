"""The File menu's actions that span the modes, and its dialogs.

Opening what the user gave in the mode it belongs to: curves and projects (Curves mode),
BVH clips (Motion mode), a folder of curve files (Collection mode), and a pair picked in
Collection mode (back in Curves mode); asking for a file name, then opening or saving.
The functions work through the window's public slots (``show_error``, ``status``,
``push``), its :class:`~morph_app.gui.modes.Modes` and its
:class:`~morph_app.gui.files.FilesController`.
"""

from __future__ import annotations

from pathlib import Path

from ..core.errors import InputError
from ..model.collection.shapes import shared_landmarks
from ..model.curves import edits
from .collection.panel import choose_folder
from .common import dialogs
from .motion.panel import is_motion_file

__all__ = ["open_paths", "open_parts", "open_parts_project", "open_folder", "open_motion",
           "open_pair_in_curves", "open_dialog", "open_curve_dialog", "open_folder_dialog",
           "save_as_dialog", "save_curve_dialog", "accept_file_drag", "dropped_paths"]


def open_paths(win, paths, role: str | None = None) -> bool:
    """A project, one/two curve files, one/two BVH clips or one folder; False if refused."""
    paths = [str(p) for p in paths]
    if any(Path(p).is_dir() for p in paths):
        if len(paths) > 1:
            win.show_error("Cannot open", "open one folder at a time (Collection mode), "
                           "or up to two curve files")
            return False
        return open_folder(win, paths[0])
    if any(is_motion_file(p) for p in paths):
        return open_motion(win, paths)
    if role is None and len(paths) == 2 and open_parts(win, paths):
        return True  # two drawings, one of several parts: the parts view
    return win.files.open_paths(paths, role, current_role=win.canvas.role)


def open_parts(win, paths) -> bool:
    """Two drawings of which one has several parts open in a parts window beside ``win``
    (False when they are not such drawings: they open as curves)."""
    from .parts.window import open_parts_window

    parts = open_parts_window(paths, ask=None if win.no_prompts else win.ask)
    if parts is None:
        return False
    _keep_parts_window(win, parts)
    for p in paths:
        win.files.add_recent(p)
    win.status(f"opened {', '.join(Path(p).name for p in paths)} in a parts window")
    return True


def open_parts_project(win, project, path) -> bool:
    """A project that keeps shapes of several parts, in a parts window beside ``win``."""
    from .parts.window import parts_window_for_project

    try:
        parts = parts_window_for_project(project, path,
                                         ask=None if win.no_prompts else win.ask)
    except InputError as exc:
        win.show_error("Cannot open project", str(exc))
        return False
    _keep_parts_window(win, parts)
    return True


def _keep_parts_window(win, parts) -> None:
    # the main window keeps its parts windows alive; a closed one is let go
    if not hasattr(win, "parts_windows"):
        win.parts_windows = []
    kept = win.parts_windows
    kept.append(parts)
    parts.destroyed.connect(lambda *_: kept.remove(parts) if parts in kept else None)
    parts.no_prompts = win.no_prompts
    parts.show()


def open_folder(win, folder) -> bool:
    """A folder of curve files in Collection mode: map, distances, mean."""
    win.modes.show_collection()
    try:
        win.collection_panel.open_folder(folder)
    except InputError as exc:
        win.show_error("Cannot open folder", str(exc))
        return False
    win.files.add_recent(folder)
    win.status(f"opened {Path(folder).name} in Collection mode: "
               f"{len(win.collection_panel.model)} shapes")
    return True


def open_motion(win, paths) -> bool:
    """One or two BVH clips in Motion mode (two: clips A and B)."""
    paths = [str(p) for p in paths]
    if not all(is_motion_file(p) for p in paths):
        win.show_error("Cannot open", "open BVH clips (Motion mode) or curve files, "
                       "not both at once")
        return False
    win.modes.show_motion()
    try:
        win.motion_panel.open_clips(paths)
    except InputError as exc:
        win.show_error("Cannot open motion", str(exc))
        return False
    for p in paths:
        win.files.add_recent(p)
    win.status(f"opened {', '.join(Path(p).name for p in paths)} in Motion mode")
    return True


def open_pair_in_curves(win, source, target) -> bool:
    """Two shapes picked in Collection mode become the source and the target, with the
    labels both carry as landmark pairs (one undoable step); two shapes of which one has
    several parts open in a parts window instead."""
    if getattr(source, "several", False) or getattr(target, "several", False):
        paths = [source.path, target.path]
        if None not in paths and open_parts(win, [str(p) for p in paths]):
            return True
        win.show_error("Cannot open", f"{source.name} and {target.name}: shapes of several "
                       "parts open from their files in a parts window")
        return False
    win.modes.show_curves()
    win.undo_stack.beginMacro(f"Open {source.name} and {target.name} from the collection")
    try:
        ok = win.files.open_paths([str(source.path), str(target.path)])
        if ok and win.doc.landmarks:  # the old pairs belong to the old curves
            win.push(edits.clear_landmarks(win.doc))
        for s0, s1 in shared_landmarks(source, target) if ok else ():
            win.push(edits.add_landmark(win.doc, s0, s1))
    finally:
        win.undo_stack.endMacro()
    return ok


def open_dialog(win) -> None:
    """File ▸ Open: a project, curve files or BVH clips."""
    paths = dialogs.choose_open_paths(win)
    if paths:
        open_paths(win, paths)


def open_curve_dialog(win, role: str) -> None:
    """File ▸ Open curve as source / target."""
    path = dialogs.choose_curve(win, role)
    if path:
        open_paths(win, [path], role=role)


def open_folder_dialog(win) -> None:
    """File ▸ Open Folder: Collection mode."""
    folder = choose_folder(win)
    if folder:
        open_folder(win, folder)


def save_as_dialog(win) -> bool:
    """File ▸ Save as; False if cancelled or not saved."""
    path = dialogs.choose_save_project(win, win.doc.file_path)
    return bool(path) and win.save_to(path)


def save_curve_dialog(win) -> None:
    """File ▸ Save selected curve (the canvas's role)."""
    role = win.canvas.role
    if win.doc.curve(role) is None:
        win.show_error("Nothing to save", f"there is no {role} curve")
        return
    path = dialogs.choose_save_curve(win, role)
    if path:
        win.files.save_curve(path, role)


def accept_file_drag(ev) -> None:
    """A drag of local files is accepted, anything else refused (``dragEnterEvent``)."""
    if ev.mimeData().hasUrls() and all(u.isLocalFile() for u in ev.mimeData().urls()):
        ev.acceptProposedAction()
    else:
        ev.ignore()


def dropped_paths(ev) -> list[str]:
    """The local files a drop brings (accepted if any)."""
    paths = [u.toLocalFile() for u in ev.mimeData().urls() if u.isLocalFile()]
    if paths:
        ev.acceptProposedAction()
    return paths
