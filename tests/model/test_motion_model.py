"""Motion mode's model without Qt: clips, features, settings, requests, playhead."""

from pathlib import Path

import numpy as np
import pytest

from morph_app import InputError
from morph_app.model.motion import MotionModel, run_blend
from morph_app.motion import BlendMethod, blend_motions, detect_knee_crossings, read_bvh

RES = Path(__file__).resolve().parents[2] / "resources" / "motion"
A, B = RES / "walk_a.bvh", RES / "walk_b_delayed.bvh"


@pytest.fixture(scope="module")
def clips():
    return read_bvh(A), read_bvh(B)


def test_features_settings_and_a_blend_like_the_librarys(clips):
    a, b = clips
    m = MotionModel()
    seen = []
    for name in ("clips", "features", "settings", "output"):
        getattr(m.events, name).connect(lambda v, n=name: seen.append(n))
    assert m.blend_request() is None
    m.set_clips(a, b)
    m.detect_features()
    np.testing.assert_allclose(m.features("A"), detect_knee_crossings(a).times)
    m.set_t(0.3)
    req = m.blend_request()
    assert req.t == 0.3 and req.method is BlendMethod.FEATURES and req.alignment is None
    out = run_blend(req)
    m.accept(out)
    expect = blend_motions(a, b, 0.3, "features",
                           features=[list(m.features("A")), list(m.features("B"))])
    np.testing.assert_allclose(out.result.motion.channels, expect.motion.channels, atol=1e-9)
    assert {"clips", "features", "settings", "output"} <= set(seen)
    # a new t reuses the alignment; new feature times do not
    m.set_t(0.6)
    assert m.blend_request().alignment is out.alignment
    m.set_features("A", [t + 0.01 for t in m.features("A")])
    assert m.blend_request().alignment is None


def test_bad_settings_are_input_errors(clips):
    a, b = clips
    m = MotionModel()
    m.set_clips(a, b)
    with pytest.raises(InputError, match="blend weight"):
        m.set_t(1.5)
    with pytest.raises(InputError, match="unknown blend method"):
        m.set_method("magic")
    with pytest.raises(InputError, match="feature times must lie"):
        m.set_features("A", [a.duration + 1.0])


def test_playhead_advances_and_wraps(clips):
    m = MotionModel()
    m.set_clips(*clips)
    frames = []
    m.events.frame.connect(frames.append)
    m.advance(3)
    assert m.frame == 3 and frames == [3]
    assert 0.0 <= m.fraction <= 1.0
