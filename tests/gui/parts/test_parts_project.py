"""The parts view's work saved and opened from the app: File ▸ Save / Open of a project
that keeps two shapes of several parts, their pins and part landmarks (issue 31)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PySide6.QtWidgets import QFileDialog

import morph_app as ma
from morph_app.io import load_project, save_project
from morph_app.io.svg import shape_to_svg

T = np.linspace(0, 2 * np.pi, 40, endpoint=False)


def ring(r, x, y, cw=False, squash=1.0, params=None):
    t = -T if cw else T
    return ma.Curve(np.c_[x + r * np.cos(t), y + squash * r * np.sin(t)], closed=True,
                    params=params)


def eight_like(scale=1.0, holes_lower_first=False):
    warped = np.sort(np.random.default_rng(3).uniform(0, 1, len(T) - 1))
    parts = [ring(1.0 * scale, 0, 0, squash=2.0, params=np.r_[0.0, warped]),
             ring(0.4 * scale, 0, 0.9 * scale, cw=True),
             ring(0.5 * scale, 0, -0.9 * scale, cw=True)]
    return [parts[0], parts[2], parts[1]] if holes_lower_first else parts


def solved(qtbot, win):
    qtbot.waitUntil(lambda: win.view.result is not None and not win.view.busy(),
                    timeout=120_000)
    return win.view.result


@pytest.fixture
def parts_window(qtbot):
    from morph_app.gui.parts.view import PartsView
    from morph_app.gui.parts.window import PartsWindow

    view = PartsView(eight_like(), eight_like(1.2, holes_lower_first=True),
                     [((0, 0.0), (0, 0.25))], source_holes=[False, True, True],
                     target_holes=[False, True, True], n_samples=24, lam=2.0)
    win = PartsWindow(view)
    win.no_prompts = True
    qtbot.addWidget(win)
    win.resize(900, 500)
    win.show()
    solved(qtbot, win)
    yield win
    win.close()


def same_parts(a, b):
    assert len(a) == len(b)
    for ca, cb in zip(a, b, strict=True):
        assert ca.closed == cb.closed
        assert np.array_equal(ca.points, cb.points) and np.array_equal(ca.params, cb.params)


def test_save_as_then_open_gives_the_same_parts_pins_and_pairing(parts_window, qtbot,
                                                                  tmp_path, monkeypatch):
    win = parts_window
    lower_target = win.view.target_parts[1].points.mean(axis=0) + [win.view._offsets[2], 0]
    with qtbot.waitSignal(win.view.solved, timeout=120_000):
        win.view.drop_on(1, lower_target)       # the upper source hole onto the lower one
    assert win.modified and win.windowTitle().endswith("* (parts)")
    pairs = list(win.result.pairs)
    assert (1, 1) in pairs
    name = tmp_path / "b8"                     # the suffix is added
    monkeypatch.setattr(QFileDialog, "getSaveFileName",
                        staticmethod(lambda *a, **k: (str(name), SAVE)))
    win.save_action.trigger()                  # File ▸ Save of an untitled window: Save As
    path = tmp_path / "b8.morph.json"
    assert win.file_path == str(path) and not win.modified
    assert "b8.morph.json" in win.windowTitle() and "*" not in win.windowTitle()

    doc = json.loads(path.read_text())
    assert doc["version"] == 2 and doc["shapes"]["pins"] == [[1, 1]]
    assert [p["hole"] for p in doc["shapes"]["source"]] == [False, True, True]
    project = load_project(path)
    same_parts(project.shapes.source.parts, win.view.source_parts)
    same_parts(project.shapes.target.parts, win.view.target_parts)
    assert project.shapes.part_landmarks == [((0, 0.0), (0, 0.25))]
    assert project.settings == {"n_samples": 24, "lam": 2.0}

    # File ▸ Open in a fresh window: the same parts, pins and pairing
    from morph_app.gui.parts.window import open_parts_window

    other = open_parts_window([str(path)])
    other.no_prompts = True
    qtbot.addWidget(other)
    res = solved(qtbot, other)
    assert res.pairs == pairs and other.view.pins == [(1, 1)]
    same_parts(other.view.source_parts, win.view.source_parts)
    assert other.view.source_holes == [False, True, True]
    assert other.view.settings == {"n_samples": 24, "lam": 2.0}
    assert other.view.part_landmarks() == [((0, 0.0), (0, 0.25))]
    np.testing.assert_array_equal(res.costs, win.result.costs)
    other.close()


SAVE = "morph_app project (*.morph.json)"


def test_file_open_replaces_the_view_and_save_writes_back(parts_window, qtbot, tmp_path,
                                                          monkeypatch):
    from morph_app.io.project import Project, ProjectShapes
    from morph_app.io.svg import ShapeParts

    src = eight_like(1.0)
    tgt = eight_like(0.8)
    shapes = ProjectShapes(ShapeParts(src, [False, True, True], [0, 0, 0]),
                           ShapeParts(tgt, [False, True, True], [0, 1, 1]),
                           pins=[(2, None)])
    path = tmp_path / "saved.morph.json"
    save_project(path, Project(shapes=shapes, settings={"n_samples": 20}, name="kept"))
    before = path.read_bytes()
    monkeypatch.setattr(QFileDialog, "getOpenFileNames",
                        staticmethod(lambda *a, **k: ([str(path)], "")))
    old_view = parts_window.view
    parts_window.open_action.trigger()         # File ▸ Open
    assert parts_window.view is not old_view and parts_window.file_path == str(path)
    res = solved(qtbot, parts_window)
    assert (2, None) in res.pairs and parts_window.view.pins == [(2, None)]
    assert parts_window.view.target_elements == [0, 1, 1]
    parts_window.save_action.trigger()         # File ▸ Save: back where it came from
    assert path.read_bytes() == before         # nothing lost, nothing drifted


def test_opening_a_two_curve_project_in_the_parts_window_is_refused(parts_window, tmp_path):
    from morph_app.io.project import Project

    path = tmp_path / "curves.morph.json"
    save_project(path, Project(source=ring(1, 0, 0), target=ring(2, 0, 0)))
    view = parts_window.view
    assert not parts_window.open_paths([str(path)])
    assert "two curves" in parts_window.last_error and parts_window.view is view
    assert not parts_window.open_paths([str(tmp_path / "a.svg")])
    assert "one project" in parts_window.last_error


def test_a_failed_save_keeps_the_old_file_and_says_why(parts_window, tmp_path, monkeypatch):
    from morph_app.io import atomic

    path = tmp_path / "p.morph.json"
    assert parts_window.save_to(path)
    before = path.read_bytes()
    parts_window.view.pins = [(2, None)]       # unsaved work

    def boom(*args, **kwargs):
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(atomic.os, "replace", boom)
    assert not parts_window.save()
    assert "disk full" in parts_window.last_error and path.read_bytes() == before
    assert parts_window.modified


def test_the_main_window_opens_a_parts_project_in_a_parts_window(window, qtbot, tmp_path):
    from morph_app.io.project import Project, ProjectShapes
    from morph_app.io.svg import ShapeParts

    shapes = ProjectShapes(ShapeParts(eight_like(), [False, True, True], [0, 0, 0]),
                           ShapeParts(eight_like(1.1), [False, True, True], [0, 0, 0]),
                           pins=[(1, 2)])
    path = tmp_path / "parts.morph.json"
    save_project(path, Project(shapes=shapes, settings={"n_samples": 20}))
    source_before = window.doc.source
    assert window.open_paths([str(path)])      # File ▸ Open, drag-and-drop, command line
    assert len(window.parts_windows) == 1
    parts = window.parts_windows[0]
    qtbot.addWidget(parts)
    res = solved(qtbot, parts)
    assert (1, 2) in res.pairs and parts.file_path == str(path)
    assert window.doc.source is source_before  # the curves document is untouched
    assert str(path.resolve()) in window.files.recent_files()
    # the recent-files route (open_project) goes the same way
    assert window.open_project(str(path)) and len(window.parts_windows) == 2
    qtbot.addWidget(window.parts_windows[1])
    solved(qtbot, window.parts_windows[1])
    # two drawings of several parts through the main window: a parts window too
    (tmp_path / "a.svg").write_text(shape_to_svg(eight_like()))
    (tmp_path / "b.svg").write_text(shape_to_svg(eight_like(1.3)))
    assert window.open_paths([str(tmp_path / "a.svg"), str(tmp_path / "b.svg")])
    assert len(window.parts_windows) == 3
    qtbot.addWidget(window.parts_windows[2])
    solved(qtbot, window.parts_windows[2])
    assert "a.svg → " in window.parts_windows[2].windowTitle()
    for w in list(window.parts_windows):
        w.close()


def test_landmarks_added_in_the_window_are_saved(parts_window, qtbot, tmp_path):
    win = parts_window
    view = win.view
    assert not win.modified
    src = view.source_parts[2].points[3] + [view._offsets[0], 0.0]
    dst = view.target_parts[1].points[5] + [view._offsets[2], 0.0]   # the lower hole
    with qtbot.waitSignal(view.solved, timeout=120_000):
        assert view.add_landmark_between(src, dst)
    assert win.modified and "*" in win.windowTitle()
    path = tmp_path / "lm.morph.json"
    assert win.save_to(path) and not win.modified
    saved = load_project(path).shapes.part_landmarks
    assert saved == view.part_landmarks() and ((2, float(view.source_parts[2].params[3])),
                                               (1, float(view.target_parts[1].params[5]))) \
        in saved


def test_unsaved_work_is_autosaved_and_offered_back(parts_window, qtbot, tmp_path,
                                                     monkeypatch):
    from morph_app.gui.parts.window import parts_window_for_project
    from morph_app.io.project import recovery_path

    monkeypatch.setenv("MORPH_APP_RECOVERY_DIR", str(tmp_path / "state"))
    win = parts_window
    assert win.autosave() is None              # nothing unsaved: nothing written
    path = tmp_path / "work.morph.json"
    assert win.save_to(path)
    win.view.pins = [(2, None)]                # unsaved work
    rec = win.autosave()
    assert rec == recovery_path(str(path)) and rec.is_file()
    assert load_project(rec).shapes.pins == [(2, None)]
    assert load_project(path).shapes.pins == []
    # a later start (the window went without saving): the autosave is offered
    asked = []
    again = parts_window_for_project(load_project(path), str(path),
                                     ask=lambda q: asked.append(q) or True)
    again.no_prompts = True
    qtbot.addWidget(again)
    assert asked and "work.morph.json has autosaved work" in asked[0]
    assert again.view.pins == [(2, None)] and again.modified and "*" in again.windowTitle()
    solved(qtbot, again)
    declined = parts_window_for_project(load_project(path), str(path), ask=lambda q: False)
    declined.no_prompts = True
    qtbot.addWidget(declined)
    assert declined.view.pins == [] and not declined.modified
    solved(qtbot, declined)
    declined.close()
    assert rec.is_file()                        # not its autosave to remove
    # saving the recovered work removes the autosave
    assert again.save_to(path) and not rec.exists()
    assert load_project(path).shapes.pins == [(2, None)]
    again.close()
    # an untitled window autosaves to the state folder, apart from the main window's
    untitled = parts_window_for_project(load_project(path), None)
    untitled.no_prompts = True
    qtbot.addWidget(untitled)
    untitled.view.pins = []
    target = untitled.autosave()
    assert target.parent == tmp_path / "state"
    assert target.name == "untitled-parts.morph.json.autosave"
    solved(qtbot, untitled)
    untitled.close()                            # discarded on purpose: removed
    assert not target.exists()
