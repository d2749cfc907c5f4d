"""Forward kinematics against hand-computed positions; joint-space unwrapping; walk inputs."""

from pathlib import Path

import numpy as np

from morph_app.motion import (
    analyze_gait,
    forward_kinematics,
    from_joint_space,
    generate_walk,
    parse_bvh,
    read_bvh,
    to_joint_space,
    unwrap_degrees,
)
from morph_app.motion.walkgen import ANKLE_HEIGHT

CHAIN = """HIERARCHY
ROOT base
{{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition {order}
  JOINT elbow
  {{
    OFFSET 2 0 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    End Site
    {{
      OFFSET 3 0 0
    }}
  }}
}}
MOTION
Frames: 2
Frame Time: 0.1
0 0 0 0 0 0 0 0 0
{row}
"""


def _chain(order, row):
    return parse_bvh(CHAIN.format(order=order, row=row))


def test_two_bone_chain_by_hand():
    # root at (1, 2, 3) turned 90° about Z (x → y); elbow turned 90° about Y (x → -z)
    m = _chain("Zrotation Yrotation Xrotation", "1 2 3 90 0 0 0 90 0")
    kin = forward_kinematics(m)
    np.testing.assert_allclose(kin.positions[1, 0], [1, 2, 3], atol=1e-12)
    np.testing.assert_allclose(kin.positions[1, 1], [1, 4, 3], atol=1e-12)  # + Rz (2,0,0)
    np.testing.assert_allclose(kin.end_sites[1, 1], [1, 4, 0], atol=1e-12)  # + Rz Ry (3,0,0)
    # rest frame: offsets add up
    np.testing.assert_allclose(kin.positions[0, 1], [2, 0, 0], atol=1e-12)
    np.testing.assert_allclose(kin.end_sites[0, 1], [5, 0, 0], atol=1e-12)
    assert np.all(np.isnan(kin.end_sites[:, 0]))


def test_channel_order_is_honoured():
    # Z = 90 and X = 90 on the root; the elbow's offset (2, 0, 0) lands differently:
    # ZYX: Rz Rx (2,0,0) = (0, 2, 0);  XYZ: Rx Rz (2,0,0) = Rx (0, 2, 0) = (0, 0, 2)
    zyx = _chain("Zrotation Yrotation Xrotation", "0 0 0 90 0 90 0 0 0")
    xyz = _chain("Xrotation Yrotation Zrotation", "0 0 0 90 0 90 0 0 0")
    np.testing.assert_allclose(forward_kinematics(zyx).positions[1, 1], [0, 2, 0], atol=1e-12)
    np.testing.assert_allclose(forward_kinematics(xyz).positions[1, 1], [0, 0, 2], atol=1e-12)
    # rotations stay orthonormal
    r = forward_kinematics(zyx).rotations[1]
    np.testing.assert_allclose(r @ np.swapaxes(r, -1, -2), np.broadcast_to(np.eye(3), r.shape),
                               atol=1e-12)


def test_snippet_t_pose_is_sum_of_offsets():
    m = read_bvh(Path(__file__).with_name("cgspeed_snippet.bvh"))
    kin = forward_kinematics(m)
    sk = m.skeleton
    for k in range(len(sk.joints)):
        expect = np.zeros(3)
        i = k
        while i > 0:
            expect += sk.joints[i].offset
            i = sk.joints[i].parent
        np.testing.assert_allclose(kin.positions[0, k], expect, atol=1e-12)


def test_unwrapping_removes_jumps():
    m = read_bvh(Path(__file__).with_name("cgspeed_snippet.bvh"))
    raw = np.deg2rad(m.channels[:, m.skeleton.columns("rotation")])
    assert np.max(np.abs(np.diff(raw, axis=0))) > np.pi  # the file wraps 179.3° → -179.8°
    js = to_joint_space(m)
    assert np.max(np.abs(np.diff(js.angles[1:], axis=0))) < np.deg2rad(2.0)
    np.testing.assert_allclose(np.rad2deg(js.angles[3, 1]), 179.278 - 360.0)
    # unwrapping changes angles by whole turns only: the poses are the same
    back = from_joint_space(m.skeleton, js.angles, js.translations, m.frame_time)
    np.testing.assert_allclose(forward_kinematics(back).positions,
                               forward_kinematics(m).positions, atol=1e-9)
    seq = np.array([[170.0], [179.0], [-172.0], [-160.0], [175.0]])
    np.testing.assert_allclose(unwrap_degrees(seq)[:, 0], [170, 179, 188, 200, 175])


def test_generated_walk_plants_its_feet():
    g = generate_walk(n_steps=6, cadence=115, delay=0.5, fps=60)
    kin = forward_kinematics(g.motion)
    sk = g.motion.skeleton
    toe = kin.end_sites[:, sk.index("LeftToeBase"), 1]
    ankle = kin.positions[:, sk.index("LeftFoot"), 1]
    assert abs(toe.min()) < 0.05
    assert abs(ankle.min() - ANKLE_HEIGHT) < 0.05
    gait = analyze_gait(g.motion)
    assert gait.sequence == "RLRLRL"
    assert gait.alternation_errors == 0
    assert gait.sliding < 1.5  # cm/s: only the lift-off/landing frames move at all
    truth = np.array([t for t, _ in g.truth.strikes])
    found = np.array([t for t, _ in gait.strikes])
    # a strike is read when the foot comes within 2 cm of the ground, a little before the
    # generator's touchdown: the same lead for every step
    lead = truth - found
    assert np.all((lead > 0) & (lead < 0.08))
    assert np.ptp(lead) < g.motion.frame_time
