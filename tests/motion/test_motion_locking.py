"""Foot locking removes skating without popping, and a clip without steps falls back."""

import numpy as np
import pytest
from real_clips import segment

from morph_app.motion import blend_motions
from morph_app.motion.bvh import read_bvh
from morph_app.motion.contacts import detect_contacts, intervals
from morph_app.motion.kinematics import forward_kinematics
from morph_app.motion.locking import EASE_FRAMES, MAX_DROP, lock_feet
from morph_app.motion.make_clips import FIG5, clip_path
from morph_app.motion.metrics import acceleration_report
from morph_app.motion.rig import find_legs
from morph_app.motion.skeleton import Motion


def _skating(motion: Motion, masks: dict) -> float:
    """Ankle path length (ground plane) inside contacts, the eased ends left out."""
    kin = forward_kinematics(motion)
    total = 0.0
    for leg in find_legs(motion.skeleton):
        for s, e in intervals(masks[leg.side]):
            s, e = s + EASE_FRAMES, e - EASE_FRAMES
            if e > s:
                p = kin.positions[s:e + 1, leg.foot][:, [0, 2]]
                total += float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
    return total


def test_locking_pins_planted_feet():
    a, b = (read_bvh(clip_path(n)) for n in FIG5)
    loose = blend_motions(a, b, 0.5, "reparam")
    masks = {c.side: c.mask for c in loose.contacts}
    locked = lock_feet(loose.motion, loose.contacts)
    assert _skating(locked, masks) < 0.2 * _skating(loose.motion, masks)
    assert acceleration_report(locked, a, b).ratio <= 2.0
    # the character goes where it went: the root's ground path is untouched, its height
    # comes down at most MAX_DROP of the leg where a pinned leg needed it
    root = forward_kinematics(loose.motion).positions[:, 0]
    got = forward_kinematics(locked).positions[:, 0]
    np.testing.assert_allclose(got[:, [0, 2]], root[:, [0, 2]], atol=1e-9)
    leg = find_legs(a.skeleton).left
    reach = sum(np.linalg.norm(a.skeleton.joints[k].offset) for k in (leg.knee, leg.foot))
    assert np.all(root[:, 1] - got[:, 1] >= -1e-9)
    assert np.all(root[:, 1] - got[:, 1] <= MAX_DROP * reach + 1e-9)


def test_lock_feet_option_keeps_contacts(cmu_walk):
    a, b = segment(cmu_walk, 0, 60), segment(cmu_walk, 15, 79)
    res = blend_motions(a, b, 0.5, "features", free_ends=True, lock_feet=True)
    assert res.contacts is not None and 0.4 < res.contacts.fraction < 0.8
    assert acceleration_report(res.motion, a, b).ratio <= 2.0


def test_a_lock_held_too_long_gives_way_without_overstretching(cmu_walk):
    # the left foot's second stance held 15 frames longer, as a contact carried over from
    # another clip can be: the hip walks on until a planted ankle is out of the leg's
    # reach; the pin gives way as far as needed (after the body came down what it may),
    # so the leg is never stretched beyond its length and does not snap back
    s, e = intervals(detect_contacts(cmu_walk).left.mask)[1]
    mask = np.zeros(cmu_walk.n_frames, bool)
    mask[s:e + 16] = True
    locked = lock_feet(cmu_walk, {"L": mask, "R": np.zeros_like(mask)})
    leg = find_legs(cmu_walk.skeleton).left
    p0, p1 = forward_kinematics(cmu_walk).positions, forward_kinematics(locked).positions
    reach = np.linalg.norm(p0[0, leg.knee] - p0[0, leg.hip]) \
        + np.linalg.norm(p0[0, leg.foot] - p0[0, leg.knee])
    assert np.all(np.linalg.norm(p1[:, leg.foot] - p1[:, leg.hip], axis=1) <= reach + 1e-6)
    # inside the real stance the foot stands still
    held = p1[s + EASE_FRAMES:e - EASE_FRAMES, leg.foot][:, [0, 2]]
    assert np.ptp(held, axis=0).max() < 0.5 * max(np.ptp(p0[s:e + 1, leg.foot][:, [0, 2]],
                                                         axis=0).max(), 1e-3) + 0.05
    assert acceleration_report(locked, cmu_walk, cmu_walk).ratio <= 2.0
    # far from the lock the clip is its own
    np.testing.assert_allclose(p1[e + 16 + 3 * EASE_FRAMES:], p0[e + 16 + 3 * EASE_FRAMES:],
                               atol=1e-9)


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


def _planted_speed(motion: Motion, masks: dict) -> float:
    """Mean ground speed of the foot's slower point (ankle or toe) while planted."""
    kin = forward_kinematics(motion)
    speeds = []
    for leg in find_legs(motion.skeleton):
        step = [np.linalg.norm(np.diff(kin.positions[:, j][:, [0, 2]], axis=0), axis=1)
                for j in (leg.foot, leg.toe)]
        both = masks[leg.side][1:] & masks[leg.side][:-1]
        speeds.append(np.minimum(*step)[both] / motion.frame_time)
    return float(np.concatenate(speeds).mean())


@pytest.mark.parametrize("pair", ["cmu walk+turn", "cmu walk+run", "bn walk+happy",
                                  "bn walk+run"])
def test_lock_feet_reduces_skating_on_real_pairs(pair):
    """Blends of different real recordings (two rig families): the planted foot slides
    less with the lock (measured: 17–32 % less), and nothing pops."""
    import warnings

    from bandai_clips import BANDAI, BN_RUN, BN_WALK, BN_WALK_HAPPY
    from real_clips import DATA

    from morph_app.motion.blend import _carried_contacts

    if pair.startswith("bn") and not BANDAI.exists():
        pytest.skip("tests/data/bandai_namco is not shipped here")
    files = {"cmu walk+turn": (DATA / "cmu_07_01_walk_30fps.bvh",
                               DATA / "cmu_16_30_walk_turn_30fps.bvh"),
             "cmu walk+run": (DATA / "cmu_07_01_walk_30fps.bvh",
                              DATA / "cmu_09_01_run_30fps.bvh"),
             "bn walk+happy": (BN_WALK, BN_WALK_HAPPY), "bn walk+run": (BN_WALK, BN_RUN)}
    a, b = (read_bvh(p) for p in files[pair])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        loose = blend_motions(a, b, 0.5, "features")
        locked = blend_motions(a, b, 0.5, alignment=loose.alignment, lock_feet=True)
    masks = _carried_contacts(a, b, loose.frames_a, loose.frames_b, 0.5, None,
                              loose.alignment)
    assert _planted_speed(locked.motion, masks) < 0.88 * _planted_speed(loose.motion, masks)
    assert acceleration_report(locked.motion, a, b).ratio <= 2.0
