"""Motion mode with a game rig (six channels on every joint under a static reference
root, Bandai-Namco capture) and after a rig mismatch (offscreen: the 2-D side view)."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "motion"))
from bandai_clips import BN_RUN, BN_WALK, needs_bandai

from morph_app.motion import forward_kinematics, read_bvh

CMU_WALK = Path(__file__).resolve().parents[2] / "data" / "cmu_07_01_walk_30fps.bvh"

pytestmark = needs_bandai


@pytest.fixture
def panel(qtbot):
    from morph_app.gui.motion.panel import MotionPanel

    def finish(w):
        w.set_playing(False)
        qtbot.waitUntil(w.wait_idle, timeout=30000)

    p = MotionPanel()
    qtbot.addWidget(p, before_close_func=finish)
    p.resize(1200, 720)
    p.show()
    return p


def test_a_game_rig_pair_blends_and_is_drawn_from_its_hips(qtbot, panel):
    with qtbot.waitSignal(panel.sigBlendReady, timeout=60000):
        panel.load(BN_WALK, BN_RUN)
    qtbot.waitUntil(lambda: panel.wait_idle() and panel.result is not None, timeout=60000)
    assert "failed" not in panel.status_text and "warning" not in panel.status_text
    clips = panel.skeleton_view.clips
    assert [c.name for c in clips] == ["A", "B", "blend"]
    walk = read_bvh(BN_WALK)
    hips = walk.skeleton.index("Hips")
    assert clips[0].positions.shape[1] == len(walk.skeleton.joints) - 1
    np.testing.assert_allclose(clips[0].positions[:, 0],
                               forward_kinematics(walk).positions[:, hips])


def test_a_clip_of_another_rig_is_refused_and_the_loaded_one_stays(qtbot, panel):
    panel.load_clip("A", CMU_WALK)
    qtbot.waitUntil(lambda: len(panel.skeleton_view.clips) == 1, timeout=10000)
    with pytest.raises(Exception, match="different skeletons"):
        panel.load_clip("B", BN_WALK)
    assert panel.model.clips["A"] is not None and panel.model.clips["B"] is None
    assert [c.name for c in panel.skeleton_view.clips] == ["A"]
    assert "now load clip B" in panel.status_text
