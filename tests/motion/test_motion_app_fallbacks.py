"""Motion mode blends whatever the CLI blends: the model falls back as the CLI does (with
warnings for the status bar), and draws the figure from the body's carrier."""

import numpy as np
import pytest
from bandai_clips import BN_RUN, BN_WALK, bandai, needs_bandai
from real_clips import DATA

from morph_app.model.motion.state import MotionModel, run_blend
from morph_app.model.motion.views import clip_figure
from morph_app.motion import blend_motions, read_bvh
from morph_app.motion.kinematics import forward_kinematics

WALK = DATA / "cmu_07_01_walk_30fps.bvh"
PAIRS = {"walk+turn": (WALK, DATA / "cmu_16_30_walk_turn_30fps.bvh"),
         "walk+run": (WALK, DATA / "cmu_09_01_run_30fps.bvh")}


def _model(a, b) -> MotionModel:
    m = MotionModel()
    m.set_clips(a, b)
    m.detect_features()
    return m


@pytest.mark.parametrize("pair", list(PAIRS))
def test_the_project_pairs_the_app_refused_now_blend(pair):
    """3 feature times in A, 2 in B ("blend failed" before): the pairs are made in order,
    the blend is the CLI's features blend on those pairs, and a warning says so."""
    a, b = (read_bvh(p) for p in PAIRS[pair])
    m = _model(a, b)
    assert len(m.features("A")) != len(m.features("B"))
    out = run_blend(m.blend_request())
    assert out.alignment.method.value == "features"
    assert any("feature times" in w for w in out.warnings)
    fa, fb = out.alignment.features
    assert 1 <= len(fa) == len(fb) <= 2
    assert m.accept(out)
    # the cached alignment keeps its warning for the next t
    m.set_t(0.3)
    again = run_blend(m.blend_request())
    assert again.alignment is out.alignment and again.warnings == out.warnings
    expect = blend_motions(a, b, 0.3, alignment=out.alignment).motion
    np.testing.assert_allclose(again.result.motion.channels, expect.channels, atol=1e-9)


def test_a_clip_without_feature_times_blends_without_features():
    a, b = (read_bvh(p) for p in PAIRS["walk+turn"])
    m = _model(a, b)
    m.set_features("B", ())
    out = run_blend(m.blend_request())
    assert out.alignment.method.value == "reparam"
    assert any("clip B has no feature times" in w for w in out.warnings)


@needs_bandai
def test_the_figure_leaves_out_a_static_reference_root():
    m = bandai(BN_WALK)
    fig = clip_figure("A", m)
    sk = m.skeleton
    assert fig.positions.shape[1] == len(sk.joints) - 1  # joint_Root is not drawn
    hips = sk.index("Hips")
    np.testing.assert_allclose(fig.positions[:, 0], forward_kinematics(m).positions[:, hips])
    assert fig.parents[0] == -1 and np.all(fig.parents[1:] >= 0)
    # bones are the rig's own: each drawn joint hangs from its skeleton parent
    names = [j.name for j in sk.joints if j.name != "joint_Root"]
    for i, p in enumerate(fig.parents[1:], start=1):
        assert sk.joints[sk.index(names[i])].parent == sk.index(names[p])
    for side, k in fig.feet.items():
        foot = sk.index({"L": "Foot_L", "R": "Foot_R"}[side])
        np.testing.assert_allclose(fig.positions[:, k], forward_kinematics(m).positions[:, foot])


@needs_bandai
def test_the_app_blends_a_walk_and_a_run_of_the_game_rig():
    m = _model(bandai(BN_WALK), bandai(BN_RUN))
    out = run_blend(m.blend_request())
    assert out.warnings == ()
    assert out.figure.positions.shape[1] == 21
    assert 0.2 < out.result.contacts.fraction < 0.6
