"""Files in the app: examples, projects, curves, drag-and-drop, errors, autosave, export."""

import json

import numpy as np
import pytest
from app_driver import SOLVE_MS, settle
from PySide6.QtCore import QMimeData, QPointF, Qt, QUrl
from PySide6.QtGui import QDropEvent
from PySide6.QtWidgets import QMessageBox

from morph_app.examples import list_examples, load_example
from morph_app.model.curves import edits


def test_every_example_opens_and_solves(window, qtbot):
    names = [ex.name for ex in list_examples()]
    assert {"fig3-elastic", "hands-fingertips", "hands-wrong", "blob-seed-rotation",
            "glyphs-T-Y"} <= set(names)
    for name in names:
        project = load_example(name)
        with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
            assert window.open_example(name)
        settle(qtbot, window)
        doc = window.doc
        assert doc.source.closed == project.source.closed
        assert np.array_equal(doc.source.points, project.source.points)
        assert [(p.s0, p.s1) for p in doc.landmarks] == list(project.landmarks)
        out = doc.output
        assert out.request.source is doc.source and out.request.target is doc.target
        assert np.all(np.isfinite(out.frames)) and out.frames.shape[0] >= 2
        assert window.last_error is None, window.last_error


def test_examples_registry_rejects_unknown_names():
    from morph_app import InputError

    with pytest.raises(InputError, match="known examples: .*hands-fingertips"):
        load_example("no-such-example")


def test_save_and_reopen_a_project(window, qtbot, tmp_path, curves):
    src, tgt = curves
    window.push(edits.change_settings(window.doc, auto_solve=False, lam=12.5, n_samples=60))
    window.push(edits.set_curve(window.doc, "source", src))
    window.push(edits.set_curve(window.doc, "target", tgt))
    window.push(edits.add_landmark(window.doc, 0.3, 0.4))
    assert window.modified
    path = tmp_path / "work.morph.json"
    assert window.save_to(str(path))
    assert not window.modified and window.doc.file_path == str(path)
    data = json.loads(path.read_text())
    assert data["landmarks"] == [[0.3, 0.4]] and data["settings"]["lam"] == 12.5
    # a change, then reopening: asked about, here discarded
    window.push(edits.remove_landmark(window.doc, 0))
    asked = []
    window.ask_unsaved = lambda: asked.append(1) or "discard"
    assert window.open_project(str(path))
    assert asked
    assert [(p.s0, p.s1) for p in window.doc.landmarks] == [(0.3, 0.4)]
    assert window.doc.settings.lam == 12.5
    assert str(path.resolve()) in window.recent_files()
    # saving elsewhere over an existing file asks first
    other = tmp_path / "other.morph.json"
    other.write_text("precious")
    window.ask = lambda q: False
    assert not window.save_to(str(other), confirm_overwrite=True)
    assert other.read_text() == "precious"


def test_bad_files_give_an_error_dialog_not_a_crash(window, qtbot, tmp_path):
    bad = tmp_path / "broken.csv"
    bad.write_text("x,y\n1,2\nthree,4\n")
    assert not window.open_paths([str(bad)])
    boxes = [b for b in window.findChildren(QMessageBox) if b.objectName() == "error_dialog"]
    assert boxes and "broken.csv" in boxes[-1].text()
    assert window.doc.source is None
    proj = tmp_path / "bad.morph.json"
    proj.write_text('{"format": "morph_app project", "version": 99}')
    assert not window.open_paths([str(proj)])
    assert "newer" in window.last_error
    assert not window.open_paths([str(tmp_path / "missing.csv")])
    assert "not found" in window.last_error or "missing" in window.last_error


def test_drop_two_curve_files_sets_source_and_target(window, qtbot, tmp_path, curves):
    src, tgt = curves
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    np.savetxt(a, src.points, delimiter=",")
    np.savetxt(b, tgt.points, delimiter=",")
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(a)), QUrl.fromLocalFile(str(b))])
    ev = QDropEvent(QPointF(50, 50), Qt.DropAction.CopyAction, mime,
                    Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier)
    window.dropEvent(ev)
    qtbot.waitUntil(lambda: window.doc.target is not None, timeout=5000)
    assert np.max(np.abs(window.doc.source.points - src.points)) < 1e-9
    assert np.max(np.abs(window.doc.target.points - tgt.points)) < 1e-9
    window.undo_stack.undo()  # one macro for both
    assert window.doc.source is None and window.doc.target is None
    settle(qtbot, window)


def test_autosave_and_recovery(window, qtbot, tmp_path, curves):
    src, _ = curves
    window.push(edits.change_settings(window.doc, auto_solve=False))
    window.push(edits.set_curve(window.doc, "source", src))
    window.push(edits.add_landmark(window.doc, 0.25, 0.5))
    rec = window.autosave()
    assert rec is not None and rec.is_file() and str(tmp_path) in str(rec)
    # a fresh window (as after a crash) offers the recovery file and restores it
    from morph_app.gui.main_window import MainWindow

    win2 = MainWindow()
    qtbot.addWidget(win2)
    win2.ask = lambda q: "did not close cleanly" in q
    win2.ask_unsaved = lambda: "discard"
    assert win2.offer_recovery()
    assert np.array_equal(win2.doc.source.points, src.points)
    assert [(p.s0, p.s1) for p in win2.doc.landmarks] == [(0.25, 0.5)]
    assert win2.modified
    win2.close()
    window.close()
    assert not rec.exists()  # a clean close removes the recovery file


def test_export_png_frames_asks_before_overwriting(window, qtbot, tmp_path):
    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        window.open_example("fig3-elastic")
    settle(qtbot, window)
    dlg = window.export_dialog()
    out = tmp_path / "frames"
    dlg.path.setText(str(out))
    dlg.n_frames.setValue(4)
    dlg.width_.setValue(64)
    dlg.height_.setValue(48)
    assert dlg.start()
    qtbot.waitUntil(lambda: bool(dlg.written or dlg.error), timeout=SOLVE_MS)
    assert dlg.error is None, dlg.error
    assert len(sorted(out.glob("frame_*.png"))) == 4, dlg.written
    asked = []
    dlg.ask = lambda q: asked.append(q) or False
    assert not dlg.start() and asked  # earlier frames: asked, refused, nothing written
    dlg.ask = lambda q: True
    dlg.written = []
    assert dlg.start()
    qtbot.waitUntil(lambda: bool(dlg.written or dlg.error), timeout=SOLVE_MS)
    assert dlg.error is None
    dlg.wait()
    dlg.close()


def test_screenshot_writes_a_png(qtbot, tmp_path, monkeypatch):
    monkeypatch.setenv("MORPH_APP_RECOVERY_DIR", str(tmp_path))
    from PIL import Image

    from morph_app.gui.app import run_app

    out = tmp_path / "shot.png"
    assert run_app([], "fig3-merge-last", str(out)) == 0
    img = Image.open(out)
    assert img.size[0] >= 1000 and img.size[1] >= 600
    arr = np.asarray(img.convert("RGB"))
    assert arr.std() > 10  # not a blank image
    assert run_app([], "no-such-example", str(tmp_path / "x.png")) != 0
    assert not (tmp_path / "x.png").exists()


def test_settings_are_not_the_users(window):
    path = window.settings.fileName()
    assert path.endswith(".ini") and "morph_app_settings_" in path


def test_a_screenshot_shows_one_tab_bar_per_tabified_group(window, qtbot):
    from PySide6.QtWidgets import QTabBar

    from morph_app.gui.screenshot import hide_stale_tab_bars

    qtbot.wait(50)

    def bars():
        return [tuple(b.tabText(i) for i in range(b.count()))
                for b in window.findChildren(QTabBar)
                if b.parent() is window and b.isVisible()]

    hide_stale_tab_bars(window)
    shown = bars()
    assert shown.count(("Solver", "Timing")) == 1
    assert shown.count(("Landmarks", "Suggest", "Keys")) == 1  # Keys: issue 31's chain
    # the one kept is the one against the Solver dock
    solver = window.docks["Solver"]
    bar = next(b for b in window.findChildren(QTabBar)
               if b.parent() is window and b.isVisible() and b.tabText(0) == "Solver")
    assert abs(bar.geometry().top() - solver.geometry().bottom()) <= 2
