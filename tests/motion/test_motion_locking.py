"""Foot locking holds planted feet still without popping, and a clip without steps falls back.

Measured on the feet the blend itself plants (:func:`detect_contacts` of the unlocked
blend), which are the ones ``lock_feet=True`` holds.
"""

import warnings

import numpy as np
import pytest
from bandai_clips import BN_RUN, BN_WALK, BN_WALK_HAPPY, bandai, needs_bandai
from real_clips import DATA, segment

from morph_app.motion import blend_motions
from morph_app.motion.bvh import read_bvh
from morph_app.motion.contacts import detect_contacts, intervals
from morph_app.motion.kinematics import forward_kinematics
from morph_app.motion.locking import MAX_PIVOT, REACH_FRACTION, foot_corrections, lock_feet
from morph_app.motion.make_clips import FIG5, clip_path
from morph_app.motion.metrics import acceleration_report
from morph_app.motion.pose import retime
from morph_app.motion.rig import find_legs
from morph_app.motion.skeleton import Motion

_GROUND = [0, 2]


def _steps(motion: Motion) -> dict:
    """Per foot, (F − 1,) ground-plane step of its slower point (ankle or toe joint)."""
    kin = forward_kinematics(motion)
    out = {}
    for leg in find_legs(motion.skeleton):
        pts = [leg.foot] + ([leg.toe] if leg.toe is not None else [])
        out[leg.side] = np.min([np.linalg.norm(np.diff(kin.positions[:, j][:, _GROUND],
                                                       axis=0), axis=1) for j in pts], axis=0)
    return out


def _skate(motion: Motion, masks: dict) -> float:
    """Mean ground speed of the planted feet's slower point (units per second)."""
    steps = _steps(motion)
    both = [masks[s][1:] & masks[s][:-1] for s in steps]
    return float(np.concatenate([steps[s][b] for s, b in zip(steps, both, strict=True)]).mean()
                 / motion.frame_time)


def _bones(motion: Motion) -> np.ndarray:
    """(F, J − 1) lengths of every bone (joint to parent) at every frame."""
    p = forward_kinematics(motion).positions
    child = [i for i, j in enumerate(motion.skeleton.joints) if j.parent >= 0]
    parent = [motion.skeleton.joints[i].parent for i in child]
    return np.linalg.norm(p[:, child] - p[:, parent], axis=2)


def _reach(motion: Motion, leg) -> float:
    p = forward_kinematics(motion).positions
    return float(np.linalg.norm(p[0, leg.knee] - p[0, leg.hip])
                 + np.linalg.norm(p[0, leg.foot] - p[0, leg.knee]))


def _check_held(loose: Motion, locked: Motion, masks: dict) -> int:
    """Every planted step whose leg had room to follow is zero: the point the foot stands
    on does not move. Returns the number of such steps checked."""
    kin0, kin1 = forward_kinematics(loose), forward_kinematics(locked)
    steps = _steps(locked)
    checked = 0
    for leg in find_legs(loose.skeleton):
        limit = REACH_FRACTION * _reach(loose, leg)
        ext0 = np.linalg.norm(kin0.positions[:, leg.foot] - kin0.positions[:, leg.hip], axis=1)
        ext1 = np.linalg.norm(kin1.positions[:, leg.foot] - kin1.positions[:, leg.hip], axis=1)
        room = (ext1 < limit - 1e-9) & (ext0 < limit)
        for s, e in intervals(masks[leg.side]):
            f = np.arange(s, e)
            f = f[room[f + 1]]
            assert np.all(steps[leg.side][f] < 1e-6), (leg.side, s, e, steps[leg.side][f])
            checked += len(f)
    return checked


def test_locking_pins_planted_feet():
    a, b = (read_bvh(clip_path(n)) for n in FIG5)
    loose = blend_motions(a, b, 0.5, "reparam")
    masks = {c.side: c.mask for c in loose.contacts}
    locked = lock_feet(loose.motion, loose.contacts)
    assert _skate(locked, masks) < 0.2 * _skate(loose.motion, masks)
    assert _check_held(loose.motion, locked, masks) > 20
    assert acceleration_report(locked, a, b).ratio <= 2.0
    # the root is untouched: locking moves legs, not the character
    root = forward_kinematics(loose.motion).positions[:, 0]
    np.testing.assert_allclose(forward_kinematics(locked).positions[:, 0], root, atol=1e-9)


CMU_PAIRS = {"cmu walk + turn": ("cmu_07_01_walk_30fps.bvh", "cmu_16_30_walk_turn_30fps.bvh"),
             "cmu walk + run": ("cmu_07_01_walk_30fps.bvh", "cmu_09_01_run_30fps.bvh")}
BN_PAIRS = {"bn walk + happy walk": (BN_WALK, BN_WALK_HAPPY), "bn walk + run": (BN_WALK, BN_RUN)}
# how much of the planted skate may stay: the legs follow everywhere on these pairs, the
# heel lifting about the held toe where a leg is straight at toe-off (measured: 0.00 of
# 2.3 to 11.7 units/s; before the toe pivot the walk + run kept 51 %)
KEEP = 0.05


def _pair(name):
    if name in CMU_PAIRS:
        return tuple(read_bvh(DATA / f) for f in CMU_PAIRS[name])
    return tuple(bandai(p) for p in BN_PAIRS[name])


@pytest.mark.parametrize("name", [*CMU_PAIRS, *(pytest.param(n, marks=needs_bandai)
                                               for n in BN_PAIRS)])
def test_locked_blends_of_real_pairs_hold_the_feet(name):
    a, b = _pair(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the walk + run fallback warning
        loose = blend_motions(a, b, 0.5, "features")
        locked = blend_motions(a, b, 0.5, alignment=loose.alignment, lock_feet=True)
    masks = {c.side: c.mask for c in loose.contacts}
    # the same lock as the option's, on the blend's own contacts
    np.testing.assert_allclose(locked.motion.channels,
                               lock_feet(loose.motion, loose.contacts).channels, atol=1e-9)
    s0, s1 = _skate(loose.motion, masks), _skate(locked.motion, masks)
    assert s1 <= KEEP * s0, (s0, s1)
    assert _check_held(loose.motion, locked.motion, masks) > 10
    # no pops, every bone its length, the body where the blend put it, contacts kept
    assert acceleration_report(locked.motion, a, b).ratio <= 1.05 * max(
        1.0, acceleration_report(loose.motion, a, b).ratio)
    np.testing.assert_allclose(_bones(locked.motion), _bones(loose.motion), atol=1e-9)
    carrier = find_legs(a.skeleton).left.hip
    carrier = a.skeleton.joints[carrier].parent
    np.testing.assert_allclose(forward_kinematics(locked.motion).positions[:, carrier],
                               forward_kinematics(loose.motion).positions[:, carrier],
                               atol=1e-9)
    assert abs(locked.contacts.fraction - loose.contacts.fraction) <= 0.05


def test_locking_a_retimed_real_take_holds_its_feet(cmu_walk):
    # the walk slowed in its middle and sped up at the ends (a retime, as the blend's
    # output clock does): the slower frames skate less, locking holds all of them
    u = np.linspace(0, 1, 110)
    slow = retime(cmu_walk, u + 0.08 * np.sin(2 * np.pi * u))
    contacts = detect_contacts(slow)
    masks = {c.side: c.mask for c in contacts}
    locked = lock_feet(slow, contacts)
    assert _check_held(slow, locked, masks) > 30
    assert _skate(locked, masks) < 0.01 * _skate(slow, masks)
    assert acceleration_report(locked, cmu_walk, cmu_walk).ratio <= 1.05 * max(
        1.0, acceleration_report(slow, cmu_walk, cmu_walk).ratio)
    np.testing.assert_allclose(_bones(locked), _bones(slow), atol=1e-9)


def test_a_straight_leg_lifts_the_heel_about_the_held_toe(cmu_walk):
    # the walk's own toe-offs are straight-legged: the foot cannot move whole without
    # stretching the leg, so it turns about its toe, which stays put, the heel rising
    contacts = detect_contacts(cmu_walk)
    masks = {c.side: c.mask for c in contacts}
    locked = lock_feet(cmu_walk, contacts)
    p0, p1 = forward_kinematics(cmu_walk).positions, forward_kinematics(locked).positions
    lifted = 0
    for corr in foot_corrections(cmu_walk, masks, find_legs(cmu_walk.skeleton)):
        leg = corr.leg
        angle = 2 * np.arccos(np.clip(np.abs(corr.rotation[:, 0]), 0.0, 1.0))
        assert angle.max() <= MAX_PIVOT + 1e-9
        for s, e in intervals(masks[leg.side]):
            f = np.arange(s + 1, e + 1)
            f = f[(angle[f] > np.deg2rad(2.0)) & corr.pinned[f]]
            if not len(f):
                continue
            # the toe held where it was the frame before, the heel above the clip's
            np.testing.assert_allclose(p1[f, leg.toe][:, _GROUND],
                                       p1[f - 1, leg.toe][:, _GROUND], atol=1e-6)
            assert np.all(p1[f, leg.foot, 1] > p0[f, leg.foot, 1])
            lifted += len(f)
    assert lifted >= 3
    assert acceleration_report(locked, cmu_walk, cmu_walk).ratio <= 1.0


@needs_bandai
def test_locking_keeps_local_translations_of_a_six_channel_rig():
    # every joint carries position channels (the local translation): locking rewrites
    # rotations only, each joint's position channels are the clip's own
    walk = bandai(BN_WALK)
    contacts = detect_contacts(walk)
    locked = lock_feet(walk, contacts)
    sk = walk.skeleton
    pos_cols = [sk.channel_start[i] + k for i, j in enumerate(sk.joints)
                for k, c in enumerate(j.channels) if c.endswith("position")]
    assert len(pos_cols) == 3 * len(sk.joints)
    np.testing.assert_array_equal(locked.channels[:, pos_cols], walk.channels[:, pos_cols])
    np.testing.assert_allclose(_bones(locked), _bones(walk), atol=1e-9)
    masks = {c.side: c.mask for c in contacts}
    assert _check_held(walk, locked, masks) > 20


def test_an_overlong_contact_gives_way_without_stretching_or_popping(cmu_walk):
    # the left foot's second stance held 11 frames longer, as a contact carried over from
    # another clip can be: the hip walks on until the held point is out of the leg's
    # reach; the foot then slides just as far as the leg needs, the leg never straighter
    # than REACH_FRACTION of its length (or the clip's own), and the swing eases back
    contacts = detect_contacts(cmu_walk)
    s, e = intervals(contacts.left.mask)[1]
    after = intervals(contacts.left.mask)[2][0]
    mask = contacts.left.mask.copy()
    mask[s:e + 12] = True
    assert e + 12 < after
    masks = {"L": mask, "R": contacts.right.mask}
    locked = lock_feet(cmu_walk, masks)
    leg = find_legs(cmu_walk.skeleton).left
    p0, p1 = forward_kinematics(cmu_walk).positions, forward_kinematics(locked).positions
    reach = _reach(cmu_walk, leg)
    ext0 = np.linalg.norm(p0[:, leg.foot] - p0[:, leg.hip], axis=1)
    ext1 = np.linalg.norm(p1[:, leg.foot] - p1[:, leg.hip], axis=1)
    assert np.all(ext1 <= np.maximum(ext0, REACH_FRACTION * reach) + 1e-9)
    # the case is real: inside the longer contact the leg reaches its limit
    at_limit = np.flatnonzero(ext1[s:e + 12] > REACH_FRACTION * reach - 1e-6)
    assert len(at_limit) and (ext0[s:e + 12][at_limit] < REACH_FRACTION * reach).any()
    corr = foot_corrections(cmu_walk, masks, find_legs(cmu_walk.skeleton))[0]
    assert corr.pinned[s + 1:e + 1].all()  # the contact the clip has is held throughout
    assert not corr.pinned[s + 1:e + 12].all() and not corr.pinned[e + 12:after].any()
    # the frames the leg could follow are held; the rest of the clip is its own
    assert _check_held(cmu_walk, locked, masks) >= 5
    # the foot lands on the next contact where the clip puts it (the correction has eased
    # out over the swing), and before the long contact the right leg alone is locked
    np.testing.assert_allclose(p1[after, leg.foot], p0[after, leg.foot], atol=1e-9)
    np.testing.assert_allclose(corr.offset[after], 0.0, atol=1e-12)
    # (a four-frame swing to ease out over: 1.37, under the pop bar of 2)
    assert acceleration_report(locked, cmu_walk, cmu_walk).ratio <= 2.0


def test_lock_feet_option_keeps_contacts(cmu_walk):
    a, b = segment(cmu_walk, 0, 60), segment(cmu_walk, 15, 79)
    res = blend_motions(a, b, 0.5, "features", free_ends=True, lock_feet=True)
    assert res.contacts is not None and 0.4 < res.contacts.fraction < 0.8
    assert acceleration_report(res.motion, a, b).ratio <= 2.0


def test_a_contact_mask_of_the_wrong_length_is_refused(cmu_walk):
    from morph_app import InputError

    with pytest.raises(InputError, match="must have 79 frames"):
        lock_feet(cmu_walk, {"L": np.ones(10, bool), "R": np.zeros(79, bool)})


def test_clip_without_knee_crossings_falls_back_to_reparam(cmu_walk):
    # standing: the first pose held, arms moving a little — there are no steps to find
    ch = np.repeat(cmu_walk.channels[:1], 60, axis=0)
    arm = cmu_walk.skeleton.channel_start[cmu_walk.skeleton.index("LeftArm")]
    ch[:, arm] += 10 * np.sin(np.linspace(0, 6, 60))
    stand = Motion(cmu_walk.skeleton, ch, cmu_walk.frame_time)
    with pytest.warns(UserWarning, match="without features"):
        res = blend_motions(stand, cmu_walk, 0.5, "features")
    assert res.alignment.features is None
    # the fallback is the reparametrization blend itself, frame for frame
    plain = blend_motions(stand, cmu_walk, 0.5, "reparam")
    np.testing.assert_array_equal(res.motion.channels, plain.motion.channels)
    assert res.alignment.energy == plain.alignment.energy


def test_a_foot_without_a_toe_slides_rather_than_stretch_the_leg(cmu_walk):
    # a rig whose foot has no toe joint cannot pivot: where the leg is straight the held
    # ankle gives way (just as far as the leg needs), and every other planted step is held
    from dataclasses import replace

    from morph_app.motion.rig import Legs

    contacts = detect_contacts(cmu_walk)
    masks = {c.side: c.mask for c in contacts}
    legs = find_legs(cmu_walk.skeleton)
    bare = Legs(replace(legs.left, toe=None), replace(legs.right, toe=None))
    p = forward_kinematics(cmu_walk).positions
    gave_way = 0
    for corr, leg in zip(foot_corrections(cmu_walk, masks, bare), legs, strict=True):
        np.testing.assert_array_equal(corr.rotation, np.tile([1.0, 0, 0, 0], (len(p), 1)))
        ankle = p[:, leg.foot] + corr.offset
        ext = np.linalg.norm(ankle - p[:, leg.hip], axis=1)
        ext0 = np.linalg.norm(p[:, leg.foot] - p[:, leg.hip], axis=1)
        assert np.all(ext <= np.maximum(ext0, REACH_FRACTION * _reach(cmu_walk, leg)) + 1e-9)
        step = np.linalg.norm(np.diff(ankle[:, _GROUND], axis=0), axis=1)
        for s, e in intervals(masks[leg.side]):
            f = np.arange(s, e)
            held = corr.pinned[f + 1]
            assert np.all(step[f[held]] < 1e-9)
            gave_way += int((~held).sum())
    assert gave_way >= 1  # the walk's straight-legged toe-offs
