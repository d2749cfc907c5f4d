"""Issue 33: one output rule for every file a command writes; no link followed where a file
is created in a folder others can write; a failed writer leaves the old file whole."""

from __future__ import annotations

import os
import stat

import numpy as np
import pytest

from morph_app import InputError
from morph_app.io import Project, load_project, save_autosave
from morph_app.io.atomic import private_write_bytes
from morph_app.io.outputs import check_outputs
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


# -- a failed writer is a failure, and the earlier file or folder stays whole ---------------
def _images(k=4, value=0):
    return [np.full((12, 16, 3), value + 20 * j, np.uint8) for j in range(k)]


def test_mp4_a_failing_ffmpeg_is_an_error_and_the_old_file_stays(tmp_path, monkeypatch):
    import sys

    from morph_app.io import encoders, write_mp4

    out = tmp_path / "m.mp4"
    write_mp4(out, _images(), fps=10)
    before = out.read_bytes()
    assert len(before) > 0
    # ffmpeg on a full disk: reads its input, then exits with an error
    monkeypatch.setattr(encoders, "_ffmpeg_command", lambda o, s, f: [
        sys.executable, "-c", "import sys; sys.stdin.buffer.read(); "
        "sys.stderr.write('av_interleaved_write_frame(): No space left on device'); "
        "sys.exit(228)"])
    with pytest.raises(InputError, match="No space left on device"):
        write_mp4(out, _images(value=5), fps=10, overwrite=True)
    assert out.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["m.mp4"]


def test_mp4_an_ffmpeg_that_writes_nothing_is_an_error(tmp_path, monkeypatch):
    import sys

    from morph_app.io import encoders, write_mp4

    monkeypatch.setattr(encoders, "_ffmpeg_command", lambda o, s, f: [
        sys.executable, "-c", "import sys; sys.stdin.buffer.read()"])
    with pytest.raises(InputError, match="wrote nothing"):
        write_mp4(tmp_path / "m.mp4", _images(), fps=10)
    assert list(tmp_path.iterdir()) == []


def test_mp4_to_a_fifo_fails_loudly(tmp_path):
    import threading

    from morph_app.io import write_mp4

    fifo = tmp_path / "pipe.mp4"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(open(fifo, "rb").read()))
    reader.start()
    with pytest.raises(InputError, match="ffmpeg failed"):
        write_mp4(fifo, _images(), fps=10)
    reader.join(10)


@pytest.mark.parametrize("fmt", ["png", "svg"])
def test_a_folder_export_that_fails_midway_keeps_the_old_frames(tmp_path, monkeypatch, fmt):
    from morph_app.io import write_png_sequence, write_svg_frames

    folder = tmp_path / "frames"

    def export(value, k):
        if fmt == "png":
            return write_png_sequence(folder, _images(k, value), overwrite=True)
        t = np.linspace(0, 1, 10)
        frames = [np.c_[t, t * (value + j)] for j in range(k)]
        return write_svg_frames(folder, frames, params=t, closed=False, overwrite=True)

    export(0, 6)
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    calls = []
    if fmt == "png":
        from PIL import Image

        real = Image.Image.save

        def save(self, fp, *a, **k):
            calls.append(fp)
            if len(calls) == 3:
                raise OSError(28, "No space left on device")
            return real(self, fp, *a, **k)

        monkeypatch.setattr(Image.Image, "save", save)
    else:
        from morph_app.io import svg_frames

        real = svg_frames.atomic_write_text

        def save(path, text):
            calls.append(path)
            if len(calls) == 3:
                raise InputError(f"{path}: cannot write (No space left on device)")
            return real(path, text)

        monkeypatch.setattr(svg_frames, "atomic_write_text", save)
    with pytest.raises(InputError, match="No space left"):
        export(7, 3)
    after = {p.name: p.read_bytes() for p in folder.iterdir()}
    assert after == before  # every old frame whole, no staging folder left


def test_a_shorter_export_replaces_the_frames_and_drops_the_stale_ones(tmp_path):
    import json

    from morph_app.io import write_png_sequence

    folder = tmp_path / "frames"
    write_png_sequence(folder, _images(6))
    (folder / "notes.txt").write_text("mine")
    files = write_png_sequence(folder, _images(3, 7), overwrite=True)
    assert sorted(p.name for p in folder.iterdir()) == [
        "frame_0000.png", "frame_0001.png", "frame_0002.png", "frames.json", "notes.txt"]
    assert json.loads((folder / "frames.json").read_text())["count"] == 3
    assert files[-1] == folder / "frames.json"


def test_a_folder_export_never_replaces_an_input_in_it(tmp_path):
    from morph_app.io import write_png_sequence

    clip = tmp_path / "frame_0000.png"
    clip.write_bytes(b"an input")
    with pytest.raises(InputError, match="would replace the input"):
        write_png_sequence(tmp_path, _images(2), overwrite=True, inputs=[clip])
    assert clip.read_bytes() == b"an input"


def test_an_svg_whose_first_subpath_is_a_point_uses_the_next(tmp_path):
    import warnings

    from morph_app.io import load_curve

    path = tmp_path / "s.svg"
    path.write_text('<svg xmlns="http://www.w3.org/2000/svg">'
                    '<path d="M 10 10 Z M 0 0 L 5 5 L 9 2"/></svg>')
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "2 subpaths; using the first that draws a line"
        curve = load_curve(path)
    np.testing.assert_array_equal(curve.points, [[0, 0], [5, -5], [9, -2]])


def test_temporary_files_sit_in_a_private_folder_and_leave_nothing(tmp_path):
    from morph_app.io.atomic import atomic_target

    out = tmp_path / "o.gif"
    with atomic_target(out) as tmp:
        folder = tmp.parent
        assert folder.parent == tmp_path and stat.S_IMODE(os.stat(folder).st_mode) == 0o700
        assert tmp.name == "o.gif"  # the suffix that picks a tool's format is kept
        tmp.write_bytes(b"GIF89a")
    assert [p.name for p in tmp_path.iterdir()] == ["o.gif"]
    with pytest.raises(RuntimeError), atomic_target(out) as tmp:
        tmp.write_bytes(b"half")
        raise RuntimeError("the encoder failed")
    assert [p.name for p in tmp_path.iterdir()] == ["o.gif"]
    assert out.read_bytes() == b"GIF89a"


def test_a_project_listing_bad_unmatched_pairs_is_an_input_error_naming_it(tmp_path):
    import json

    from morph_app.io import save_project

    path = tmp_path / "p.morph.json"
    save_project(path, _project())
    doc = json.loads(path.read_text())
    doc["settings"]["predicted_landmarks"] = "²"
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match="p.morph.json.*predicted_landmarks"):
        load_project(path)
