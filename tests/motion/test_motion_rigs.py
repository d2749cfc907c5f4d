"""Rigs of another family than CMU's: position channels on every joint (local translation,
not added to the OFFSET), read off the data or as the user says."""

import numpy as np
import pytest
from bandai_clips import BN_RUN, BN_WALK, BN_WALK_HAPPY, bandai, needs_bandai

from morph_app import InputError
from morph_app.motion.bvh import detect_position_channels, format_bvh, parse_bvh
from morph_app.motion.contacts import detect_contacts
from morph_app.motion.kinematics import forward_kinematics
from morph_app.motion.rig import find_legs
from morph_app.motion.skeleton import Motion, PositionChannels, Skeleton

pytestmark = needs_bandai


def _bone(kin, sk, child):
    return np.linalg.norm(kin.positions[:, child] - kin.positions[:, sk.joints[child].parent],
                          axis=1)


@pytest.mark.parametrize("path", [BN_WALK, BN_WALK_HAPPY, BN_RUN], ids=lambda p: p.stem)
def test_six_channel_joints_are_read_as_local_translation(path):
    m = bandai(path)
    sk = m.skeleton
    assert sk.position_channels is PositionChannels.TRANSLATION
    assert all(len(j.channels) == 6 for j in sk.joints)
    kin = forward_kinematics(m)
    # every bone is as long as its OFFSET says (the channels equal it), in every frame
    for k, j in enumerate(sk.joints[2:], start=2):
        np.testing.assert_allclose(_bone(kin, sk, k), np.linalg.norm(j.offset), rtol=1e-4,
                                   atol=1e-4)
    # the static reference root sits at the origin; the hips where their channels say
    hips = sk.index("Hips")
    np.testing.assert_allclose(kin.positions[:, hips],
                               m.channels[:, sk.channel_start[hips]:sk.channel_start[hips] + 3],
                               atol=1e-9)
    # a standing adult: thigh + shin about 80 cm (a doubled rig would read 160 cm)
    legs = find_legs(sk)
    leg = np.mean(_bone(kin, sk, legs.left.knee) + _bone(kin, sk, legs.left.foot))
    assert 70 < leg < 95


def test_added_reading_doubles_the_bones_and_loses_the_contacts():
    """What the old reading did: every bone doubled, the feet never on the floor."""
    right, added = bandai(BN_WALK), bandai(BN_WALK, position_channels="added")
    assert added.skeleton.position_channels is PositionChannels.ADDED
    kr, ka = forward_kinematics(right), forward_kinematics(added)
    shin = find_legs(right.skeleton).left.foot
    np.testing.assert_allclose(_bone(ka, added.skeleton, shin),
                               2 * _bone(kr, right.skeleton, shin), rtol=1e-3)
    walk = detect_contacts(right).fraction
    assert 0.4 < walk < 0.65  # planted about half the time, as a walk is
    assert detect_contacts(added).fraction < 0.1


def test_displacement_channels_are_detected_and_give_the_same_pose():
    """The same capture written the other way (channels = translation − OFFSET) is read
    as added, and its forward kinematics is the same to rounding."""
    m = bandai(BN_RUN)
    sk = m.skeleton
    ch = m.channels.copy()
    for k, j in enumerate(sk.joints[1:], start=1):
        s = sk.channel_start[k]
        ch[:, s:s + 3] -= j.offset
    shifted = Motion(Skeleton(sk.joints, PositionChannels.ADDED), ch, m.frame_time)
    back = parse_bvh(format_bvh(shifted))
    assert back.skeleton.position_channels is PositionChannels.ADDED
    np.testing.assert_allclose(forward_kinematics(back).positions,
                               forward_kinematics(m).positions, atol=1e-9)
    assert detect_position_channels(sk, m.channels) is PositionChannels.TRANSLATION


def test_explicit_reading_and_bad_names():
    m = bandai(BN_RUN, position_channels="translation")
    assert m.skeleton.position_channels is PositionChannels.TRANSLATION
    with pytest.raises(InputError, match="position channels"):
        Skeleton(m.skeleton.joints, "sideways")


def test_clips_read_two_ways_do_not_blend():
    a, b = bandai(BN_WALK), bandai(BN_WALK_HAPPY, position_channels="added")
    assert "position channels" in a.skeleton.difference(b.skeleton)
