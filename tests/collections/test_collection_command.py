"""``morph-app distances`` and ``morph-app nearest``: files in, matrix or table out."""

import argparse
import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from morph_app import Curve, InputError
from morph_app.cli import collections as command
from morph_app.collections import distance_matrix, nearest
from morph_app.core.match import match

N = 30


def _main(argv):
    from morph_app.cli import main

    return main(argv)


@pytest.fixture
def folder(tmp_path, make_curve):
    d = tmp_path / "shapes"
    d.mkdir()
    curves = [make_curve(n=40, modes=3, closed=True) for _ in range(4)]
    for k, c in enumerate(curves):
        np.savetxt(d / f"s{k}.csv", c, delimiter=",")
    (d / "notes.md").write_text("not a curve")  # other files are skipped
    return d, curves


def test_parser_building_imports_no_numba_or_scipy():
    code = ("import sys, argparse; from morph_app.cli import collections as command; "
            "p = argparse.ArgumentParser(); s = p.add_subparsers(); "
            "command.add_distances_parser(s); command.add_nearest_parser(s); "
            "command.add_mean_parser(s); "
            "bad = [m for m in ('numba', 'scipy') if m in sys.modules]; "
            "print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == ""


def test_distances_csv(folder, tmp_path, capsys):
    d, curves = folder
    out = tmp_path / "D.csv"
    assert _main(["distances", str(d), "--closed", "--samples", str(N), "--jobs", "1",
                  "--out", str(out)]) == 0
    rows = list(csv.reader(out.open()))
    names = [f"s{k}.csv" for k in range(4)]
    assert rows[0] == ["name", *names] and [r[0] for r in rows[1:]] == names
    D = np.array([[float(x) for x in r[1:]] for r in rows[1:]])
    want = distance_matrix(curves, closed=True, n_samples=N, jobs=1)
    np.testing.assert_allclose(D, want, rtol=1e-12, atol=1e-15)
    assert "4 curves, 6 pairs" in capsys.readouterr().out


def test_distances_and_nearest_in_arc_length(folder, tmp_path, capsys):
    d, curves = folder
    out = tmp_path / "D.npy"
    assert _main(["distances", str(d), "--closed", "--samples", str(N), "--jobs", "1",
                  "--sampling", "arc-length", "--out", str(out)]) == 0
    want = distance_matrix(curves, closed=True, n_samples=N, jobs=1, sampling="arc-length")
    np.testing.assert_array_equal(np.load(out), want)
    assert not np.allclose(want, distance_matrix(curves, closed=True, n_samples=N, jobs=1))
    capsys.readouterr()
    assert _main(["nearest", str(d / "s1.csv"), str(d), "--closed", "--samples", str(N),
                  "--jobs", "1", "--sampling", "arc-length", "--json", "-"]) == 0
    hits = json.loads(capsys.readouterr().out)["hits"]
    assert hits[0]["name"] == "s1.csv" and hits[0]["distance"] < 1e-6
    lib = nearest(curves[1], curves, k=5, closed=True, n_samples=N, jobs=1,
                  sampling="arc-length")
    assert [(h["name"], h["distance"]) for h in hits] == [(f"s{h.index}.csv", h.distance)
                                                          for h in lib]


def test_distances_npy_cache_and_overwrite(folder, tmp_path, capsys):
    d, curves = folder
    out = tmp_path / "D.npy"
    cache = tmp_path / "pairs.cache"
    args = ["distances", *(str(d / f"s{k}.csv") for k in range(3)), "--closed", "--samples",
            str(N), "--jobs", "1", "--cache", str(cache), "--out", str(out)]
    assert _main(args) == 0
    D = np.load(out)
    assert cache.exists()
    np.testing.assert_allclose(D, distance_matrix(curves[:3], closed=True, n_samples=N,
                                                  jobs=1), rtol=1e-12, atol=1e-15)
    assert _main(args) == 2  # the output exists
    assert "--overwrite" in capsys.readouterr().err
    assert _main(args + ["--overwrite"]) == 0
    np.testing.assert_array_equal(np.load(out), D)


def test_distances_landmarks_file(folder, tmp_path):
    d, curves = folder
    lm = tmp_path / "lm.json"
    lm.write_text(json.dumps({"s0.csv": {"a": 0.1}, "s1.csv": {"a": 0.3}}))
    out = tmp_path / "D.npy"
    assert _main(["distances", str(d / "s0.csv"), str(d / "s1.csv"), "--closed", "--samples",
                  str(N), "--jobs", "1", "--landmarks", str(lm), "--lam", "5",
                  "--out", str(out)]) == 0
    ref = match(Curve(curves[0], closed=True), Curve(curves[1], closed=True),
                landmarks=[(0.1, 0.3)], lam=5.0, n_samples=N).distance
    assert np.load(out)[0, 1] == pytest.approx(ref, rel=1e-12)


@pytest.mark.parametrize("extra, words", [
    (["--out", "D.txt"], ".csv or .npy"),
    (["--out", "D.csv", "--samples", "2"], "--samples must be between"),
    (["--out", "D.csv", "--jobs", "0"], "--jobs must be between"),
    (["--out", "D.csv", "--jobs", "2", "--scheduler", "tcp://x:1"], "not both"),
    (["--out", "D.csv", "--method", "magic"], "unknown method"),
])
def test_distances_mistakes_exit_2(folder, tmp_path, capsys, extra, words, monkeypatch):
    d, _ = folder
    monkeypatch.chdir(tmp_path)
    assert _main(["distances", str(d), "--closed", *extra]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1
    assert not (tmp_path / "D.csv").exists()


def test_distances_refuses_missing_and_mixed_inputs(folder, tmp_path, capsys):
    d, _ = folder
    assert _main(["distances", str(tmp_path / "nope"), "--out", str(tmp_path / "D.csv")]) == 2
    assert "no such file" in capsys.readouterr().err
    np.savetxt(d / "open3d.csv", np.random.default_rng(0).normal(size=(10, 3)), delimiter=",")
    assert _main(["distances", str(d), "--closed", "--jobs", "1",
                  "--out", str(tmp_path / "D.csv")]) == 2
    assert "mixes dimensions" in capsys.readouterr().err


def test_nearest_table_and_json(folder, tmp_path, capsys):
    d, curves = folder
    assert _main(["nearest", str(d / "s2.csv"), str(d), "-k", "2", "--closed", "--samples",
                  str(N), "--jobs", "1"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].split() == ["rank", "distance", "name"]
    assert lines[1].split()[2] == "s2.csv" and float(lines[1].split()[1]) < 1e-6
    assert _main(["nearest", str(d / "s0.csv"), str(d), "--closed", "--samples", str(N),
                  "--jobs", "1", "--json", "-"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["query"] == "s0.csv" and len(doc["hits"]) == 4
    dists = [h["distance"] for h in doc["hits"]]
    ref = [match(Curve(curves[0], closed=True), Curve(c, closed=True), n_samples=N).distance
           for c in curves]
    np.testing.assert_allclose(dists, sorted(ref), rtol=1e-12, atol=1e-15)


def test_functions_with_a_parser_built_here(folder, tmp_path):
    d, curves = folder
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command")
    command.add_distances_parser(sub)
    args = parser.parse_args(["distances", str(d), "--closed", "--samples", str(N),
                              "--jobs", "1", "--out", str(tmp_path / "D.npy")])
    assert command.run_distances(args) == 0
    np.testing.assert_allclose(np.load(tmp_path / "D.npy"),
                               distance_matrix(curves, closed=True, n_samples=N, jobs=1),
                               rtol=1e-12, atol=1e-15)
    args = parser.parse_args(["distances", str(d), "--out", str(tmp_path / "D.npy")])
    with pytest.raises(InputError, match="exists"):
        command.run_distances(args)


# -- morph-app mean ------------------------------------------------------------------------
def test_mean_writes_the_library_mean_and_a_summary(folder, tmp_path, capsys):
    from morph_app.collections import elastic_mean
    from morph_app.io import load_curve

    d, curves = folder
    out, js = tmp_path / "mean.json", tmp_path / "mean_summary.json"
    assert _main(["mean", str(d), "--closed", "--samples", str(N), "--jobs", "1",
                  "--tol", "1e-3", "--out", str(out), "--json", str(js)]) == 0
    want = elastic_mean(curves, closed=True, n_samples=N, jobs=1, tol=1e-3)
    got = load_curve(out)
    np.testing.assert_allclose(got.points, want.mean.points, rtol=1e-12, atol=1e-15)
    assert got.closed
    summary = json.loads(js.read_text())
    assert summary["curves"] == [f"s{k}.csv" for k in range(4)]
    np.testing.assert_allclose(summary["distances"], want.distances, rtol=1e-12)
    assert summary["converged"] == want.converged
    assert summary["history"] == pytest.approx(want.history)
    assert "the mean of 4 curves" in capsys.readouterr().out


def test_mean_carries_the_common_landmarks(folder, tmp_path):
    d, _curves = folder
    lm = tmp_path / "lm.json"
    lm.write_text(json.dumps({f"s{k}.csv": {"tip": 0.25 + 0.01 * k} for k in range(4)}))
    js = tmp_path / "m.json"
    assert _main(["mean", str(d), "--closed", "--samples", str(N), "--jobs", "1",
                  "--tol", "1e-3", "--landmarks", str(lm), "--out", str(tmp_path / "m.csv"),
                  "--json", str(js)]) == 0
    marks = json.loads(js.read_text())["landmarks"]
    assert set(marks) == {"tip"} and 0.0 <= marks["tip"] < 1.0


@pytest.mark.parametrize("extra, words", [
    (["--out", "m.png"], "--out must end in"),
    (["--out", "m.csv", "--cache", "c.sqlite"], "unrecognized arguments: --cache"),
    (["--out", "m.csv", "--max-steps", "0"], "max_steps"),
])
def test_mean_mistakes_exit_2_with_one_line(folder, tmp_path, extra, words):
    d, _curves = folder
    extra = [str(tmp_path / e) if e.startswith(("m.", "c.")) else e for e in extra]
    proc = subprocess.run([sys.executable, "-m", "morph_app", "mean", str(d), "--closed",
                           *extra], capture_output=True, text=True)
    assert proc.returncode == 2
    assert words in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "m.csv").exists()


def test_nearest_from_a_saved_matrix(folder, tmp_path, capsys, monkeypatch):
    """``nearest --distances D.csv``: the ranking of the saved matrix, nothing solved."""
    from morph_app.collections import distances as distances_module
    from morph_app.collections import read_distance_matrix

    d, curves = folder
    out = tmp_path / "D.csv"
    assert _main(["distances", str(d), "--closed", "--samples", str(N), "--jobs", "1",
                  "--out", str(out)]) == 0
    D = read_distance_matrix(out)
    want = distance_matrix(curves, closed=True, n_samples=N, jobs=1)
    np.testing.assert_array_equal(D, want)  # the CSV keeps every digit
    capsys.readouterr()
    monkeypatch.setattr(distances_module, "solve_pairs", None)  # nothing may be solved
    assert _main(["nearest", str(d / "s1.csv"), "--distances", str(out), "--json", "-"]) == 0
    doc = json.loads(capsys.readouterr().out)
    order = [j for j in np.argsort(want[1], kind="stable") if j != 1]
    assert doc["query"] == "s1.csv"
    assert [h["name"] for h in doc["hits"]] == [f"s{j}.csv" for j in order]
    assert [h["distance"] for h in doc["hits"]] == [want[1, j] for j in order]
    # members named (by file or folder), the query by its name
    assert _main(["nearest", "s1.csv", str(d / "s3.csv"), str(d / "s0.csv"), "-k", "1",
                  "--distances", str(out), "--json", "-"]) == 0
    hits = json.loads(capsys.readouterr().out)["hits"]
    best = min((want[1, 3], "s3.csv"), (want[1, 0], "s0.csv"))
    assert [(h["name"], h["distance"]) for h in hits] == [(best[1], best[0])]


@pytest.mark.parametrize("extra, words", [
    (["--distances", "{t}/nope.csv"], "no such file"),
    (["--distances", "{t}/D.csv", "--cache", "{t}/d.cache"], "--cache would not be used"),
    (["--distances", "{t}/D.csv", "--sampling", "arc-length"], "--sampling would not be used"),
    (["--distances", "{t}/bad.csv"], "row 3 is not the row of"),
    (["--distances", "{t}/notes.txt"], ".csv or .npy"),
    ([], "needs the collection"),
])
def test_nearest_from_a_saved_matrix_mistakes(tmp_path, capsys, extra, words):
    (tmp_path / "D.csv").write_text("name,a,b\na,0,1\nb,1,0\n")
    (tmp_path / "bad.csv").write_text("name,a,b\na,0,1\nc,1,0\n")
    (tmp_path / "notes.txt").write_text("notes")
    argv = ["nearest", "a", *(x.format(t=tmp_path) for x in extra)]
    assert _main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1
