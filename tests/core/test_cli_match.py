"""The headless CLI: `morph-app match` and its user-mistake handling (exit 2, one line)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from morph_app.cli import main


@pytest.fixture
def curve_files(tmp_path, make_curve):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    np.savetxt(a, make_curve(n=60), delimiter=",", header="x,y", comments="")
    np.savetxt(b, make_curve(n=70), delimiter=",")
    return a, b


def test_match_json_to_stdout(curve_files, capsys):
    a, b = curve_files
    rc = main(["match", str(a), str(b), "--samples", "60", "--landmark", "0.5:0.4",
               "--lam", "5", "--json", "-"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("energy", "elastic_energy", "landmark_energy", "distance", "seconds", "method",
                "closed", "rotation", "reversed", "warp"):
        assert key in out
    assert out["energy"] == pytest.approx(out["elastic_energy"] + out["landmark_energy"])
    assert out["closed"] is False and out["method"] == "auto"
    v = np.array(out["warp"]["values"])
    assert v[0] == 0 and v[-1] == 1 and np.all(np.diff(v) >= 0)


def test_match_hard_landmark_json_file(curve_files, tmp_path, capsys):
    a, b = curve_files
    out = tmp_path / "r.json"
    assert main(["match", str(a), str(b), "--samples", "50", "--landmark", "0.3:0.6",
                 "--hard", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert np.interp(0.3, res["warp"]["t"], res["warp"]["values"]) == pytest.approx(0.6)
    assert "energy" in capsys.readouterr().out


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize(
    "content, name",
    [
        ("0,0\nnan,1\n2,2\n", "nan.csv"),
        ("0,0\n", "one.csv"),
        ("hello world\nthis is text\n", "text.csv"),
        ("0,0\n1,2,3\n2,2\n", "ragged.csv"),
    ],
)
def test_bad_curve_files_exit_2_with_one_line(tmp_path, curve_files, capsys, content, name):
    bad = _write(tmp_path, name, content)
    rc = main(["match", bad, str(curve_files[1])])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("morph-app: error:")
    assert "Traceback" not in err


def test_missing_file_and_bad_landmark_exit_2(curve_files, capsys):
    a, b = curve_files
    assert main(["match", str(a) + ".missing", str(b)]) == 2
    assert main(["match", str(a), str(b), "--landmark", "1.5:0.2"]) == 2
    assert main(["match", str(a), str(b), "--landmark", "oops"]) == 2
    assert main(["match", str(a), str(b), "--method", "nope"]) == 2
    errs = capsys.readouterr().err.strip().splitlines()
    assert len(errs) == 4 and all(e.startswith("morph-app: error:") for e in errs)
    assert "outside" in errs[1]


def test_real_process_exit_code(tmp_path, curve_files):
    bad = _write(tmp_path, "bad.csv", "0,0\n")
    proc = subprocess.run([sys.executable, "-m", "morph_app", "match", bad,
                           str(curve_files[1])], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1


def test_json_stdout_stays_valid_with_an_export(curve_files, tmp_path, capsys):
    a, b = curve_files
    rc = main(["match", str(a), str(b), "--samples", "40", "--json", "-",
               "--frames", str(tmp_path / "path.npy"), "--format", "npy", "--n-frames", "3"])
    captured = capsys.readouterr()
    assert rc == 0
    assert json.loads(captured.out)["method"] == "auto"
    assert np.load(tmp_path / "path.npy").shape == (3, 40, 2)


def test_export_options_are_checked_before_solving(curve_files, tmp_path, capsys):
    a, b = curve_files
    out = tmp_path / "r.json"
    for extra in (["--format", "xyz"], ["--fps", "-1"], ["--size", "0x0"], ["--n-frames", "1"]):
        rc = main(["match", str(a), str(b), "--json", str(out), "--frames",
                   str(tmp_path / "f"), *extra])
        assert rc == 2
    assert not out.exists()  # nothing written for a rejected export
    assert "energy" not in capsys.readouterr().out


def test_a_folder_as_output_file_is_a_user_mistake(curve_files, tmp_path, capsys):
    a, b = curve_files
    folder = tmp_path / "dir.json"
    folder.mkdir()
    assert main(["match", str(a), str(b), "--json", str(folder)]) == 2
    assert "folder" in capsys.readouterr().err
