"""Issue 33: one output rule for every file a command writes; no link followed where a file
is created in a folder others can write; a failed writer leaves the old file whole."""

from __future__ import annotations

import os
import stat

import numpy as np
import pytest

from morph_app import InputError
from morph_app.io import Project, load_project, save_autosave
from morph_app.io.atomic import check_outputs, private_write_bytes
from morph_app.io.project import recovery_available, recovery_path


def _project():
    from morph_app.core.curve import Curve

    t = np.linspace(0, 1, 20)
    return Project(source=Curve(np.c_[t, t**2]), target=Curve(np.c_[t, np.sin(t)]),
                   landmarks=[(0.5, 0.5)], name="p")


def test_an_autosave_replaces_a_planted_link_not_the_file_it_points_to(tmp_path):
    victim = tmp_path / "victim" / "important.txt"
    victim.parent.mkdir()
    victim.write_text("the thesis")
    project = tmp_path / "x.morph.json"
    auto = recovery_path(project)
    auto.symlink_to(victim)  # planted by another user of the shared folder
    save_autosave(auto, _project())
    assert victim.read_text() == "the thesis"
    st = os.lstat(auto)
    assert stat.S_ISREG(st.st_mode) and stat.S_IMODE(st.st_mode) == 0o600
    assert load_project(auto).name == "p"


def test_an_autosave_is_owner_only_and_replaces_the_old_one(tmp_path):
    auto = tmp_path / ".x.morph.json.autosave"
    auto.write_text("old")
    os.chmod(auto, 0o644)
    save_autosave(auto, _project())
    assert stat.S_IMODE(os.stat(auto).st_mode) == 0o600
    assert [p.name for p in tmp_path.iterdir()] == [auto.name]  # no temporary file left


def test_a_planted_link_is_not_offered_as_recovery(tmp_path):
    victim = tmp_path / "other.morph.json"
    victim.write_text("{}")
    project = tmp_path / "x.morph.json"
    recovery_path(project).symlink_to(victim)
    assert recovery_available(project) is None


def test_private_write_failure_keeps_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "f"
    path.write_bytes(b"old")

    def full(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(InputError, match="No space left"):
        private_write_bytes(path, b"new")
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["f"]


# -- the one output rule --------------------------------------------------------------------
@pytest.fixture
def folder(tmp_path):
    (tmp_path / "a.csv").write_text("0,0\n1,1\n")
    (tmp_path / "lm.json").write_text("{}")
    (tmp_path / "old.json").write_text("keep")
    (tmp_path / "frames").mkdir()
    return tmp_path


@pytest.mark.parametrize("files, folders, words", [
    ({"--out": "old.json"}, {}, "file exists"),
    ({"--out": "lm.json"}, {}, "would replace the input"),
    ({"--out": "x.csv", "--json": "x.csv"}, {}, "name the same file"),
    ({"--json": "frames/frames.json"}, {"--frames": ("frames", ".png")}, "would write"),
    ({"--json": "frames/frame_0003.png"}, {"--frames": ("frames", ".png")}, "would write"),
    ({"--json": "frames"}, {"--frames": ("frames", ".png")}, "folder"),
    ({"--out": "x" * 300 + ".csv"}, {}, "longer than"),
    ({"--out": "nowhere/x.csv"}, {}, "does not exist"),
])
def test_check_outputs_refuses(folder, files, folders, words, monkeypatch):
    monkeypatch.chdir(folder)
    for overwrite in (False, True):
        if words == "file exists" and overwrite:
            continue
        with pytest.raises(InputError, match=words):
            check_outputs(files, overwrite=overwrite, inputs=["a.csv", "lm.json"],
                          folders=folders)
    assert (folder / "old.json").read_text() == "keep"


def test_check_outputs_accepts_distinct_new_files(folder, monkeypatch):
    monkeypatch.chdir(folder)
    check_outputs({"--out": "new.csv", "--json": "-", "--cache": None}, overwrite=False,
                  inputs=["a.csv"], folders={"--frames": ("frames", ".png")})
