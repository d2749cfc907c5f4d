"""The Motion mode panel: load the bundled clips, blend off the UI thread, features, export."""

from pathlib import Path

import numpy as np
import pytest

from morph_app.motion import (
    analyze_gait,
    blend_motions,
    detect_knee_crossings,
    foot_tracks,
    read_bvh,
)

RES = Path(__file__).resolve().parents[2] / "resources" / "motion"
A, B = RES / "walk_a.bvh", RES / "walk_b_delayed.bvh"


@pytest.fixture
def panel(qtbot):
    from morph_app.gui.motion_panel import MotionPanel

    p = MotionPanel()
    qtbot.addWidget(p)
    p.resize(1200, 700)
    p.show()
    yield p
    p.set_playing(False)
    qtbot.waitUntil(p.wait_idle, timeout=30000)


def _settle(qtbot, panel):
    qtbot.waitUntil(lambda: panel.wait_idle() and panel.result is not None, timeout=30000)


def test_load_blend_and_foot_trajectories(qtbot, panel):
    with qtbot.waitSignal(panel.sigBlendReady, timeout=30000):
        panel.load(A, B)
    _settle(qtbot, panel)
    a, b = read_bvh(A), read_bvh(B)
    # features detected on both timelines
    np.testing.assert_allclose(panel.clips["A"].feature_times(), detect_knee_crossings(a).times)
    np.testing.assert_allclose(panel.clips["B"].feature_times(), detect_knee_crossings(b).times)
    assert len(panel.clips["A"].markers) == 3
    # change method and t: the plot items get the foot trajectories of that blend
    panel.set_method("linear")
    panel.set_t(0.3)
    _settle(qtbot, panel)
    assert panel.result.method.value == "linear" and panel.result.t == pytest.approx(0.3)
    expect = foot_tracks(blend_motions(a, b, 0.3, "linear").motion, floor="clip")
    for f in ("L", "R"):
        x, y = panel.foot_items[f].getData()
        np.testing.assert_allclose(x, expect[f].ankle[:, 2], atol=1e-9)
        np.testing.assert_allclose(y, expect[f].ankle[:, 1], atol=1e-9)
    panel.set_method("features")
    panel.set_t(0.5)
    _settle(qtbot, panel)
    assert panel.result.method.value == "features"
    assert analyze_gait(panel.result.motion).alternation_errors == 0


def test_edit_features_and_export(qtbot, panel, tmp_path):
    with qtbot.waitSignal(panel.sigBlendReady, timeout=30000):
        panel.load(A, B)
    _settle(qtbot, panel)
    clip = panel.clips["A"]
    # move a marker (as a drag would), delete one, add one, detect again
    clip.markers[0].setValue(1.2)
    clip.markers[0].sigPositionChangeFinished.emit(clip.markers[0])
    _settle(qtbot, panel)
    assert panel.result.alignment.features[0].times[0] == pytest.approx(1.2)
    clip.remove_marker(clip.markers[-1])
    assert len(clip.markers) == 2
    panel.clips["B"].remove_marker(panel.clips["B"].markers[-1])
    _settle(qtbot, panel)
    assert len(panel.result.alignment.features[0]) == 2
    clip.add_marker(3.5)
    panel.detect_features()
    _settle(qtbot, panel)
    assert len(panel.result.alignment.features[0]) == 3
    # export
    out = tmp_path / "blend.bvh"
    panel.export_bvh(out)
    back = read_bvh(out)
    np.testing.assert_array_equal(back.channels, panel.result.motion.channels)
    files = panel.export_frames(tmp_path / "frames", size=(160, 90))
    assert len(files) == panel.result.motion.n_frames + 1
    from PIL import Image

    im = np.asarray(Image.open(files[panel.result.motion.n_frames // 2]))
    assert im.shape == (90, 160, 3) and im.min() < 100  # something was drawn


def test_mismatched_features_show_an_error(qtbot, panel):
    with qtbot.waitSignal(panel.sigBlendReady, timeout=30000):
        panel.load(A, B)
    _settle(qtbot, panel)
    with qtbot.waitSignal(panel.sigError, timeout=30000) as sig:
        panel.clips["A"].remove_marker(panel.clips["A"].markers[0])
    assert "pair up" in sig.args[0]
    assert panel.error_box is not None and panel.error_box.isVisible()
    qtbot.waitUntil(panel.wait_idle, timeout=30000)


def test_play_advances_frames(qtbot, panel):
    with qtbot.waitSignal(panel.sigBlendReady, timeout=30000):
        panel.load(A, B)
    _settle(qtbot, panel)
    x0 = panel.blend_bones.getData()[0].copy()
    panel.set_playing(True)
    qtbot.waitUntil(lambda: panel.model.frame >= 5, timeout=5000)
    panel.set_playing(False)
    assert not np.allclose(panel.blend_bones.getData()[0], x0)
