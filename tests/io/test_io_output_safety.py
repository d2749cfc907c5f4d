"""Outputs never destroy work: inputs are never replaced, devices and FIFOs are written in
place (never replaced by a rename), write errors are one InputError, saves stay atomic."""

from __future__ import annotations

import os
import stat
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import morph_app as ma
from morph_app.cli import main
from morph_app.io.atomic import atomic_write_text, check_not_input, check_output_file

IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def _device(tmp_path: Path, name: str, minor: int) -> Path:
    """A private character device (1, minor): 3 is null, 7 is full; skip where impossible."""
    if not IS_ROOT:
        pytest.skip("mknod of a character device needs root")
    path = tmp_path / name
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, minor))
        with open(path, "wb"):
            pass
    except OSError as exc:  # e.g. a folder on a nodev mount
        pytest.skip(f"cannot make or open a device node here: {exc}")
    return path


@pytest.fixture
def curves(tmp_path):
    t = np.linspace(0, 1, 30)
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    np.savetxt(a, np.c_[t, np.sin(2 * np.pi * t)], delimiter=",")
    np.savetxt(b, np.c_[t, np.sin(2 * np.pi * t**2)], delimiter=",")
    return a, b


# -- the same file as input and output -------------------------------------------------------
def test_an_input_is_never_an_output(tmp_path):
    a = tmp_path / "a.csv"
    a.write_text("0,0\n1,1\n")
    hard = tmp_path / "hard.json"
    os.link(a, hard)
    link = tmp_path / "link.json"
    link.symlink_to(a)
    (tmp_path / "sub").mkdir()
    for out in (a, hard, link, tmp_path / "sub" / ".." / "a.csv"):
        with pytest.raises(ma.InputError, match="would replace the input"):
            check_output_file(out, overwrite=True, inputs=[a])
    check_not_input(tmp_path / "other.json", [a])  # a different file is fine
    assert a.read_text() == "0,0\n1,1\n"


def test_relative_and_absolute_names_of_one_input(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("a.csv").write_text("0,0\n1,1\n")
    with pytest.raises(ma.InputError, match="would replace the input"):
        check_output_file(tmp_path / "a.csv", overwrite=True, inputs=["a.csv"])


def test_overwrite_rule(tmp_path):
    f = tmp_path / "r.json"
    f.write_text("old")
    with pytest.raises(ma.InputError, match="file exists"):
        check_output_file(f, overwrite=False)
    assert check_output_file(f, overwrite=True) == f


def test_cli_json_overwrite_replaces_only_with_permission(curves, tmp_path, capsys):
    a, b = curves
    out = tmp_path / "r.json"
    out.write_text("keep")
    assert main(["match", str(a), str(b), "--samples", "20", "--json", str(out)]) == 2
    assert out.read_text() == "keep"
    assert main(["match", str(a), str(b), "--samples", "20", "--json", str(out),
                 "--overwrite"]) == 0
    assert '"energy"' in out.read_text()
    capsys.readouterr()


# -- symbolic links and atomic saves -----------------------------------------------------------
def test_a_symlink_is_followed_and_stays_a_link(tmp_path):
    target = tmp_path / "real.json"
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    atomic_write_text(link, "new")
    assert link.is_symlink() and target.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]


def test_a_failed_write_is_one_input_error_and_keeps_the_old_file(tmp_path, monkeypatch):
    from morph_app.io import atomic

    f = tmp_path / "p.json"
    f.write_text("old")

    def full(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "fsync", full)
    with pytest.raises(ma.InputError, match="No space left on device"):
        atomic_write_text(f, "new")
    assert f.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["p.json"]  # no temporary file left


# -- devices, FIFOs, sockets -----------------------------------------------------------------
def test_dev_null_is_written_in_place():
    before = os.stat("/dev/null")
    atomic_write_text("/dev/null", "nothing")
    after = os.stat("/dev/null")
    assert stat.S_ISCHR(after.st_mode) and after.st_ino == before.st_ino


def test_dev_full_is_a_one_line_error_exit_2(curves, capsys):
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full")
    a, b = curves
    rc = main(["match", str(a), str(b), "--samples", "20", "--json", "/dev/full"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "No space left on device" in err
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


def test_private_null_device_stays_a_device(curves, tmp_path, capsys):
    a, b = curves
    null = _device(tmp_path, "null", 3)
    ino = null.stat().st_ino
    # a device holds nothing to lose: no --overwrite needed, and it is never renamed over
    assert main(["match", str(a), str(b), "--samples", "20", "--json", str(null)]) == 0
    assert stat.S_ISCHR(null.stat().st_mode) and null.stat().st_ino == ino
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".null")]
    capsys.readouterr()


def test_private_full_device_exit_2(curves, tmp_path, capsys):
    a, b = curves
    full = _device(tmp_path, "full", 7)
    rc = main(["match", str(a), str(b), "--samples", "20", "--json", str(full)])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "No space left on device" in err
    assert stat.S_ISCHR(full.stat().st_mode)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this platform")
def test_a_fifo_is_written_in_place(curves, tmp_path, capsys):
    a, b = curves
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()), daemon=True)
    reader.start()
    assert main(["match", str(a), str(b), "--samples", "20", "--json", str(fifo)]) == 0
    reader.join(timeout=30)
    assert b'"energy"' in got[0]
    assert stat.S_ISFIFO(fifo.stat().st_mode)
    capsys.readouterr()


@pytest.mark.skipif(sys.platform == "win32", reason="Unix sockets")
def test_a_socket_is_refused(tmp_path):
    import socket

    path = tmp_path / "sock"
    with socket.socket(socket.AF_UNIX) as s:
        s.bind(str(path))
        with pytest.raises(ma.InputError, match="socket"):
            check_output_file(path, overwrite=True)
        with pytest.raises(ma.InputError, match="socket"):
            atomic_write_text(path, "x")
        assert stat.S_ISSOCK(path.stat().st_mode)


# -- frame folders ---------------------------------------------------------------------------
def _read_only_parent(tmp_path: Path) -> Path:
    if not IS_ROOT:
        folder = tmp_path / "ro"
        folder.mkdir()
        folder.chmod(0o555)
        return folder
    if not Path("/sys").is_dir() or os.access("/sys/morph_app_probe", os.F_OK):
        pytest.skip("no read-only folder for root here")
    try:
        os.mkdir("/sys/morph_app_probe")
    except OSError:
        return Path("/sys")  # sysfs refuses new folders, even to root
    os.rmdir("/sys/morph_app_probe")
    pytest.skip("no read-only folder for root here")


@pytest.mark.parametrize("fmt", ["svg", "png"])
def test_frame_folder_on_a_read_only_parent_exits_2(curves, tmp_path, capsys, fmt):
    a, b = curves
    parent = _read_only_parent(tmp_path)
    out = parent / "morph_frames"
    rc = main(["match", str(a), str(b), "--samples", "20", "--frames", str(out),
               "--format", fmt, "--n-frames", "3", "--size", "32x32"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and err.startswith("morph-app: error:"), err
    assert not out.exists()


def test_write_errors_inside_a_png_sequence_are_input_errors(tmp_path, monkeypatch):
    from PIL import Image

    from morph_app.io import write_png_sequence

    def full(self, *args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Image.Image, "save", full)
    img = np.zeros((16, 16, 4), np.uint8)
    with pytest.raises(ma.InputError, match="No space left"):
        write_png_sequence(tmp_path / "f", [img, img])


def test_stdout_on_a_full_device_is_one_line_exit_2(curves):
    import subprocess

    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full")
    a, b = curves
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "morph_app", "match", str(a), str(b),
                               "--samples", "20", "--json", "-"], stdout=full,
                              stderr=subprocess.PIPE, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "No space left on device" in proc.stderr
