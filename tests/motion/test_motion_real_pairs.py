"""Blends of two different real recordings, and what only a real clip shows.

Two different CMU recordings (another subject, another gait, another heading) are the
hard case the issue is about: the takes do not agree anywhere exactly, so every bar —
no pops, no drift where they do agree, root motion between the inputs', contacts kept —
is tested on motion no one here shaped. The turn (16_30) passes the root's ZYX Euler
angles through gimbal lock (Y within 2° of −90°): the file itself holds the jumps the
issue describes, and nothing downstream may see them.
"""

import warnings

import numpy as np
import pytest
from real_clips import CLIPS, segment, time_warped

from morph_app.core.errors import InputError
from morph_app.motion import align_motions, blend_motions
from morph_app.motion.bvh import format_bvh, parse_bvh
from morph_app.motion.contacts import detect_contacts
from morph_app.motion.features import feature_times
from morph_app.motion.kinematics import forward_kinematics
from morph_app.motion.metrics import (
    acceleration_report,
    angular_speed,
    net_displacement,
    pose_difference,
)
from morph_app.motion.pose import align_to, pose_track, sample_quats

METHODS = ["linear", "elastic", "reparam", "features"]
# walk against run (twice the speed, half the contact time), against the turn, and
# against the turn's first second (both straight, out of phase)
PAIRS = {"walk_run": ("walk_07_01", "run_09_01", None),
         "walk_turn": ("walk_07_01", "turn_16_30", None),
         "walk_straight": ("walk_07_01", "turn_16_30", 30)}


@pytest.fixture(scope="module")
def pair_blends(real_motions):
    out = {}
    for name, (na, nb, cut) in PAIRS.items():
        a, b = real_motions[na], real_motions[nb]
        b = b if cut is None else segment(b, 0, cut)
        with warnings.catch_warnings():
            # walk against run: the features fall back to the first (tested below)
            warnings.simplefilter("ignore", UserWarning)
            out[name] = (a, b, {m: blend_motions(a, b, 0.5, m) for m in METHODS})
    return out


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("pair", list(PAIRS))
def test_different_recordings_blend_without_pops_drift_or_lost_root_motion(
        pair_blends, pair, method):
    a, b, blends = pair_blends[pair]
    res = blends[method]
    assert acceleration_report(res.motion, a, b).ratio <= 2.0
    qa = sample_quats(pose_track(a).rotations, res.frames_a)
    qb = sample_quats(align_to(pose_track(b).rotations, pose_track(a).rotations),
                      res.frames_b)
    q = pose_track(res.motion).rotations
    agree = pose_difference(qa[:, 1:], qb[:, 1:]) < 0.5
    dev = np.maximum(pose_difference(q[:, 1:], qa[:, 1:]), pose_difference(q[:, 1:], qb[:, 1:]))
    assert agree.any() and dev[agree].max() < 1.0
    da, db, d = net_displacement(a), net_displacement(b), net_displacement(res.motion)
    slack = 0.1 * np.maximum(np.abs(da), np.abs(db)).max()
    assert np.all(d >= np.minimum(da, db) - slack) and np.all(d <= np.maximum(da, db) + slack)


@pytest.mark.parametrize("method", ["reparam", "features"])
@pytest.mark.parametrize("pair", list(PAIRS))
def test_aligned_blends_of_different_recordings_keep_the_contacts(pair_blends, pair,
                                                                   method):
    # only the methods that align the steps: linear and elastic blend the walk's stance
    # with the other clip's swing where the two are out of phase (the bench reports them)
    a, b, blends = pair_blends[pair]
    ca, cb = detect_contacts(a).fraction, detect_contacts(b).fraction
    assert min(ca, cb) - 0.1 <= blends[method].contacts.fraction <= max(ca, cb) + 0.1


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("pair", list(PAIRS))
def test_foot_locking_on_different_recordings_does_not_pop(pair_blends, pair, method):
    # the inputs' contacts carried into the blend can outlast what its legs reach (the
    # walk's stance against the run's stride: anchors 1.7 leg lengths from the hip); a
    # lock held there stretched the leg straight and snapped it back (ratio 2.6 before)
    a, b, blends = pair_blends[pair]
    locked = blend_motions(a, b, 0.5, alignment=blends[method].alignment, lock_feet=True)
    assert acceleration_report(locked.motion, a, b).ratio <= 2.0
    if method in ("reparam", "features"):  # aligned steps: the contacts are kept too
        ca, cb = detect_contacts(a).fraction, detect_contacts(b).fraction
        assert min(ca, cb) - 0.1 <= locked.contacts.fraction <= max(ca, cb) + 0.1


def test_detected_features_no_warp_can_honour_fall_back_to_the_first(real_motions):
    # the walk has 2.5 steps, the run 1.2: the second knee crossings cannot be paired
    # (φ would need a slope of about 28 after them, the DP reaches 7)
    walk, run = real_motions["walk_07_01"], real_motions["run_09_01"]
    with pytest.warns(UserWarning, match=r"admit no warp .*\(7\); aligning on the first 1 of 2"):
        al = align_motions(walk, run, "features")
    fa, fb = al.features
    assert len(fa) == len(fb) == 1
    np.testing.assert_allclose(fa.times, feature_times(walk).times[:1])
    # the one kept is honoured (hard landmark, up to the solver grid)
    assert al.landmark_residuals()[0] * (run.n_frames - 1) < 0.5
    # the same times given by the user are theirs to change: refused, not dropped
    n = min(len(feature_times(walk)), len(feature_times(run)))
    given = (feature_times(walk).times[:n], feature_times(run).times[:n])
    with pytest.raises(InputError, match="no admissible warp"):
        align_motions(walk, run, "features", given)


def test_root_gimbal_lock_of_the_turn_is_no_pop(real_motions):
    turn = real_motions["turn_16_30"]
    k = turn.skeleton.index("Hips")
    euler = turn.channels[:, turn.skeleton.channel_start[k] + 3:][:, :3]  # Z, Y, X
    jump = np.abs(np.diff(euler, axis=0)).max(axis=1)
    speed = angular_speed(turn)[:, k]
    # the file: Euler Z and X swing by about 60° in one frame while the root turns 1.5°
    lock = np.flatnonzero((jump > 45.0) & (speed < 3.0))
    assert lock.size and np.all(np.abs(euler[lock, 1] + 90.0) < 3.0)
    assert speed.max() < 15.0  # the rotation itself moves smoothly everywhere
    heading = np.rad2deg(pose_track(turn).heading)
    assert abs(heading[0]) < 5.0 and abs(heading[-1] + 90.0) < 5.0  # a 90° turn
    # a blend with a slower take of itself: no pop, and written back exactly
    slow = time_warped(turn, lambda u: u ** 1.3, 58)
    res = blend_motions(turn, slow, 0.5, "reparam")
    assert acceleration_report(res.motion, turn, slow).ratio <= 2.0
    again = parse_bvh(format_bvh(res.motion))
    np.testing.assert_allclose(forward_kinematics(again).positions,
                               forward_kinematics(res.motion).positions, atol=1e-9)
    assert np.abs(np.diff(res.motion.channels, axis=0)).max() < 180.0  # continuous angles


def test_standing_up_keeps_the_rise_and_the_planted_feet(real_motions):
    up = real_motions["stand_up_111_10"]
    height = pose_track(up).root_position[:, 1]
    assert height[-1] - height[0] > 6.0  # from the chair to standing (units of the rig)
    slow = time_warped(up, lambda u: u ** 1.3, 48)
    for method in ("reparam", "features"):
        res = blend_motions(up, slow, 0.5, method)
        h = pose_track(res.motion).root_position[:, 1]
        np.testing.assert_allclose(h[[0, -1]], height[[0, -1]], atol=0.05)
        assert detect_contacts(up).fraction == 1.0 and res.contacts.fraction >= 0.9
        assert acceleration_report(res.motion, up, slow).ratio <= 2.0


def test_every_shipped_clip_is_listed():
    data = CLIPS["walk_07_01"].path.parent
    assert {p.name for p in data.glob("*.bvh")} == {c.path.name for c in CLIPS.values()}
