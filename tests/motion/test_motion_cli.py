"""``morph-app motion``: writes a BVH that reads back; user mistakes exit 2 with one line."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from morph_app.cli import main
from morph_app.motion import read_bvh
from morph_app.motion.contacts import detect_contacts

RES = Path(__file__).resolve().parents[2] / "resources" / "motion"
A, B = str(RES / "walk_a.bvh"), str(RES / "walk_b_delayed.bvh")
SNIPPET = str(Path(__file__).with_name("cgspeed_snippet.bvh"))
CMU = str(Path(__file__).resolve().parents[1] / "data" / "cmu_07_01_walk_30fps.bvh")


def test_motion_writes_a_bvh_that_reads_back(tmp_path, capsys):
    out = tmp_path / "blend.bvh"
    assert main(["motion", A, B, "--t", "0.25", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "method features" in text and "feature times A:" in text
    m = read_bvh(out)
    a, b = read_bvh(A), read_bvh(B)
    # the duration interpolates to the nearest frame at clip A's rate, kept exactly
    assert abs(m.duration - (0.75 * a.duration + 0.25 * b.duration)) <= a.frame_time / 2
    assert m.frame_time == pytest.approx(a.frame_time, rel=1e-12)
    assert "at 30 fps" in text
    assert m.skeleton.difference(a.skeleton) is None


def test_fps_sets_the_output_rate(tmp_path, capsys):
    out, js = tmp_path / "blend.bvh", tmp_path / "blend.json"
    assert main(["motion", A, B, "--method", "linear", "--fps", "24", "--out", str(out),
                 "--json", str(js)]) == 0
    assert read_bvh(out).frame_time == pytest.approx(1 / 24, rel=1e-12)
    d = json.loads(js.read_text())
    assert d["fps"] == pytest.approx(24.0)
    assert d["alignment"]["fps"]["a"] == pytest.approx(30.0)
    assert main(["motion", A, B, "--fps", "0"]) == 2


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
    assert "would replace the input" in capsys.readouterr().err
    # not even with --overwrite
    rc = main(["motion", str(a), str(_resources() / "walk_b_delayed.bvh"), "--out", str(a),
               "--overwrite"])
    assert rc == 2 and a.read_bytes() == before


def test_existing_output_needs_overwrite(tmp_path, capsys):
    out = tmp_path / "blend.bvh"
    out.write_text("keep me")
    assert main(["motion", A, B, "--method", "linear", "--out", str(out)]) == 2
    assert "exists" in capsys.readouterr().err and out.read_text() == "keep me"
    assert main(["motion", A, B, "--method", "linear", "--out", str(out), "--overwrite"]) == 0
    assert read_bvh(out).n_frames > 1


def test_missing_input_is_reported_before_an_existing_output(tmp_path, capsys):
    out = tmp_path / "existing.bvh"
    out.write_text("x")
    assert main(["motion", A, str(tmp_path / "missing.bvh"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "missing.bvh" in err and "exists" not in err


def test_json_report_and_feet_on_real_capture(tmp_path, capsys):
    js = tmp_path / "blend.json"
    assert main(["motion", CMU, CMU, "--method", "reparam", "--free-ends", "--report",
                 "--json", str(js), "--feet", "LeftFoot,RightFoot", "--neighborhood",
                 "10"]) == 0
    out = capsys.readouterr().out
    assert "foot strikes" in out and "overlap A" in out and "in contact" in out
    d = json.loads(js.read_text())
    w = d["alignment"]["warp"]
    assert len(w["frames_a"]) == len(w["times_b"]) > 10
    # a clip against itself: the identity warp at no cost, and the clip's own contacts
    clip = read_bvh(CMU)
    np.testing.assert_allclose(w["times_b"], np.array(w["frames_a"]) * clip.frame_time,
                               atol=1e-9)
    assert d["energy"] == pytest.approx(0.0, abs=1e-12)
    own = detect_contacts(clip, feet="LeftFoot,RightFoot")
    assert set(d["contacts"]) == {"L", "R"}
    for side, ivs in own.intervals().items():
        np.testing.assert_allclose(d["contacts"][side], ivs, atol=1e-9)
    assert d["contact_fraction"] == pytest.approx(own.fraction)


def test_report_never_fails_on_a_rig_without_named_feet(tmp_path, capsys):
    text = Path(CMU).read_text().replace("LeftFoot", "Pes_L1").replace("RightFoot", "Pes_R1")
    odd = tmp_path / "odd.bvh"
    odd.write_text(text)
    assert main(["motion", str(odd), str(odd), "--method", "linear", "--report"]) == 0
    assert "foot-strike report unavailable" in capsys.readouterr().out


@pytest.mark.parametrize("argv, words", [
    (["motion", A, B, "--neighborhood", "31"], "neighborhood"),
    (["motion", A, B, "--samples", "2"], "n_samples"),
    (["motion", A, B, "--feet", "LeftFoot"], "--feet expects two joint names"),
    (["motion", A, B, "--free-ends", "--cyclic"], "exclude each other"),
    (["motion", A, B, "--min-overlap", "2"], "--min-overlap"),
    (["motion", A, B, "--feet", "Nope,Nada", "--method", "features"], "Nope"),
])
def test_bad_options_exit_2(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and len(err.splitlines()) == 1


_PROBE = """
import json, sys, contextlib, io
from morph_app.cli import main
err = io.StringIO()
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
    try:
        rc = main(json.loads(sys.argv[1]))
    except SystemExit as exc:
        rc = exc.code
print(json.dumps({"rc": rc, "err": err.getvalue(),
                  "heavy": [m for m in ("numba", "scipy") if m in sys.modules]}))
"""


@pytest.mark.parametrize("argv, rc", [
    (["motion", "--help"], 0),
    (["motion", A, SNIPPET], 2),
    (["motion", A, "missing.bvh"], 2),
])
def test_help_and_input_errors_import_neither_numba_nor_scipy(argv, rc):
    proc = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(argv)],
                          capture_output=True, text=True, timeout=120)
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    assert res["rc"] == rc, res
    assert res["heavy"] == [], res


def test_features_fall_back_with_one_warning_line(tmp_path, capsys):
    text = Path(CMU).read_text().replace("LeftFoot", "Pes_L1").replace("RightFoot", "Pes_R1")
    odd = tmp_path / "odd.bvh"
    odd.write_text(text)
    assert main(["motion", str(odd), CMU, "--method", "features"]) == 2
    capsys.readouterr()  # different joint names: refused, as it should be
    assert main(["motion", str(odd), str(odd), "--method", "features"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "warning" in err[0] and "reparam" in err[0]


def test_two_different_real_recordings_blend_from_the_command_line(tmp_path, capsys):
    # a walk and a run (CMU 07_01, 09_01): their knee crossings cannot all be paired, so
    # the default features method falls back with one warning instead of failing
    run = str(Path(CMU).with_name("cmu_09_01_run_30fps.bvh"))
    out, js = tmp_path / "walk_run.bvh", tmp_path / "walk_run.json"
    rc = main(["motion", CMU, run, "--lock-feet", "--out", str(out), "--json", str(js)])
    assert rc == 0
    warned = [ln for ln in capsys.readouterr().err.splitlines() if "warning" in ln]
    assert len(warned) == 1 and "aligning on the first 1 of 2" in warned[0]
    blend = read_bvh(out)
    assert blend.skeleton.difference(read_bvh(CMU).skeleton) is None
    d = json.loads(js.read_text())
    assert len(d["alignment"]["features"]["a_seconds"]) == 1
    assert set(d["contacts"]) == {"L", "R"}
