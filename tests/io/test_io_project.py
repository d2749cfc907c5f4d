"""Project files: round trip, atomic saves, versions and migration, recovery files."""

import json
import os

import numpy as np
import pytest

import morph_app as ma
from morph_app.io import FORMAT_VERSION, Project, load_project, recovery_path, save_project
from morph_app.io import atomic as atomic_mod
from morph_app.io.project import recovery_available

SETTINGS = {"method": "dp+gradient", "lam": 0.5, "landmark_mode": "soft", "n_samples": 150,
            "neighborhood": 7, "rotation": None, "allow_reversal": True, "max_iter": 80,
            "tol": 1e-6}


@pytest.fixture
def project(make_curve):
    src = ma.Curve(make_curve(n=40, closed=True), closed=True)
    params = np.concatenate([[0.0], np.sort(np.random.default_rng(1).uniform(0, 1, 28)),
                             [1.0]])
    tgt = ma.Curve(make_curve(n=30), params=params)
    return Project(source=src, target=tgt, landmarks=[(0.1, 0.2), (0.5, 0.65)],
                   settings=dict(SETTINGS), name="heart to star",
                   description="a test project")


def assert_same(a: Project, b: Project):
    for key in ("source", "target"):
        ca, cb = getattr(a, key), getattr(b, key)
        assert ca.closed == cb.closed
        assert np.max(np.abs(ca.points - cb.points)) < 1e-12
        assert np.max(np.abs(ca.params - cb.params)) < 1e-12
    assert a.landmarks == b.landmarks
    assert a.settings == b.settings
    assert a.name == b.name and a.description == b.description


def test_round_trip(tmp_path, project):
    path = tmp_path / "p.morph.json"
    save_project(path, project)
    assert_same(load_project(path), project)
    doc = json.loads(path.read_text())
    assert doc["version"] == FORMAT_VERSION


def test_empty_project_round_trip(tmp_path):
    save_project(tmp_path / "e.morph.json", Project())
    back = load_project(tmp_path / "e.morph.json")
    assert back.source is None and back.target is None and back.landmarks == []


@pytest.mark.parametrize("where", ["fsync", "replace", "write"])
def test_interrupted_save_keeps_old_file(tmp_path, project, monkeypatch, where):
    path = tmp_path / "p.morph.json"
    save_project(path, project)
    before = path.read_bytes()
    changed = Project(source=project.source, name="changed")

    def boom(*args, **kwargs):
        raise OSError("disk full (simulated)")

    if where == "fsync":
        monkeypatch.setattr(atomic_mod.os, "fsync", boom)
    elif where == "replace":
        monkeypatch.setattr(atomic_mod.os, "replace", boom)
    else:
        # fail halfway through writing the temporary file
        real_open = open

        class HalfWriter:
            def __init__(self, fh):
                self.fh = fh

            def write(self, data):
                self.fh.write(data[: len(data) // 2])
                raise OSError("disk full (simulated)")

            def __enter__(self):
                return self

            def __exit__(self, *exc):
                self.fh.close()

        monkeypatch.setattr("builtins.open", lambda p, mode="r", *a, **k: HalfWriter(
            real_open(p, mode, *a, **k)) if "w" in mode else real_open(p, mode, *a, **k))
    # a failed write is the user's environment, not a bug: one InputError naming the file
    with pytest.raises(ma.InputError, match="simulated"):
        save_project(path, changed)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.morph.json"]  # no temp left
    assert load_project(path).name == "heart to star"


def test_newer_version_refused(tmp_path, project):
    path = tmp_path / "p.morph.json"
    save_project(path, project)
    doc = json.loads(path.read_text())
    doc["version"] = FORMAT_VERSION + 1
    path.write_text(json.dumps(doc))
    with pytest.raises(ma.InputError, match=rf"newer morph_app \(format {FORMAT_VERSION + 1}, "
                                            rf"this one reads up to {FORMAT_VERSION}\)"):
        load_project(path)


def test_version_0_migrated(tmp_path, project):
    v0 = {
        "name": "old",
        "curve_a": {"points": project.source.points.tolist(), "closed": True},
        "curve_b": {"points": project.target.points.tolist(),
                    "params": project.target.params.tolist()},
        "landmarks": [{"source": 0.1, "target": 0.2}, {"source": 0.5, "target": 0.65}],
        "solver": {"method": "dp", "lam": 2},
    }
    path = tmp_path / "old.morph.json"
    path.write_text(json.dumps(v0))
    p = load_project(path)
    assert p.name == "old" and p.landmarks == [(0.1, 0.2), (0.5, 0.65)]
    assert p.settings == {"method": "dp", "lam": 2.0}
    assert p.source.closed and not p.target.closed
    assert np.max(np.abs(p.target.params - project.target.params)) < 1e-12
    # saving writes the current format
    save_project(path, p)
    assert json.loads(path.read_text())["version"] == FORMAT_VERSION


@pytest.mark.parametrize("text, words", [
    ('{"version": 1, "source": {"points": [[0, 0]', ["invalid JSON"]),
    ("[1, 2]", ["JSON object"]),
    ('{"version": "one"}', ["version"]),
    ('{"version": 1, "landmarks": [[0.1]]}', ["landmark 0"]),
    ('{"version": 1, "landmarks": [[0.1, 1.5]]}', ["[0, 1]"]),
    ('{"version": 1, "settings": {"lam": "big"}}', ["lam"]),
    ('{"version": 1, "settings": {"n_samples": [1]}}', ["n_samples"]),
    ('{"version": 1, "source": {"points": [[0, 0], [0, 0]]}}', ["source curve"]),
    ('{"version": 1, "format": "something else"}', ["not a morph_app project"]),
    ('{"landmarks": [[0.1, 0.2]]}', ["format-0 landmark 0"]),
])
def test_corrupt_projects(tmp_path, text, words):
    path = tmp_path / "bad.morph.json"
    path.write_text(text)
    with pytest.raises(ma.InputError) as err:
        load_project(path)
    assert "bad.morph.json" in str(err.value)
    for w in words:
        assert w in str(err.value)


def test_missing_project(tmp_path):
    with pytest.raises(ma.InputError, match="not found"):
        load_project(tmp_path / "none.morph.json")


def test_save_validates_before_writing(tmp_path):
    with pytest.raises(ma.InputError, match="landmark"):
        save_project(tmp_path / "p.morph.json", Project(landmarks=[(0.1, 2.0)]))
    with pytest.raises(ma.InputError, match="finite"):
        save_project(tmp_path / "p.morph.json", Project(settings={"lam": float("nan")}))
    assert not list(tmp_path.iterdir())


def test_recovery_paths(tmp_path, monkeypatch, project):
    proj = tmp_path / "work" / "shape.morph.json"
    assert recovery_path(proj) == tmp_path / "work" / ".shape.morph.json.autosave"
    monkeypatch.setenv("MORPH_APP_RECOVERY_DIR", str(tmp_path / "state"))
    untitled = recovery_path(None)
    assert untitled.parent == tmp_path / "state" and untitled.parent.is_dir()
    # an autosave is offered only when it is newer than the project
    proj.parent.mkdir()
    save_project(proj, project)
    assert recovery_available(proj) is None
    save_project(recovery_path(proj), Project(name="unsaved work"))
    st = proj.stat()
    os.utime(proj, (st.st_atime, st.st_mtime - 10))
    assert recovery_available(proj) == recovery_path(proj)
    assert load_project(recovery_available(proj)).name == "unsaved work"
    assert recovery_available(None) is None


def test_current_layout_without_version_loads_its_curves(tmp_path):
    import json

    from morph_app.io import load_project

    doc = {"source": {"points": [[0, 0], [1, 0], [1, 1]], "closed": False},
           "target": {"points": [[0, 0], [0, 1], [1, 1]], "closed": False},
           "landmarks": [[0.5, 0.5]]}
    p = tmp_path / "nov.morph.json"
    p.write_text(json.dumps(doc))
    project = load_project(p)
    assert project.source is not None and len(project.source) == 3
    assert project.landmarks == [(0.5, 0.5)]


def test_nan_curve_parameters_are_refused():
    import morph_app as ma

    with pytest.raises(ma.InputError, match="parameters"):
        ma.Curve([[0, 0], [1, 0], [2, 0]], params=[0, float("nan"), 1])
