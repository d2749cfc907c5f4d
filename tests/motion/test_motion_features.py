"""The knee-crossing detector against the generator's ground truth."""

import numpy as np
import pytest

from morph_app.motion import WalkParams, detect_knee_crossings, generate_walk, knee_signal

CASES = {
    "plain": WalkParams(n_steps=7, cadence=100, step_length=68),
    "delayed_quick": WalkParams(n_steps=9, cadence=124, step_length=52, delay=1.0),
    "obstacle": WalkParams(n_steps=8, cadence=100, obstacle_height=30, obstacle_step=4),
    "limp_rhythm": WalkParams(n_steps=8, cadence=105, rhythm=0.25, fps=24),
}


@pytest.mark.parametrize("name", list(CASES))
def test_detector_finds_known_crossings(name):
    g = generate_walk(CASES[name])
    truth = g.truth.knee_crossings
    assert len(truth) >= 3
    found = detect_knee_crossings(g.motion, count=None)
    assert len(found) == len(truth)
    ft = g.motion.frame_time
    assert np.max(np.abs(found.times - truth)) < 1.0 * ft
    np.testing.assert_allclose(found.params, found.times / g.motion.duration)
    first3 = detect_knee_crossings(g.motion)
    np.testing.assert_array_equal(first3.times, found.times[:3])


def test_standing_still_has_no_crossings():
    g = generate_walk(n_steps=2, lead_in=1.0, lead_out=1.0)
    still = g.motion.with_channels(np.repeat(g.motion.channels[:30], 2, axis=0))
    assert len(detect_knee_crossings(still, count=None)) == 0


def test_detector_follows_the_facing_direction():
    # the same walk with the whole body turned 90° about the vertical: the root still
    # translates along Z but faces X; the crossings are the same instants
    g = generate_walk(n_steps=7)
    m = g.motion
    col = m.skeleton.channel_start[0] + m.skeleton.joints[0].channels.index("Yrotation")
    ch = m.channels.copy()
    ch[:, col] += 90.0
    turned = m.with_channels(ch)
    np.testing.assert_allclose(knee_signal(turned), knee_signal(m), atol=1e-9)
    np.testing.assert_allclose(detect_knee_crossings(turned).times,
                               detect_knee_crossings(m).times, atol=1e-9)
