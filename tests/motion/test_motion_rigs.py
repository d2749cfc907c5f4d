"""Rigs of another family than CMU's: position channels on every joint (local translation,
not added to the OFFSET), read off the data or as the user says."""

import warnings

import numpy as np
import pytest
from bandai_clips import BN_RUN, BN_WALK, BN_WALK_HAPPY, bandai, needs_bandai

from morph_app import InputError
from morph_app.motion.blend import blend_motions
from morph_app.motion.bvh import detect_position_channels, format_bvh, parse_bvh
from morph_app.motion.contacts import detect_contacts
from morph_app.motion.kinematics import forward_kinematics
from morph_app.motion.metrics import acceleration_report, net_displacement
from morph_app.motion.pose import pose_track
from morph_app.motion.rig import find_carrier, find_legs
from morph_app.motion.rotations import euler_to_quat, quat_mul, quat_to_euler, yaw_quat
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
    with pytest.raises(InputError, match="position_channels must be 'auto' or one of"):
        bandai(BN_RUN, position_channels="sideways")


def test_clips_read_two_ways_do_not_blend():
    a, b = bandai(BN_WALK), bandai(BN_WALK_HAPPY, position_channels="added")
    assert "position channels" in a.skeleton.difference(b.skeleton)


# -- a static reference root: the hips carry the body --------------------------------------

def turned(m: Motion, angle: float) -> Motion:
    """``m`` facing ``angle`` radians further round the up axis: the hips' rotation and
    position turned in the reference root's frame (the root itself is static)."""
    sk = m.skeleton
    s = sk.channel_start[sk.index("Hips")]
    order = sk.joints[sk.index("Hips")].rotation_order
    rot = slice(s + 3, s + 6)
    ch = m.channels.copy()
    q = quat_mul(yaw_quat(np.full(len(ch), angle), 1), euler_to_quat(order, ch[:, rot]))
    ch[:, rot] = quat_to_euler(q, order, ch[0, rot])
    c, si = np.cos(angle), np.sin(angle)
    x, z = ch[:, s].copy(), ch[:, s + 2].copy()
    ch[:, s], ch[:, s + 2] = c * x + si * z, -si * x + c * z
    return Motion(sk, ch, m.frame_time)


def test_the_carrier_is_the_hips_below_a_static_root(cmu_walk):
    m = bandai(BN_WALK)
    assert find_carrier(m) == m.skeleton.index("Hips")
    assert find_carrier(cmu_walk) == 0  # CMU's root is the hips and moves
    track = pose_track(m)
    assert track.carrier.joint == m.skeleton.index("Hips")
    # heading and root motion are the hips': the walk goes along +Z, facing it
    np.testing.assert_allclose(track.root_position, forward_kinematics(m).positions[:, 1],
                               atol=1e-9)
    assert track.root_position[-1, 2] - track.root_position[0, 2] > 300
    assert abs(np.degrees(np.median(track.heading))) < 20


def test_opposite_facing_takes_blend_into_a_walk_not_a_walk_on_the_spot():
    """Two takes facing opposite ways under a static reference root: the blend travels as
    far as the inputs do (between them), stays planted as often, and does not pop (with
    the static root as carrier it walked on the spot, feet never planted, the hips
    flipping: 31 of ~440 cm, contacts 1 %, acceleration ratio 5)."""
    a, b = bandai(BN_WALK), turned(bandai(BN_WALK_HAPPY), np.pi)
    assert np.linalg.norm(net_displacement(b)) == pytest.approx(
        np.linalg.norm(net_displacement(bandai(BN_WALK_HAPPY))), rel=1e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = blend_motions(a, b, 0.5, "features")
    travel = [np.linalg.norm(net_displacement(m)) for m in (a, b, res.motion)]
    assert min(travel[:2]) * 0.95 <= travel[2] <= max(travel[:2]) * 1.05
    fa, fb = detect_contacts(a).fraction, detect_contacts(b).fraction
    assert abs(res.contacts.fraction - 0.5 * (fa + fb)) < 0.1
    assert acceleration_report(res.motion, a, b).ratio <= 1.5
    # the reference root stays where it was, and the rig is written as it came
    root = res.motion.channels[:, :6]
    np.testing.assert_allclose(root, 0.0, atol=1e-9)
    back = parse_bvh(format_bvh(res.motion))
    assert back.skeleton.difference(a.skeleton) is None
    np.testing.assert_allclose(forward_kinematics(back).positions,
                               forward_kinematics(res.motion).positions, atol=1e-6)


def test_a_turned_take_blends_with_itself_into_itself():
    """Carrier frame round trip: the same take facing two ways, at t = 0 and 1, gives the
    inputs back (heading, hips position and every joint)."""
    a = bandai(BN_RUN)
    b = turned(a, 0.5 * np.pi)
    for t, ref in ((0.0, a), (1.0, b)):
        out = blend_motions(a, b, t, "linear").motion
        np.testing.assert_allclose(forward_kinematics(out).positions,
                                   forward_kinematics(ref).positions, atol=1e-6)


def test_the_hemisphere_of_a_joint_that_spins():
    """A joint spinning twice round (a pirouette's hips, a wheel): its quaternion track
    goes once round the unit circle, its mean is about zero, so the side of B's track
    cannot be read from means; frame by frame it can."""
    from morph_app.motion.pose import align_to

    def spin(phase):
        ang = np.linspace(0.0, 4 * np.pi, 120) + phase
        return np.stack([np.cos(ang / 2), 0 * ang, np.sin(ang / 2), 0 * ang], axis=1)[:, None]

    qa, qb = spin(0.0), -spin(0.1)  # B: the other hemisphere, a little ahead
    assert np.linalg.norm(qa.mean(axis=0)) < 0.05 and np.linalg.norm(qb.mean(axis=0)) < 0.05
    out = align_to(qb, qa)
    assert np.all(np.sum(out[:, 0] * qa[:, 0], axis=-1) > 0.99)
    np.testing.assert_allclose(align_to(-qb, qa), out)
