"""Foot locking removes skating without popping, and a clip without steps falls back."""

import numpy as np
import pytest
from real_clips import segment

from morph_app.motion import blend_motions
from morph_app.motion.bvh import read_bvh
from morph_app.motion.contacts import detect_contacts, intervals
from morph_app.motion.kinematics import forward_kinematics
from morph_app.motion.locking import EASE_FRAMES, lock_feet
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
    # the root is untouched: locking moves legs, not the character
    root = forward_kinematics(loose.motion).positions[:, 0]
    np.testing.assert_allclose(forward_kinematics(locked).positions[:, 0], root, atol=1e-9)


def test_lock_feet_option_keeps_contacts(cmu_walk):
    a, b = segment(cmu_walk, 0, 60), segment(cmu_walk, 15, 79)
    res = blend_motions(a, b, 0.5, "features", free_ends=True, lock_feet=True)
    assert res.contacts is not None and 0.4 < res.contacts.fraction < 0.8
    assert acceleration_report(res.motion, a, b).ratio <= 2.0


def test_a_lock_ends_before_its_anchor_is_out_of_reach(cmu_walk):
    # the left foot's second stance held 15 frames longer, as a contact carried over from
    # another clip can be: the hip walks on until the planted ankle is out of the leg's
    # reach, and a lock held there would have to stretch the leg and snap it back
    s, e = intervals(detect_contacts(cmu_walk).left.mask)[1]
    mask = np.zeros(cmu_walk.n_frames, bool)
    mask[s:e + 16] = True
    locked = lock_feet(cmu_walk, {"L": mask, "R": np.zeros_like(mask)})
    leg = find_legs(cmu_walk.skeleton).left
    p0, p1 = forward_kinematics(cmu_walk).positions, forward_kinematics(locked).positions
    reach = np.linalg.norm(p0[0, leg.knee] - p0[0, leg.hip]) \
        + np.linalg.norm(p0[0, leg.foot] - p0[0, leg.knee])
    anchored = p0[:, leg.foot].copy()
    anchored[:, [0, 2]] = p0[s, leg.foot, [0, 2]]
    beyond = np.flatnonzero(np.linalg.norm(anchored - p0[:, leg.hip], axis=1) > reach)
    out = beyond[beyond > s][0]
    assert out <= e + 15  # the case is real: the longer lock would overreach
    # fully locked, the ankle holds its anchor; from the frame it could not, the leg is
    # the clip's own (eased out before, not snapped back after)
    held = p1[s + EASE_FRAMES:out - EASE_FRAMES, leg.foot][:, [0, 2]]
    assert len(held) and np.abs(held - p0[s, leg.foot, [0, 2]]).max() < 1e-9
    np.testing.assert_allclose(p1[out:], p0[out:], atol=1e-9)
    assert acceleration_report(locked, cmu_walk, cmu_walk).ratio <= 2.0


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
