"""Motion mode in the app: BVH clips from the command line, File ▸ Open and drag-and-drop,
the status bar, undo in Motion mode, Space, and ``--screenshot`` of Motion mode."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QMimeData, QPointF, Qt, QUrl
from PySide6.QtGui import QDropEvent
from PySide6.QtWidgets import QApplication

from morph_app.gui.motion.skeleton_view3d import share_gl_contexts

if QApplication.instance() is None:  # before pytest-qt makes it: GL views share shaders
    share_gl_contexts()

ROOT = Path(__file__).resolve().parents[3]
A = ROOT / "resources" / "motion" / "walk_a.bvh"
B = ROOT / "resources" / "motion" / "walk_b_delayed.bvh"
CMU = ROOT / "tests" / "data" / "cmu_07_01_walk_30fps.bvh"


def _blended(qtbot, window):
    panel = window.motion_panel
    qtbot.waitUntil(lambda: panel.wait_idle() and panel.result is not None, timeout=60000)
    return panel


def test_two_clips_open_motion_mode_and_the_status_bar_reports_the_blend(qtbot, window):
    assert window.open_paths([str(A), str(B)])
    assert window.in_motion_mode
    panel = _blended(qtbot, window)
    r = panel.result
    text = window.result_label.text()
    assert text.startswith(f"Motion: blend {r.motion.n_frames} frames")
    assert f"{r.method.value}, t = 0.50" in text
    assert f"energy {r.alignment.energy:.4g}" in text and "solve" in text
    assert str(A.resolve()) in window.recent_files()
    # Curves mode gets its own result line back; Motion mode its own again
    window.tabs.setCurrentIndex(0)
    assert window.result_label.text() == "no result yet"
    window.tabs.setCurrentWidget(panel)
    assert window.result_label.text() == text


def test_undo_and_space_act_on_motion_mode(qtbot, window):
    window.open_paths([A, B])
    panel = _blended(qtbot, window)
    before = panel.timelines["A"].feature_times
    panel.timelines["A"].move_feature(1, before[1] + 0.1)
    assert not window.modified  # motion edits are not the curve project's
    assert window.menus.undo.isEnabled()
    window.menus.undo.trigger()
    np.testing.assert_allclose(panel.timelines["A"].feature_times, before)
    window.menus.redo.trigger()
    assert panel.timelines["A"].feature_times[1] == pytest.approx(before[1] + 0.1)
    window.tabs.setCurrentIndex(0)  # Curves mode: the curves' (empty) stack
    assert not window.menus.undo.isEnabled()
    window.tabs.setCurrentWidget(panel)
    window.menus.play.trigger()
    assert panel.playhead.playing
    window.menus.play.trigger()
    assert not panel.playhead.playing
    qtbot.waitUntil(panel.wait_idle, timeout=60000)


def test_mismatched_skeletons_are_reported(qtbot, window):
    assert not window.open_paths([A, CMU])
    assert "different skeletons" in window.last_error
    assert window.motion_panel.result is None


def test_clips_and_curves_together_are_refused(window, tmp_path):
    curve = tmp_path / "c.csv"
    curve.write_text("0,0\n1,1\n2,0\n")
    assert not window.open_paths([A, curve])
    assert "not both" in window.last_error
    assert not window.open_paths([A, B, A])
    assert "3 BVH files" in window.last_error


def test_dropping_two_clips_opens_motion_mode(qtbot, window):
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(A)), QUrl.fromLocalFile(str(B))])
    ev = QDropEvent(QPointF(300, 300), Qt.DropAction.CopyAction, mime,
                    Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier)
    window.dropEvent(ev)
    qtbot.waitUntil(lambda: window.in_motion_mode, timeout=5000)
    panel = _blended(qtbot, window)
    assert panel.model.names == {"A": A.name, "B": B.name}


def test_picker_opens_a_bundled_pair(qtbot, window):
    panel = window.motion_panel
    window.tabs.setCurrentWidget(panel)
    index = panel.picker.findText("Fig. 6: obstacle_low + obstacle_high")
    panel.picker.activated.emit(index)
    _blended(qtbot, window)
    assert panel.model.names == {"A": "obstacle_low.bvh", "B": "obstacle_high.bvh"}
    assert panel.picker.currentIndex() == 0  # back to the prompt


def _run_cli(args, tmp_path, platform="offscreen"):
    env = dict(os.environ, QT_QPA_PLATFORM=platform, MORPH_APP_NO_SETTINGS="1",
               MORPH_APP_RECOVERY_DIR=str(tmp_path / "recovery"))
    return subprocess.run([sys.executable, "-m", "morph_app", *map(str, args)], env=env,
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)


def _colour_pixels(path, rgb, tol=40):
    from PIL import Image

    im = np.asarray(Image.open(path).convert("RGB")).astype(int)
    return int((np.abs(im - np.array(rgb)).max(axis=2) < tol).sum()), im.shape


def test_screenshot_of_motion_mode(tmp_path):
    from morph_app.gui.motion.panel import CLIP_COLORS

    out = tmp_path / "motion.png"
    proc = _run_cli([A, B, "--screenshot", out], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == str(out)
    # the clips are drawn in their colours (A blue, B orange)
    for name in ("A", "B"):
        rgb = [round(255 * c) for c in CLIP_COLORS[name][:3]]
        count, shape = _colour_pixels(out, rgb)
        assert count > 200, name
    assert shape[:2] == (800, 1280)


def test_screenshot_of_one_clip_is_a_user_mistake(tmp_path):
    proc = _run_cli([A, "--screenshot", tmp_path / "x.png"], tmp_path)
    assert proc.returncode == 2 and "two BVH clips" in proc.stderr
    proc = _run_cli([A, CMU, "--screenshot", tmp_path / "x.png"], tmp_path)
    assert proc.returncode == 2 and "different skeletons" in proc.stderr
    assert not (tmp_path / "x.png").exists()


def test_screenshot_with_the_3d_view(tmp_path):
    """Under X (``DISPLAY`` set, xcb): the 3-D view's picture is painted into the window's."""
    if not os.environ.get("DISPLAY"):
        pytest.skip("needs an X display with OpenGL (e.g. Xvfb); offscreen has no GL")
    from morph_app.gui.motion.panel import CLIP_COLORS

    out = tmp_path / "motion3d.png"
    proc = _run_cli([A, B, "--screenshot", out], tmp_path, platform="xcb")
    assert proc.returncode == 0, proc.stderr
    rgb = [round(255 * c) for c in CLIP_COLORS["B"][:3]]
    assert _colour_pixels(out, rgb)[0] > 200
