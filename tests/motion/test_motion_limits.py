"""Bounded input: deep hierarchies and absurd frame counts are clean InputErrors."""

import tracemalloc

import numpy as np
import pytest

from morph_app.core.errors import InputError
from morph_app.motion.bvh import MAX_DEPTH, parse_bvh


def _chain(depth: int) -> str:
    lines = ["HIERARCHY", "ROOT j0", "{", "OFFSET 0 0 0", "CHANNELS 3 Zrotation Xrotation "
             "Yrotation"]
    for k in range(1, depth):
        lines += [f"JOINT j{k}", "{", "OFFSET 0 1 0", "CHANNELS 1 Xrotation"]
    lines += ["}"] * depth
    lines += ["MOTION", "Frames: 1", "Frame Time: 0.04", " ".join(["0"] * (3 + depth - 1))]
    return "\n".join(lines) + "\n"


def test_5000_nested_joints_are_refused_without_recursion_error():
    with pytest.raises(InputError, match=f"more than {MAX_DEPTH} deep"):
        parse_bvh(_chain(5000), "deep.bvh")


def test_deep_but_allowed_hierarchy_parses():
    m = parse_bvh(_chain(200), "ok.bvh")
    assert len(m.skeleton.joints) == 200 and m.skeleton.joints[-1].parent == 198


def test_huge_frame_claim_is_checked_against_the_rows_before_allocating():
    text = _chain(3).replace("Frames: 1", "Frames: 999999999999")
    tracemalloc.start()
    try:
        with pytest.raises(InputError, match="Frames says 999999999999, but only 1 rows"):
            parse_bvh(text, "big.bvh")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 50e6  # nothing the size of the claim was allocated


def test_frames_claim_matching_the_rows_reads():
    m = parse_bvh(_chain(3), "small.bvh")
    assert m.n_frames == 1 and np.all(m.channels == 0)


@pytest.mark.parametrize("method", ["linear", "elastic", "reparam"])
def test_two_frame_clips_blend(cmu_walk, method):
    from morph_app.motion import blend_motions
    from morph_app.motion.kinematics import forward_kinematics
    from morph_app.motion.skeleton import Motion

    a = Motion(cmu_walk.skeleton, cmu_walk.channels[:2], cmu_walk.frame_time)
    b = Motion(cmu_walk.skeleton, cmu_walk.channels[5:8], cmu_walk.frame_time)
    mid = blend_motions(a, b, 0.3, method).motion
    assert mid.n_frames >= 2 and np.all(np.isfinite(mid.channels))
    # even this short, the ends of the blend are the clips themselves (joint positions)
    for t, clip in ((0.0, a), (1.0, b)):
        end = blend_motions(a, b, t, method).motion
        assert end.n_frames == clip.n_frames, t
        np.testing.assert_allclose(forward_kinematics(end).positions,
                                   forward_kinematics(clip).positions, atol=1e-8)
