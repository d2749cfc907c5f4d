"""The Motion mode panel: bundled clips, blends off the UI thread, timelines with undoable
feature edits, one playhead for every view, options, export.

Offscreen there is no OpenGL: the panel shows the 2-D side view and the 3-D tests skip
(run ``DISPLAY=:98 QT_QPA_PLATFORM=xcb python3 -m pytest tests/gui/motion/test_gui_motion_panel.py``
under Xvfb to include them)."""

from pathlib import Path

import numpy as np
import pytest
from PySide6.QtWidgets import QApplication

from morph_app.gui.motion.skeleton_view3d import bone_segments, opengl_available, share_gl_contexts
from morph_app.motion import (
    analyze_gait,
    blend_motions,
    detect_knee_crossings,
    foot_tracks,
    forward_kinematics,
    read_bvh,
)

if QApplication.instance() is None:  # before pytest-qt makes it: GL views share shaders
    share_gl_contexts()

RES = Path(__file__).resolve().parents[3] / "resources" / "motion"
A, B = RES / "walk_a.bvh", RES / "walk_b_delayed.bvh"
FIG5 = "Fig. 5: walk_a + walk_b_delayed"


@pytest.fixture
def panel(qtbot):
    from morph_app.gui.motion.panel import MotionPanel

    def finish(w):  # before pytest-qt closes and deletes the panel: a blend may still run
        w.set_playing(False)
        qtbot.waitUntil(w.wait_idle, timeout=30000)

    p = MotionPanel()
    qtbot.addWidget(p, before_close_func=finish)
    p.resize(1200, 720)
    p.show()
    return p


def _settle(qtbot, panel):
    qtbot.waitUntil(lambda: panel.wait_idle() and panel.result is not None, timeout=60000)


@pytest.fixture
def loaded(qtbot, panel):
    with qtbot.waitSignal(panel.sigBlendReady, timeout=60000):
        panel.open_bundled(FIG5)
    _settle(qtbot, panel)
    return panel


def test_bundled_pair_blends_like_the_library(qtbot, loaded):
    panel = loaded
    a, b = read_bvh(A), read_bvh(B)
    np.testing.assert_allclose(panel.timelines["A"].feature_times,
                               detect_knee_crossings(a).times)
    np.testing.assert_allclose(panel.timelines["B"].feature_times,
                               detect_knee_crossings(b).times)
    assert [c[:2] for c in panel.model.figure("A").contacts] == \
        [(c.start, c.end) for c in panel.timelines["A"].contacts]
    panel.set_method("linear")
    panel.set_t(0.3)
    _settle(qtbot, panel)
    assert panel.result.method.value == "linear" and panel.result.t == pytest.approx(0.3)
    expect = blend_motions(a, b, 0.3, "linear").motion
    np.testing.assert_allclose(panel.result.motion.channels, expect.channels, atol=1e-9)
    tracks = foot_tracks(expect, floor="clip")
    for f in ("L", "R"):
        x, y = panel.foot_items[f].getData()
        np.testing.assert_allclose(x, tracks[f].ankle[:, 2], atol=1e-9)
        np.testing.assert_allclose(y, tracks[f].ankle[:, 1], atol=1e-9)
    assert "linear, t = 0.30" in panel.status_text and "energy" in panel.status_text
    panel.set_method("features")
    panel.set_t(0.5)
    _settle(qtbot, panel)
    assert analyze_gait(panel.result.motion).alternation_errors == 0
    assert f"blend {panel.result.motion.n_frames} frames" in panel.status_text


def test_dragging_a_feature_reblends_and_undoes(qtbot, loaded):
    panel = loaded
    tl = panel.timelines["A"]
    before = tl.feature_times
    tl.move_feature(0, 1.2)  # as a drag ends
    _settle(qtbot, panel)
    assert panel.model.features("A")[0] == pytest.approx(1.2)
    assert panel.result.alignment.features[0].times[0] == pytest.approx(1.2)
    assert panel.undo_stack.undoText() == "move feature 1 of clip A"
    panel.undo_stack.undo()
    _settle(qtbot, panel)
    np.testing.assert_allclose(tl.feature_times, before)
    np.testing.assert_allclose(panel.result.alignment.features[0].times, before)
    panel.undo_stack.redo()
    assert tl.feature_times[0] == pytest.approx(1.2)


def test_feature_pairs_added_at_the_playhead_and_removed(qtbot, loaded):
    panel = loaded
    fa, fb = panel.feature_times()
    panel.playhead.seek(0.5 * panel.playhead.duration)
    at = panel.clip_times()
    panel.add_feature_pair()
    _settle(qtbot, panel)
    na, nb = panel.feature_times()
    assert len(na) == len(fa) + 1 and len(nb) == len(fb) + 1
    assert min(abs(np.array(na) - at["A"])) < 1e-9
    assert min(abs(np.array(nb) - at["B"])) < 1e-9
    assert len(panel.result.alignment.features[0]) == len(fa) + 1
    panel.remove_feature_pair()  # the pair nearest the playhead: the one just added
    _settle(qtbot, panel)
    np.testing.assert_allclose(panel.feature_times()[0], fa)
    panel.undo_stack.undo()
    panel.undo_stack.undo()
    np.testing.assert_allclose(panel.feature_times()[0], fa)
    assert panel.undo_stack.index() == 0  # loading itself is no edit to undo


def test_unpaired_features_blend_with_a_warning(qtbot, loaded):
    """As many feature times in A as in B no more: the CLI's fallback (pairs in order, a
    warning in the status bar), never a dead end."""
    panel = loaded
    fa, fb = panel.feature_times()
    with qtbot.waitSignal(panel.sigBlendReady, timeout=60000):
        panel.edit_features({"A": fa[1:]})
    _settle(qtbot, panel)
    assert panel.error_box is None or not panel.error_box.isVisible()
    assert "warning: clip A has 2 given feature times, clip B 3" in panel.status_text
    assert len(panel.model.output.alignment.features[0]) == 2
    # outside the clip: refused before anything changes, nothing on the undo stack
    n = panel.undo_stack.count()
    assert not panel.edit_features({"B": [*fb, 99.0]})
    assert panel.undo_stack.count() == n and panel.feature_times()[1] == fb


def test_one_playhead_drives_every_view(qtbot, loaded):
    panel = loaded
    out = panel.model.output
    view = panel.skeleton_view
    assert [c.name for c in view.clips] == ["A", "B", "blend"]
    t = 0.4 * panel.playhead.duration
    panel.playhead.seek(t)
    times = panel.clip_times()
    a, b = read_bvh(A), read_bvh(B)
    # each clip shows the instant the blend takes from it
    assert times["A"] == pytest.approx(np.interp(t, out.times.shared, out.times.a))
    for k, (name, motion) in enumerate((("A", a), ("B", b))):
        clip = view.clips[k]
        frame = clip.frame_at(t)
        assert frame == int(np.floor(times[name] / motion.frame_time + 1e-6))
        assert panel.timelines[name].playhead_line.value() == pytest.approx(times[name])
    # play: the blend moves on its own clock, the same items get new data
    panel.set_playing(True)
    qtbot.waitUntil(lambda: panel.playhead.time > t + 0.3 or panel.playhead.time < t,
                    timeout=10000)
    panel.set_playing(False)
    blend = view.clips[2]
    pose = forward_kinematics(panel.result.motion).positions[blend.frame_at(
        panel.playhead.time)]
    _check_drawn(view, 2, pose)


def _check_drawn(view, k, pose):
    """Clip ``k`` is drawn in ``pose`` (as laid out) by either view."""
    from morph_app.gui.motion.skeleton_view3d import SkeletonSideView, to_gl

    if isinstance(view, SkeletonSideView):
        seg = bone_segments(pose + view.offsets[k], view.clips[k].parents)
        x, y = view.bones[k].getData()
        np.testing.assert_allclose(x, seg[:, 2], atol=1e-9)
        np.testing.assert_allclose(y, seg[:, 1], atol=1e-9)
    else:
        sc = view.scene3d
        np.testing.assert_allclose(sc.joints[k].pos, to_gl(pose + sc.offsets[k]), atol=1e-9)


def test_options_panel_writes_the_settings(qtbot, loaded):
    panel = loaded
    opts = panel.options
    opts.free_ends.setChecked(True)
    assert panel.model.settings.free_ends and opts.min_overlap.isEnabled()
    assert not opts.cyclic.isEnabled()
    opts.free_ends.setChecked(False)
    opts.samples.setValue(120)
    assert panel.model.settings.n_samples == 120
    opts.samples.setValue(opts.samples.minimum())
    assert panel.model.settings.n_samples is None
    with qtbot.waitSignal(opts.sigMessage) as sig:
        opts.feet.setText("LeftFoot,Nope")
        opts.feet.editingFinished.emit()
    assert "Nope" in sig.args[0] and panel.model.settings.feet is None
    assert opts.feet.text() == ""  # shows what is in force
    opts.feet.setText("LeftFoot,RightFoot")
    opts.feet.editingFinished.emit()
    assert panel.model.settings.feet == ("LeftFoot", "RightFoot")
    opts.method.setCurrentIndex(opts.method.findData("reparam"))
    _settle(qtbot, panel)
    assert panel.result.method.value == "reparam"
    assert panel.result.alignment.features is None


def test_side_view_switch_keeps_the_clips(qtbot, loaded):
    from morph_app.gui.motion.skeleton_view3d import SkeletonSideView

    panel = loaded
    if not opengl_available():
        assert isinstance(panel.skeleton_view, SkeletonSideView)
        assert not panel.side_view_box.isEnabled()
        pytest.skip("offscreen has no OpenGL: the side view is the only view here")
    panel.side_view_box.setChecked(True)
    assert isinstance(panel.skeleton_view, SkeletonSideView)
    assert [c.name for c in panel.skeleton_view.clips] == ["A", "B", "blend"]
    panel.side_view_box.setChecked(False)
    assert not isinstance(panel.skeleton_view, SkeletonSideView)


def _needs_opengl():
    if not opengl_available():
        pytest.skip("no OpenGL context offscreen (QT_QPA_PLATFORM=offscreen); run under "
                    "Xvfb with QT_QPA_PLATFORM=xcb")


def test_3d_view_updates_on_play(qtbot, loaded):
    _needs_opengl()
    from morph_app.gui.motion.skeleton_view3d import SkeletonView3D, to_gl

    panel = loaded
    view = panel.skeleton_view
    assert isinstance(view, SkeletonView3D)
    panel.playhead.seek(0.0)
    qtbot.wait(50)
    before = view.grab_frame()
    panel.playhead.seek(0.5 * panel.playhead.duration)
    qtbot.wait(50)
    after = view.grab_frame()
    assert before != after
    sc = view.scene3d
    blend = sc.clips[2]
    pose = blend.positions[blend.frame_at(panel.playhead.time)] + sc.offsets[2]
    np.testing.assert_allclose(sc.joints[2].pos, to_gl(pose))


def test_export(qtbot, loaded, tmp_path):
    panel = loaded
    out = tmp_path / "blend.bvh"
    panel.export_bvh(out)
    np.testing.assert_array_equal(read_bvh(out).channels, panel.result.motion.channels)
    files = panel.export_frames(tmp_path / "frames", size=(160, 90))
    assert len(files) == panel.result.motion.n_frames + 1
    from PIL import Image

    im = np.asarray(Image.open(files[panel.result.motion.n_frames // 2]))
    assert im.shape == (90, 160, 3) and im.min() < 100  # something was drawn


def test_one_clip_then_the_other(qtbot, panel):
    panel.open_clips([A])
    assert panel.model.clips["B"] is None and "load clip B" in panel.status_text
    assert [c.name for c in panel.skeleton_view.clips] == ["A"]
    with qtbot.waitSignal(panel.sigBlendReady, timeout=60000):
        panel.open_clips([B])
    _settle(qtbot, panel)
    assert panel.model.names == {"A": "walk_a.bvh", "B": "walk_b_delayed.bvh"}


def test_the_3d_view_is_a_gl_window_not_a_gl_widget(qtbot, loaded):
    # one QOpenGLWidget anywhere in the main window makes Qt compose every repaint of the
    # whole window through OpenGL (about 8 ms per repaint under X with software GL)
    _needs_opengl()
    from PySide6.QtOpenGL import QOpenGLWindow
    from PySide6.QtOpenGLWidgets import QOpenGLWidget

    panel = loaded
    view = panel.skeleton_view
    assert isinstance(view.view, QOpenGLWindow)
    assert not panel.findChildren(QOpenGLWidget)
    assert view.view_widget.isVisible() and view.view.isExposed()
    # it draws the scene: the rendered frame is not only the background
    image = view.grab_frame()
    bg = image.pixelColor(2, 2)
    assert any(image.pixelColor(x, y) != bg for x in range(0, image.width(), 7)
               for y in range(0, image.height(), 7))


def test_the_3d_grab_shows_the_view_as_it_stands_now(qtbot, loaded):
    # a GL window's framebuffer holds its last frame only until the next swap: the grab
    # draws the frame itself, so a change just made shows without any event processed
    _needs_opengl()
    view = loaded.skeleton_view
    qtbot.wait(50)
    before = view.grab_frame()
    view.view.setCameraPosition(azimuth=view.view.opts["azimuth"] + 90)
    after = view.grab_frame()
    assert after != before
    assert view.hint.isVisible() and "orbit" in view.hint.text()
