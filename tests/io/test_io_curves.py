"""Curve files: round trips of every format, text-table dialects, every kind of bad file."""

import json
import pickle
import warnings

import numpy as np
import pytest

import morph_app as ma
from morph_app.io import load_curve, save_curve


@pytest.fixture
def open_curve(make_curve):
    return ma.Curve(make_curve(n=60))


@pytest.fixture
def closed_curve(make_curve):
    return ma.Curve(make_curve(n=50, closed=True), closed=True)


@pytest.mark.parametrize("ext", ["csv", "txt", "npy", "json", "svg"])
@pytest.mark.parametrize("kind", ["open", "closed"])
def test_round_trip_2d(tmp_path, ext, kind, open_curve, closed_curve):
    curve = open_curve if kind == "open" else closed_curve
    path = tmp_path / f"curve.{ext}"
    save_curve(path, curve)
    back = load_curve(path)
    assert back.closed == curve.closed
    assert back.points.shape == curve.points.shape
    assert np.max(np.abs(back.points - curve.points)) < 1e-6


@pytest.mark.parametrize("ext", ["csv", "txt", "npy", "json"])
def test_round_trip_3d(tmp_path, ext, make_curve):
    curve = ma.Curve(make_curve(n=40, d=3))
    save_curve(tmp_path / f"c.{ext}", curve)
    back = load_curve(tmp_path / f"c.{ext}")
    assert back.dim == 3
    assert np.max(np.abs(back.points - curve.points)) < 1e-6


def test_json_keeps_params(tmp_path, open_curve):
    # non-uniform reference parameters must survive, or saved landmarks would move
    s = np.sort(np.random.default_rng(3).uniform(0, 1, len(open_curve) - 2))
    params = np.concatenate([[0.0], s, [1.0]])
    curve = ma.Curve(open_curve.points, params=params)
    save_curve(tmp_path / "c.json", curve)
    back = load_curve(tmp_path / "c.json")
    assert np.max(np.abs(back.params - params)) < 1e-12


@pytest.mark.parametrize("text", [
    "x,y\n0,0\n1,0\n1,1\n",
    "# a comment\n0 0\n1 0\n\n1 1\n",
    "x;y\n0,0;0\n1;0,0\n1;1\n",           # semicolons with decimal commas
    "\ufeffX Y\n0\t0\n1\t0\n1\t1\n",       # BOM, tabs
])
def test_table_dialects(tmp_path, text):
    path = tmp_path / "c.csv"
    path.write_text(text, encoding="utf-8")
    c = load_curve(path)
    np.testing.assert_array_equal(c.points, [[0, 0], [1, 0], [1, 1]])
    assert not c.closed


def test_repeated_first_point_means_closed(tmp_path):
    (tmp_path / "sq.txt").write_text("0 0\n1 0\n1 1\n0 1\n0 0\n")
    c = load_curve(tmp_path / "sq.txt")
    assert c.closed and len(c) == 4


@pytest.mark.parametrize("text, words", [
    ("x,y\n0,0\n1,2,3\n4,5\n", ["line 3", "columns"]),
    ("0 0\n1 one\n", ["line 2", "'one'"]),
    ("0 0\n1 nan\n2 2\n", ["line 2", "finite"]),
    ("1\n2\n3\n", ["2 numeric columns"]),
    ("x,y\n", ["header"]),
    ("   \n\n", ["empty"]),
])
def test_bad_tables(tmp_path, text, words):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ma.InputError) as err:
        load_curve(path)
    msg = str(err.value)
    assert "bad.csv" in msg
    for w in words:
        assert w in msg


def test_binary_table_refused(tmp_path):
    (tmp_path / "b.txt").write_bytes(b"\x00\x01\x02garbage")
    with pytest.raises(ma.InputError, match="binary"):
        load_curve(tmp_path / "b.txt")


def test_unknown_extension_and_missing_file(tmp_path):
    (tmp_path / "c.xyz").write_text("0 0\n1 1\n")
    with pytest.raises(ma.InputError, match="unknown curve file type"):
        load_curve(tmp_path / "c.xyz")
    with pytest.raises(ma.InputError, match="not found"):
        load_curve(tmp_path / "nope.csv")
    (tmp_path / "dir.csv").mkdir()
    with pytest.raises(ma.InputError, match="folder"):
        load_curve(tmp_path / "dir.csv")


def test_pickled_npy_refused(tmp_path):
    obj = np.array([[0, 0], [1, 1]], dtype=object)
    np.save(tmp_path / "obj.npy", obj, allow_pickle=True)
    with pytest.raises(ma.InputError, match="pickled"):
        load_curve(tmp_path / "obj.npy")
    # a raw pickle stream (what np.load would unpickle with allow_pickle=True)
    (tmp_path / "raw.npy").write_bytes(pickle.dumps([[0, 0], [1, 1]]))
    with pytest.raises(ma.InputError, match="pickled"):
        load_curve(tmp_path / "raw.npy")


def test_truncated_and_malformed_npy(tmp_path, open_curve):
    save_curve(tmp_path / "c.npy", open_curve)
    data = (tmp_path / "c.npy").read_bytes()
    (tmp_path / "t.npy").write_bytes(data[: len(data) // 2])
    with pytest.raises(ma.InputError, match="truncated"):
        load_curve(tmp_path / "t.npy")
    np.save(tmp_path / "flat.npy", np.arange(5.0))
    with pytest.raises(ma.InputError, match=r"\(N, d\)"):
        load_curve(tmp_path / "flat.npy")
    np.save(tmp_path / "nan.npy", np.array([[0, 0], [np.nan, 1], [2, 2]]))
    with pytest.raises(ma.InputError, match="row 1"):
        load_curve(tmp_path / "nan.npy")


@pytest.mark.parametrize("doc, words", [
    ('{"points": [[0, 0], [1, 2, 3]]}', ["points[1]", "3 coordinates"]),
    ('{"points": [[0, 0], ["a", 1]]}', ["points[1]"]),
    ('{"points": [[0, 0], [1, 1]], "closed": 0}', ["closed"]),
    ('{"curve": []}', ["points"]),
    ('{"points": [[0, 0], [1, 1]', ["invalid JSON", "line 1"]),
    ('{"points": [[0, 0], [NaN, 1], [2, 2]]}', ["finite"]),
])
def test_bad_json(tmp_path, doc, words):
    (tmp_path / "c.json").write_text(doc)
    with pytest.raises(ma.InputError) as err:
        load_curve(tmp_path / "c.json")
    for w in words:
        assert w in str(err.value)


def test_million_point_csv_is_resampled_with_warning(tmp_path):
    n = 1_000_000
    t = np.linspace(0.0, 1.0, n, endpoint=False)
    pts = np.c_[3.0 * np.cos(2 * np.pi * t), 3.0 * np.sin(2 * np.pi * t)]
    path = tmp_path / "big.csv"
    np.savetxt(path, pts, fmt="%.9f", delimiter=",", header="x,y", comments="")
    with pytest.warns(UserWarning, match="resampled to 5000"):
        c = load_curve(path, max_points=5000)
    assert len(c) == 5000
    assert np.max(np.abs(np.linalg.norm(c.points, axis=1) - 3.0)) < 1e-6
    # uniform in arc length: every step the same length
    steps = np.linalg.norm(np.diff(c.points, axis=0), axis=1)
    assert np.max(np.abs(steps / steps.mean() - 1.0)) < 1e-3


def test_small_files_do_not_warn(tmp_path, open_curve):
    save_curve(tmp_path / "c.json", open_curve)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_curve(tmp_path / "c.json")


def test_save_refuses_non_curve_and_bad_extension(tmp_path, open_curve):
    with pytest.raises(ma.InputError):
        save_curve(tmp_path / "c.csv", np.zeros((3, 2)))
    with pytest.raises(ma.InputError, match="unknown"):
        save_curve(tmp_path / "c.dat", open_curve)
    assert not list(tmp_path.iterdir())


def test_saved_json_is_plain(tmp_path, closed_curve):
    save_curve(tmp_path / "c.json", closed_curve)
    doc = json.loads((tmp_path / "c.json").read_text())
    assert doc["closed"] is True and len(doc["points"]) == len(closed_curve)


def test_io_never_imports_qt():
    import subprocess
    import sys

    code = ("import sys, morph_app.io; bad = [m for m in sys.modules if m.split('.')[0] in "
            "('PySide6', 'pyqtgraph', 'superqt') or m.startswith('morph_app.gui')]; "
            "print(bad); sys.exit(1 if bad else 0)")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
