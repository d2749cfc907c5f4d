"""The pop, drift and root-motion measures, and foot contacts, against known answers."""

import numpy as np
import pytest
from real_clips import segment

from morph_app.motion.contacts import detect_contacts, intervals
from morph_app.motion.metrics import (
    acceleration_report,
    angular_acceleration,
    angular_speed,
    max_angular_acceleration,
    net_displacement,
)
from morph_app.motion.skeleton import Joint, Motion, Skeleton
from morph_app.motion.walkgen import WalkParams, generate_walk


def _spinner(angles_deg: np.ndarray, frame_time: float = 0.04) -> Motion:
    sk = Skeleton((Joint("Root", -1, np.zeros(3), ("Xposition", "Yposition", "Zposition",
                                                   "Zrotation", "Xrotation", "Yrotation")),
                   Joint("Arm", 0, np.array([1.0, 0, 0]), ("Zrotation",))))
    n = len(angles_deg)
    ch = np.zeros((n, 7))
    ch[:, 2] = np.arange(n) * 2.0  # walks 2 units a frame along Z
    ch[:, 6] = angles_deg
    return Motion(sk, ch, frame_time)


def test_angular_speed_of_a_steady_turn_across_180_degrees():
    m = _spinner(np.arange(0, 400, 5.0))  # passes ±180 twice in Euler terms
    np.testing.assert_allclose(angular_speed(m)[:, 1], 5.0, atol=1e-9)
    np.testing.assert_allclose(angular_acceleration(m), 0.0, atol=1e-9)
    np.testing.assert_allclose(net_displacement(m), [0.0, 2.0 * (m.n_frames - 1)])


def test_a_pop_is_an_acceleration():
    a = np.arange(0, 100, 2.0)
    a[30:] += 20.0  # one 20° jump
    m = _spinner(a)
    assert max_angular_acceleration(m) == pytest.approx(20.0, abs=1e-9)
    rep = acceleration_report(m, _spinner(np.arange(0, 100, 2.0)), _spinner(np.arange(50.0)))
    assert rep.ratio > 1e6  # the smooth inputs have (numerically) none


def test_acceleration_report_compares_at_the_blends_frame_rate():
    a = np.cumsum(np.arange(20.0))  # speed grows 1°/frame per frame at 25 fps
    slow = _spinner(a, 0.04)
    fast = _spinner(np.cumsum(np.arange(40.0)) / 4.0, 0.02)  # same motion at 50 fps
    rep = acceleration_report(slow, fast, fast)
    assert rep.ratio == pytest.approx(1.0, rel=1e-6)


def test_contacts_of_a_generated_walk_contain_its_heel_strikes():
    walk = generate_walk(WalkParams(n_steps=6, cadence=110, step_length=60, seed=5))
    c = detect_contacts(walk.motion)
    ft = walk.motion.frame_time
    for when, foot in walk.truth.strikes[1:]:
        mask = (c.left if foot == "L" else c.right).mask
        k = int(round(when / ft))
        assert mask[min(k + 2, len(mask) - 1)], (when, foot)
    assert 0.5 < c.fraction < 0.95


def test_contacts_on_real_capture_alternate(cmu_walk):
    c = detect_contacts(segment(cmu_walk, 0, 79))
    for foot in c:
        runs = intervals(foot.mask)
        assert 2 <= len(runs) <= 4  # a stance per step of this 2.6 s walk
    both_air = ~c.left.mask & ~c.right.mask
    assert both_air.mean() < 0.1  # walking: a foot is nearly always down
