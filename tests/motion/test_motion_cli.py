"""``morph-app motion``: writes a BVH that reads back; user mistakes exit 2 with one line."""

from pathlib import Path

import numpy as np
import pytest

from morph_app.cli import main
from morph_app.motion import read_bvh

RES = Path(__file__).resolve().parents[2] / "resources" / "motion"
A, B = str(RES / "walk_a.bvh"), str(RES / "walk_b_delayed.bvh")
SNIPPET = str(Path(__file__).with_name("cgspeed_snippet.bvh"))


def test_motion_writes_a_bvh_that_reads_back(tmp_path, capsys):
    out = tmp_path / "blend.bvh"
    assert main(["motion", A, B, "--t", "0.25", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "method features" in text and "feature times A:" in text
    m = read_bvh(out)
    a, b = read_bvh(A), read_bvh(B)
    assert abs(m.duration - (0.75 * a.duration + 0.25 * b.duration)) < 1e-6
    assert m.skeleton.difference(a.skeleton) is None


def test_linear_with_frames(tmp_path, capsys):
    frames = tmp_path / "frames"
    out = tmp_path / "lin.bvh"
    assert main(["motion", A, B, "--method", "linear", "--out", str(out),
                 "--frames", str(frames)]) == 0
    m = read_bvh(out)
    pngs = sorted(frames.glob("frame_*.png"))
    assert len(pngs) == m.n_frames
    assert (frames / "frames.json").exists()


def test_manual_features(tmp_path):
    out = tmp_path / "f.bvh"
    assert main(["motion", A, B, "--features", "1.05,2.31,3.51:1.9,2.91,3.88",
                 "--out", str(out)]) == 0
    assert np.all(np.isfinite(read_bvh(out).channels))


@pytest.mark.parametrize("argv, words", [
    (["motion", A, SNIPPET], "different skeletons"),
    (["motion", A, B, "--t", "2"], "--t must be in [0, 1]"),
    (["motion", A, B, "--features", "1,2"], "feature times must look like"),
    (["motion", A, B, "--method", "cubic"], "invalid choice"),
    (["motion", A, "missing.bvh"], "cannot read"),
])
def test_bad_input_exits_2(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert words in err
    assert len(err.splitlines()) == 1


def test_bad_bvh_exits_2_with_line(tmp_path, capsys):
    bad = tmp_path / "bad.bvh"
    lines = Path(A).read_text().splitlines()
    bad.write_text("\n".join(lines[:-3]) + "\n")
    assert main(["motion", A, str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.bvh, line" in err and "truncated" in err


def test_out_never_replaces_a_file_unasked(tmp_path, capsys):
    import shutil

    from morph_app.cli import main
    from morph_app.motion.make_clips import _resources

    a = tmp_path / "a.bvh"
    shutil.copy(_resources() / "walk_a.bvh", a)
    before = a.read_bytes()
    rc = main(["motion", str(a), str(_resources() / "walk_b_delayed.bvh"), "--out", str(a)])
    assert rc == 2 and a.read_bytes() == before
    assert "exists" in capsys.readouterr().err
