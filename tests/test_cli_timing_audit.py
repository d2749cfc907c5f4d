"""``morph-app match`` with an eased, held export and with the landmark audit."""

import json

import numpy as np
import pytest

from morph_app.animation.timing import Timing
from morph_app.cli import main


@pytest.fixture
def curves(tmp_path):
    t = np.linspace(0, 1, 80)
    a = tmp_path / "a.csv"
    b = tmp_path / "b.csv"
    np.savetxt(a, np.c_[t, np.sin(3 * np.pi * t)], delimiter=",")
    np.savetxt(b, np.c_[t, 0.8 * np.sin(2 * np.pi * t ** 1.3)], delimiter=",")
    return a, b


def test_eased_held_export_records_each_frames_t_and_time(curves, tmp_path, capsys):
    a, b = curves
    out = tmp_path / "frames"
    rc = main(["match", str(a), str(b), "--samples", "60", "--frames", str(out),
               "--format", "svg", "--n-frames", "6", "--easing", "ease-in-out",
               "--hold-start", "2", "--hold-end", "3", "--fps", "10"])
    assert rc == 0
    doc = json.loads((out / "frames.json").read_text())
    expected = Timing("ease-in-out", 2, 3).schedule(6, 10.0)
    assert doc["count"] == 2 + 6 + 3  # the index the app's export writes too
    records = doc["frames"]
    assert len(records) == 2 + 6 + 3
    ts = np.array([r["t"] for r in records])
    np.testing.assert_allclose(ts, expected.t, atol=1e-12)
    np.testing.assert_allclose([r["time_s"] for r in records], expected.time_s, atol=1e-12)
    assert ts[:3].tolist() == [0.0, 0.0, 0.0] and ts[-4:].tolist() == [1.0] * 4
    inner = ts[2:8]
    # ease-in-out: slow at both ends, fast in the middle
    steps = np.diff(inner)
    assert steps[0] < steps[len(steps) // 2] and steps[-1] < steps[len(steps) // 2]
    assert len(list(out.glob("frame_*.svg"))) == 11


@pytest.mark.parametrize("argv, words", [
    (["--easing", "bounce"], "--easing"),
    (["--easing", "custom"], "custom"),
    (["--hold-start", "-1"], "--hold-start"),
    (["--lines", "5000"], "--lines"),
])
def test_bad_timing_options_are_one_line_before_any_solve(curves, tmp_path, capsys, argv,
                                                          words):
    a, b = curves
    out = tmp_path / "f"
    rc = main(["match", str(a), str(b), "--frames", str(out), *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and words in err[0]
    assert not out.exists()


def test_audit_is_printed_and_in_the_json(curves, tmp_path, capsys):
    from morph_app.core.audit import audit_landmarks
    from morph_app.io import load_curve

    a, b = curves
    js = tmp_path / "r.json"
    rc = main(["match", str(a), str(b), "--samples", "60", "--landmark", "0.5:0.5",
               "--landmark", "0.8:0.3", "--lam", "5", "--audit", "--json", str(js)])
    assert rc == 0
    printed = capsys.readouterr().out
    doc = json.loads(js.read_text())
    rows = doc["audit"]["pairs"]
    assert len(rows) == 2
    ref = audit_landmarks(load_curve(a), load_curve(b), [(0.5, 0.5), (0.8, 0.3)], lam=5.0,
                          n_samples=60)
    np.testing.assert_allclose([r["cost"] for r in rows], [r.cost for r in ref.rows],
                               rtol=1e-9, atol=1e-12)
    assert "cost" in printed


def test_audit_without_landmarks_is_a_user_mistake(curves, capsys):
    a, b = curves
    assert main(["match", str(a), str(b), "--audit"]) == 2
    assert "--audit needs landmarks" in capsys.readouterr().err
