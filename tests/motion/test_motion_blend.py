"""Blending two motions: end points, feature times honoured, the paper's Fig. 5 claim."""

from pathlib import Path

import numpy as np
import pytest

from morph_app import InputError
from morph_app.motion import (
    align_motions,
    analyze_gait,
    blend_motions,
    detect_knee_crossings,
    format_bvh,
    parse_bvh,
    read_bvh,
    resolve_features,
    srv_geodesic,
)

RES = Path(__file__).resolve().parents[2] / "resources" / "motion"
METHODS = ["linear", "elastic", "reparam", "features"]


@pytest.fixture(scope="module")
def fig5():
    return read_bvh(RES / "walk_a.bvh"), read_bvh(RES / "walk_b_delayed.bvh")


@pytest.fixture(scope="module")
def alignments(fig5):
    a, b = fig5
    return {m: align_motions(a, b, m) for m in METHODS}


def _rot(m):
    return m.channels[:, m.skeleton.columns("rotation")]


@pytest.mark.parametrize("method", METHODS)
def test_end_points_reproduce_the_inputs(fig5, alignments, method):
    a, b = fig5
    r0 = blend_motions(a, b, 0.0, alignment=alignments[method]).motion
    assert r0.n_frames == a.n_frames
    assert np.max(np.abs(_rot(r0) - _rot(a))) < 1e-6
    assert np.max(np.abs(r0.channels[:, :3] - a.channels[:, :3])) < 0.2  # integrated root, cm
    r1 = blend_motions(a, b, 1.0, alignment=alignments[method]).motion
    assert r1.n_frames == b.n_frames
    # time-aligned: frame j of the blend at t = 1 is frame j of B (up to resampling)
    assert np.max(np.abs(_rot(r1) - _rot(b))) < 0.5  # degrees
    assert np.max(np.abs(r1.channels[:, :3] - b.channels[:, :3])) < 0.5


def test_durations_interpolate(fig5, alignments):
    a, b = fig5
    for m in METHODS:
        r = blend_motions(a, b, 0.3, alignment=alignments[m]).motion
        expect = 0.7 * a.duration + 0.3 * b.duration
        # to the nearest whole frame at clip A's rate, which the output keeps exactly
        assert r.frame_time == a.frame_time
        assert abs(r.duration - expect) <= 0.5 * a.frame_time + 1e-9


def test_the_output_keeps_clip_a_frame_rate_or_the_one_asked_for(fig5, alignments):
    """30 fps and 24 fps in, 30 fps out (not 26.5); ``frame_time`` sets another."""
    a, b = fig5
    b24 = b.with_channels(b.channels, frame_time=1 / 24)
    al = alignments["linear"]
    r = blend_motions(a, b24, 0.5, "linear")
    assert r.motion.frame_time == a.frame_time
    expect = 0.5 * a.duration + 0.5 * b24.duration
    assert abs(r.motion.duration - expect) <= 0.5 * a.frame_time + 1e-9
    r60 = blend_motions(a, b, 0.3, alignment=al, frame_time=1 / 60)
    assert r60.motion.frame_time == 1 / 60
    assert abs(r60.motion.duration - (0.7 * a.duration + 0.3 * b.duration)) <= 1 / 120 + 1e-9
    d = r.as_dict()
    assert d["fps"] == pytest.approx(30.0)
    assert d["alignment"]["fps"] == {"a": pytest.approx(30.0), "b": pytest.approx(24.0)}
    with pytest.raises(InputError, match="frame time"):
        blend_motions(a, b, 0.3, alignment=al, frame_time=0.0)


def test_features_honour_the_feature_times(fig5, alignments):
    a, b = fig5
    al = alignments["features"]
    fa, fb = al.features
    np.testing.assert_allclose(fa.times, detect_knee_crossings(a).times)
    np.testing.assert_allclose(fb.times, detect_knee_crossings(b).times)
    # φ passes through the landmarks (hard mode: up to the solver grid)
    assert np.max(al.landmark_residuals()) < 1.0 / (len(al.grid) - 1)
    # without landmarks the DP aligns the first crossings differently (it skips B's delay
    # steps), so the landmark term is doing something
    rep = alignments["reparam"]
    assert np.max(np.abs(np.interp(fa.params, rep.grid, rep.warp) - fb.params)) > 0.05
    # and the blend's own knee crossings fall at the interpolated feature times
    t = 0.5
    r = blend_motions(a, b, t, alignment=al).motion
    found = detect_knee_crossings(r).times
    np.testing.assert_allclose(found, (1 - t) * fa.times + t * fb.times, atol=2 * r.frame_time)


def test_soft_landmarks_with_large_lambda_come_close(fig5):
    a, b = fig5
    al = align_motions(a, b, "features", landmark_mode="soft", lam=100.0)
    assert np.max(al.landmark_residuals()) < 0.02


def test_fig5_linear_double_steps_features_none(fig5, alignments):
    """The paper's claim (§4.2): linear blending takes double steps, features does not."""
    a, b = fig5
    ts = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
    lin = [analyze_gait(blend_motions(a, b, t, alignment=alignments["linear"]).motion)
           for t in ts]
    feat = [analyze_gait(blend_motions(a, b, t, alignment=alignments["features"]).motion)
            for t in ts]
    assert sum(g.alternation_errors > 0 for g in lin) >= 3, [g.sequence for g in lin]
    assert sum(g.alternation_errors for g in feat) == 0, [g.sequence for g in feat]
    assert all(g.sequence.startswith("RLRLRL") for g in feat)  # both clips start right
    assert np.mean([g.sliding for g in feat]) < 0.5 * np.mean([g.sliding for g in lin])


def test_blend_writes_back_to_bvh(fig5, alignments):
    a, b = fig5
    r = blend_motions(a, b, 0.5, alignment=alignments["features"]).motion
    back = parse_bvh(format_bvh(r))
    np.testing.assert_array_equal(back.channels, r.channels)
    assert back.skeleton.difference(a.skeleton) is None


def test_different_skeletons_say_how(fig5):
    a, _ = fig5
    snippet = read_bvh(Path(__file__).with_name("cgspeed_snippet.bvh"))
    with pytest.raises(InputError, match="different skeletons: the skeletons have 21 and 11"):
        blend_motions(a, snippet, 0.5, "linear")
    # same joints, another channel order
    text = format_bvh(a).replace("CHANNELS 3 Zrotation Yrotation Xrotation",
                                 "CHANNELS 3 Xrotation Yrotation Zrotation", 1)
    with pytest.raises(InputError, match="channel layout of joint 'LeftUpLeg'"):
        blend_motions(a, parse_bvh(text), 0.5, "linear")
    with pytest.raises(InputError, match="unknown blend method"):
        blend_motions(a, a, 0.5, "cubic")
    with pytest.raises(InputError, match="blend weight"):
        blend_motions(a, a, 1.5, "linear")


def test_manual_feature_times(fig5):
    a, b = fig5
    fa, fb = resolve_features(a, b, "1.0,2.3,3.5:1.9,2.9,3.9")
    np.testing.assert_allclose(fa.params, np.array([1.0, 2.3, 3.5]) / a.duration)
    with pytest.raises(InputError, match="pair up"):
        resolve_features(a, b, "1.0,2.3:1.9")
    with pytest.raises(InputError, match="must lie in"):
        resolve_features(a, b, "1.0,99:1.9,2.0")
    with pytest.raises(InputError, match="must increase"):
        resolve_features(a, b, "2.0,1.0:1.9,2.0")
    with pytest.raises(InputError, match="look like"):
        resolve_features(a, b, "1.0,2.0")


def test_srv_geodesic_against_known_cases(rng):
    s = np.linspace(0, 1, 50)
    # two straight segments in one direction: the geodesic stays straight, its length
    # interpolates and it starts at the interpolated start point
    c0 = np.outer(s, [1.0, 2.0, 0.0])
    c1 = np.outer(s ** 2, [3.0, 6.0, 0.0]) + [1.0, 0.0, 0.0]
    mid = srv_geodesic(c0, c1, 0.25)
    np.testing.assert_allclose(mid[0], [0.25, 0.0, 0.0])
    d = np.diff(mid, axis=0)
    cos = d @ np.array([1, 2, 0]) / np.linalg.norm(d, axis=1) / np.sqrt(5)
    np.testing.assert_allclose(cos, 1.0, atol=1e-12)
    total = np.linalg.norm(d, axis=1).sum()
    # length = interpolated length × ∫ |(1 − t) q̂0 + t q̂1|²; the unit curves have speeds 1 and
    # (s_k + s_k+1) per segment, so |q̂0| = 1 and |q̂1| = √(s_k + s_k+1), both along one line
    speed1 = s[1:] + s[:-1]
    expect = 1.5 * np.sqrt(5) * np.sum((0.75 + 0.25 * np.sqrt(speed1)) ** 2 * np.diff(s))
    np.testing.assert_allclose(total, expect, rtol=1e-12)
    # end points exact for random curves
    a, b = rng.normal(size=(40, 6)).cumsum(0), rng.normal(size=(40, 6)).cumsum(0)
    np.testing.assert_allclose(srv_geodesic(a, b, 0.0), a, atol=1e-12)
    np.testing.assert_allclose(srv_geodesic(a, b, 1.0), b, atol=1e-12)
