"""BVH reading and writing: the CMU cgspeed layout, exact round trips, errors with lines."""

from pathlib import Path

import numpy as np
import pytest

from morph_app import InputError
from morph_app.motion import format_bvh, generate_walk, parse_bvh, read_bvh, write_bvh

SNIPPET = Path(__file__).with_name("cgspeed_snippet.bvh")


def test_reads_cgspeed_layout():
    m = read_bvh(SNIPPET)
    sk = m.skeleton
    assert sk.names == ["Hips", "LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "RHipJoint",
                        "RightUpLeg", "RightLeg", "RightFoot", "LowerBack", "Head"]
    assert sk.joints[0].channels == ("Xposition", "Yposition", "Zposition",
                                     "Zrotation", "Yrotation", "Xrotation")
    assert all(j.rotation_order == "ZYX" for j in sk.joints)
    assert sk.joints[sk.index("LeftLeg")].parent == sk.index("LeftUpLeg")
    np.testing.assert_array_equal(sk.joints[sk.index("LeftFoot")].end_site,
                                  [0.15764, -0.43311, 2.32255])
    assert sk.joints[sk.index("LeftLeg")].end_site is None
    assert m.channels.shape == (4, 36)
    assert m.frame_time == 0.0083333  # kept exactly, not snapped to 1/120
    assert np.all(m.channels[0] == 0.0)  # the T-pose frame
    assert m.channel("Hips", "Yrotation")[3] == 179.278


def test_round_trip_is_exact(tmp_path):
    for m in (read_bvh(SNIPPET), generate_walk(n_steps=3, fps=24).motion):
        path = tmp_path / "out.bvh"
        write_bvh(path, m)
        back = read_bvh(path)
        np.testing.assert_array_equal(back.channels, m.channels)
        assert back.frame_time == m.frame_time
        assert back.skeleton.difference(m.skeleton) is None
        for ja, jb in zip(m.skeleton.joints, back.skeleton.joints, strict=True):
            np.testing.assert_array_equal(ja.offset, jb.offset)
            assert (ja.end_site is None) == (jb.end_site is None)
            if ja.end_site is not None:
                np.testing.assert_array_equal(ja.end_site, jb.end_site)
        assert format_bvh(back) == path.read_text()


def test_full_precision_values_round_trip(rng):
    m = read_bvh(SNIPPET)
    noisy = m.with_channels(m.channels + rng.normal(size=m.channels.shape) * 1e-3)
    back = parse_bvh(format_bvh(noisy))
    np.testing.assert_array_equal(back.channels, noisy.channels)


def test_any_channel_order_and_one_axis_joints():
    text = """HIERARCHY
ROOT r
{
  OFFSET 0 0 0
  CHANNELS 6 Zrotation Xposition Xrotation Yposition Yrotation Zposition
  JOINT knee
  {
    OFFSET 0 -1 0
    CHANNELS 1 Xrotation
    End Site
    {
      OFFSET 0 -1 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.04
1 2 3 4 5 6 7
-1 -2 -3 -4 -5 -6 -7
"""
    m = parse_bvh(text)
    assert m.skeleton.joints[0].channels[:2] == ("Zrotation", "Xposition")
    assert m.skeleton.joints[1].channels == ("Xrotation",)
    np.testing.assert_array_equal(parse_bvh(format_bvh(m)).channels, m.channels)
    np.testing.assert_array_equal(m.channel("r", "Yposition"), [4, -4])


def _lines(path):
    return path.read_text().splitlines()


def _motion_start(lines):
    return next(k for k, line in enumerate(lines) if line.startswith("Frame Time")) + 1


@pytest.mark.parametrize("kind", ["truncated", "count", "numeric", "hierarchy"])
def test_bad_files_name_the_line(tmp_path, kind):
    lines = _lines(SNIPPET)
    first = _motion_start(lines)  # 0-based index of the first row
    if kind == "truncated":
        lines = lines[:-2]
        expect = len(lines)  # the last line of what remains
        words = "truncated"
    elif kind == "count":
        lines[first + 2] = lines[first + 2] + " 1.0"
        expect = first + 3
        words = "37 values"
    elif kind == "numeric":
        parts = lines[first + 1].split()
        parts[5] = "12,5"
        lines[first + 1] = " ".join(parts)
        expect = first + 2
        words = "'12,5'"
    else:
        idx = next(k for k, line in enumerate(lines) if "JOINT LeftLeg" in line) + 2
        lines[idx] = lines[idx].replace("OFFSET 2.44811", "OFFSET two")
        expect = idx + 1
        words = "'two'"
    bad = tmp_path / "bad.bvh"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as err:
        read_bvh(bad)
    msg = str(err.value)
    assert f"line {expect}:" in msg, msg
    assert words in msg, msg


def test_missing_motion_and_extra_rows(tmp_path):
    lines = _lines(SNIPPET)
    cut = next(k for k, line in enumerate(lines) if line.startswith("MOTION"))
    with pytest.raises(InputError, match="no MOTION"):
        parse_bvh("\n".join(lines[:cut]))
    with pytest.raises(InputError, match="more rows"):
        parse_bvh("\n".join(lines + [lines[-1]]))
    with pytest.raises(InputError, match="starts with HIERARCHY"):
        parse_bvh("hello")
    with pytest.raises(InputError, match="cannot read"):
        read_bvh(tmp_path / "missing.bvh")
