"""Blends, alignment and the reader on real motion capture (four CMU clips, tests/data).

The bars are those of the motion-on-real-capture issue: no pops (largest angular
acceleration at most 2× the inputs'), no drift (where the inputs agree within 0.5° the
blend is within 1°), root motion between the inputs', contacts kept within 10 points,
partial overlaps aligned within 3 frames, a known warp recovered to a fraction of a frame.
Each test that makes sense on any clip runs on all four (``real_clip``: a walk, a run, a
walk that turns through gimbal lock of the root, getting up from a chair); the rig tests
run on the walk.
"""

import numpy as np
import pytest
from real_clips import CLIPS, in_place_loop, renamed, segment, takes, time_warped

from morph_app.core.errors import InputError
from morph_app.motion import align_motions, blend_motions
from morph_app.motion.bvh import format_bvh, parse_bvh
from morph_app.motion.contacts import detect_contacts
from morph_app.motion.kinematics import forward_kinematics
from morph_app.motion.metrics import acceleration_report, net_displacement, pose_difference
from morph_app.motion.pose import align_to, pose_track, sample_quats
from morph_app.motion.rotations import quat_mul, quat_rotate
from morph_app.motion.skeleton import Motion

METHODS = ["linear", "elastic", "reparam", "features"]


@pytest.fixture(scope="module")
def clip_takes(real_clip):
    clip, m = real_clip
    return clip, takes(m, clip)


@pytest.fixture(scope="module")
def free_blends(clip_takes):
    _, (a, b) = clip_takes
    return {m: blend_motions(a, b, 0.5, m, free_ends=True) for m in METHODS[1:]}


def test_reader_forward_kinematics_and_round_trip(real_clip):
    clip, m = real_clip
    assert (m.n_frames, len(m.skeleton.joints), m.skeleton.n_channels) == (clip.frames, 31, 96)
    assert m.frame_time == 0.0333332
    again = parse_bvh(format_bvh(m))
    assert np.array_equal(again.channels, m.channels) and again.frame_time == m.frame_time
    # the file's values as the source wrote them: 4 decimals (the root position too)
    assert np.allclose(m.channels, np.round(m.channels, 4), rtol=0, atol=1e-9)
    # joint positions two ways: rotation matrices (kinematics) and quaternions (pose)
    kin = forward_kinematics(m)
    tr = pose_track(m)
    world_q = np.empty_like(tr.rotations)
    pos = np.empty((m.n_frames, len(m.skeleton.joints), 3))
    for k, j in enumerate(m.skeleton.joints):
        if j.parent < 0:
            world_q[:, k], pos[:, k] = tr.rotations[:, 0], tr.root_position
        else:
            world_q[:, k] = quat_mul(world_q[:, j.parent], tr.rotations[:, k])
            pos[:, k] = pos[:, j.parent] + quat_rotate(world_q[:, j.parent], j.offset)
    np.testing.assert_allclose(pos, kin.positions, atol=1e-11)


def test_euler_flips_change_nothing(real_clip):
    # rewrite some frames of a ZYX joint with the other Euler solution of the same
    # rotation (a+180, 180−b, c+180): a flip a file may contain; it must not reach anything
    _, m = real_clip
    k = m.skeleton.index("LeftUpLeg")
    cols = m.skeleton.channel_start[k] + np.arange(3)
    ch = m.channels.copy()
    rows = np.arange(10, 30, 3)
    z, y, x = ch[rows][:, cols].T
    ch[np.ix_(rows, cols)] = np.c_[z + 180, 180 - y, x - 180]
    flipped = Motion(m.skeleton, ch, m.frame_time)
    np.testing.assert_allclose(forward_kinematics(flipped).positions,
                               forward_kinematics(m).positions, atol=1e-9)
    np.testing.assert_allclose(pose_difference(pose_track(flipped).rotations,
                                               pose_track(m).rotations), 0.0, atol=1e-6)
    blend = blend_motions(flipped, m, 0.5, "linear").motion
    assert np.abs(np.diff(blend.channels[:, cols], axis=0)).max() < 30.0  # no 180° jumps
    np.testing.assert_allclose(forward_kinematics(blend).positions,
                               forward_kinematics(m).positions, atol=1e-6)


@pytest.mark.parametrize("method", METHODS)
def test_no_pops_on_real_takes(clip_takes, free_blends, method):
    _, (a, b) = clip_takes
    res = free_blends[method] if method != "linear" else blend_motions(a, b, 0.5, method)
    rep = acceleration_report(res.motion, a, b)
    assert rep.ratio <= 2.0, rep


@pytest.mark.parametrize("method", METHODS[1:])
def test_free_ends_align_the_offset_takes_within_3_frames(clip_takes, free_blends, method):
    clip, _ = clip_takes
    al = free_blends[method].alignment
    err = np.abs(al.frames_b() - (al.frames_a() - clip.offset))
    assert err.max() <= 3.0, err.max()
    # the overlap found is the true one: A from the offset to its end, B from its start
    assert abs(al.frames_a()[0] - clip.offset) <= 1.0 and abs(al.frames_b()[0]) <= 1.0
    assert abs(al.frames_a()[-1] - (clip.take - 1)) <= 1.0


def _aligned_inputs(res, a, b):
    qa = sample_quats(pose_track(a).rotations, res.frames_a)
    qb = sample_quats(align_to(pose_track(b).rotations, pose_track(a).rotations),
                      res.frames_b)
    return qa, qb


@pytest.mark.parametrize("method", METHODS[1:])
def test_no_drift_where_the_takes_agree(clip_takes, free_blends, method):
    _, (a, b) = clip_takes
    res = free_blends[method]
    qa, qb = _aligned_inputs(res, a, b)
    q = pose_track(res.motion).rotations
    agree = pose_difference(qa[:, 1:], qb[:, 1:]) < 0.5  # the root's heading is separate
    assert agree.mean() > 0.5
    dev = np.maximum(pose_difference(q[:, 1:], qa[:, 1:]), pose_difference(q[:, 1:], qb[:, 1:]))
    assert dev[agree].max() < 1.0


def test_no_drift_between_different_takes(real_clip):
    # two takes of different speed: wherever they still agree, the blend stays with them
    _, m = real_clip
    b = time_warped(m, lambda u: u ** 1.3, int(round(0.9 * m.n_frames)))
    res = blend_motions(m, b, 0.5, "reparam")
    qa, qb = _aligned_inputs(res, m, b)
    q = pose_track(res.motion).rotations
    agree = pose_difference(qa, qb) < 0.5
    dev = np.maximum(pose_difference(q, qa), pose_difference(q, qb))
    assert agree.any() and dev[agree].max() < 1.0
    assert acceleration_report(res.motion, m, b).ratio <= 2.0


@pytest.mark.parametrize("method", METHODS[1:])
def test_root_motion_and_contacts_are_kept(clip_takes, free_blends, method):
    _, (a, b) = clip_takes
    res = free_blends[method]
    ia = np.round(res.frames_a[[0, -1]]).astype(int)
    ib = np.round(res.frames_b[[0, -1]]).astype(int)
    da = net_displacement(segment(a, ia[0], ia[1] + 1))
    db = net_displacement(segment(b, ib[0], ib[1] + 1))
    d = net_displacement(res.motion)
    slack = 0.1 * np.maximum(np.abs(da), np.abs(db)).max()
    assert np.all(d >= np.minimum(da, db) - slack) and np.all(d <= np.maximum(da, db) + slack)
    ca = detect_contacts(segment(a, ia[0], ia[1] + 1)).fraction
    cb = detect_contacts(segment(b, ib[0], ib[1] + 1)).fraction
    assert min(ca, cb) - 0.1 <= res.contacts.fraction <= max(ca, cb) + 0.1


def test_known_time_warp_is_recovered_on_real_capture(real_clip):
    _, m = real_clip
    gamma = lambda u: u + 0.07 * np.sin(2 * np.pi * u)  # noqa: E731
    b = time_warped(m, gamma, int(round(1.14 * m.n_frames)))
    al = align_motions(m, b, "reparam")
    err = np.abs(gamma(al.warp) - al.grid) * (m.n_frames - 1)  # in frames of A
    assert np.median(err) < 0.3 and err.max() < 1.5


def test_blend_weights_at_the_ends_reproduce_the_inputs(real_clip):
    _, m = real_clip
    b = time_warped(m, lambda u: u ** 1.2, m.n_frames)
    for t, src in ((0.0, m), (1.0, b)):
        res = blend_motions(m, b, t, "reparam")
        assert res.motion.n_frames == src.n_frames
        np.testing.assert_allclose(forward_kinematics(res.motion).positions,
                                   forward_kinematics(src).positions, atol=1e-6)


@pytest.mark.parametrize("name", [n for n, c in CLIPS.items() if c.loop is not None])
def test_cyclic_alignment_finds_the_phase_of_a_loop(real_motions, name):
    clip = CLIPS[name]
    a = in_place_loop(real_motions[name], clip)
    shift = (clip.loop[1] - clip.loop[0]) // 3
    b = Motion(a.skeleton, np.roll(a.channels, -shift, axis=0), a.frame_time)
    al = align_motions(a, b, "reparam", cyclic=True)
    n = al.frames[1]
    d = np.mod(al.frames_b() - (al.frames_a() - shift), n)
    assert np.minimum(d, n - d).max() <= 1.0
    res = blend_motions(a, b, 0.5, alignment=al)
    assert res.motion.n_frames == n and acceleration_report(res.motion, a, b).ratio <= 2.0


def test_namespaced_rig_blends_and_finds_its_features(cmu_walk):
    mixamo = renamed(cmu_walk, lambda n: f"mixamorig:{n}")
    assert mixamo.skeleton.difference(cmu_walk.skeleton) is None
    res = blend_motions(mixamo, cmu_walk, 0.5, "features")
    assert res.alignment.features is not None and len(res.alignment.features[0]) >= 1
    assert res.motion.skeleton.names[0] == "mixamorig:Hips"
    # the prefix changes nothing: the same blend, features and contacts as the plain rig's
    plain = blend_motions(cmu_walk, cmu_walk, 0.5, "features")
    np.testing.assert_array_equal(res.motion.channels, plain.motion.channels)
    np.testing.assert_array_equal(res.alignment.features[0].times,
                                  plain.alignment.features[0].times)
    for got, want in zip(res.contacts, plain.contacts, strict=True):
        np.testing.assert_array_equal(got.mask, want.mask)


def test_unknown_feet_fall_back_with_a_warning(cmu_walk):
    odd = renamed(cmu_walk, lambda n: {"LeftFoot": "Lft_Ank", "RightFoot": "Rgt_Ank"}.get(n, n)
                  .replace("Foot", "Pes"))
    b = time_warped(odd, lambda u: u ** 1.1, 79)
    with pytest.warns(UserWarning, match="without features"):
        res = blend_motions(odd, b, 0.5, "features")
    assert res.alignment.features is None and res.contacts is None
    for method in ("linear", "elastic", "reparam"):
        blend_motions(odd, b, 0.5, method)  # never need the feet
    named = blend_motions(odd, b, 0.5, "features", feet="Lft_Ank,Rgt_Ank")
    # named feet: the blend the original names give, contacts included
    plain = blend_motions(cmu_walk, time_warped(cmu_walk, lambda u: u ** 1.1, 79), 0.5,
                          "features")
    assert named.alignment.features is not None
    np.testing.assert_array_equal(named.motion.channels, plain.motion.channels)
    for got, want in zip(named.contacts, plain.contacts, strict=True):
        np.testing.assert_array_equal(got.mask, want.mask)


def test_different_joint_sets_are_refused_with_the_joints_named(cmu_walk):
    other = renamed(cmu_walk, lambda n: "Tail" if n == "LThumb" else n)
    with pytest.raises(InputError, match="different skeletons.*LThumb.*Tail"):
        blend_motions(cmu_walk, other, 0.5, "linear")


def test_neighborhood_reaches_steep_slopes_and_is_bounded(cmu_walk):
    # B dwells on the middle of A: 60 % of its frames show 16 % of A (φ' ≈ 7.7 there)
    def gamma(u):
        return np.interp(u, [0, 0.2, 0.8, 1], [0, 0.42, 0.58, 1])
    b = time_warped(cmu_walk, gamma, 160)
    errors = {}
    for nb in (3, 10):
        al = align_motions(cmu_walk, b, "reparam", neighborhood=nb)
        slope = np.diff(al.warp) / np.diff(al.grid)
        assert slope.max() <= nb + 1e-9
        errors[nb] = (np.abs(gamma(al.warp) - al.grid) * (cmu_walk.n_frames - 1)).max()
    assert errors[10] < 1.0 < errors[3]
    with pytest.raises(InputError, match="neighborhood"):
        align_motions(cmu_walk, b, "reparam", neighborhood=31)


def test_json_ready_summary(real_clips_walk_blends):
    d = real_clips_walk_blends["features"].as_dict()
    assert set(d) >= {"alignment", "contacts", "energy", "output_frames"}
    w = d["alignment"]["warp"]
    assert len(w["frames_a"]) == len(w["times_b"]) and np.all(np.diff(w["times_b"]) >= 0)
    assert set(d["contacts"]) == {"L", "R"}
    assert np.isfinite(d["energy"])


@pytest.fixture(scope="module")
def real_clips_walk_blends(cmu_walk):
    a, b = segment(cmu_walk, 0, 60), segment(cmu_walk, 15, 79)
    return {"features": blend_motions(a, b, 0.5, "features", free_ends=True)}
