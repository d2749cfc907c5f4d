"""Bad inputs and options on the command line: exit 2, one line on stderr, nothing written.

Table-driven and in-process (``morph_app.cli.main(argv)`` with capsys): every case runs
against a fresh folder of valid and broken input files, and the folder must be exactly as
it was afterwards (no file created, changed or removed). Each case fails before any solve,
so the table stays fast.
"""

from __future__ import annotations

import json
import os
import socket
import stat
from pathlib import Path

import numpy as np
import pytest

from morph_app.cli import main

T = np.linspace(0.0, 1.0, 40)
A_PTS = np.c_[T, np.sin(2 * np.pi * T)]
B_PTS = np.c_[T, np.sin(2 * np.pi * T**2)]


def _csv(pts) -> bytes:
    return ("x,y\n" + "\n".join(f"{float(x)!r},{float(y)!r}" for x, y in pts) + "\n").encode()


def _svg(body: str) -> bytes:
    return f'<svg xmlns="http://www.w3.org/2000/svg">{body}</svg>'.encode()


def _npy_pickled() -> bytes:
    import io

    buf = io.BytesIO()
    np.save(buf, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    return buf.getvalue()


def _npy_truncated() -> bytes:
    import io

    buf = io.BytesIO()
    np.save(buf, np.zeros((1000, 2)))
    return buf.getvalue()[:300]


_BVH = (Path(__file__).resolve().parent / "motion" / "cgspeed_snippet.bvh").read_bytes()


def _bvh_frame_time(value: str) -> bytes:
    return _BVH.replace(b"Frame Time: 0.0083333", f"Frame Time: {value}".encode())


FILES: dict[str, bytes] = {
    "a.csv": _csv(A_PTS),
    "b.csv": _csv(B_PTS),
    "c3.csv": ("x,y,z\n" + "\n".join(f"{t},{t * t},{1 - t}" for t in T) + "\n").encode(),
    "closed.json": json.dumps({"points": A_PTS[:-1].tolist(), "closed": True}).encode(),
    "existing.json": b'{"keep": "me"}\n',
    "existing.npy": b"not really npy, but it must survive\n",
    "empty.csv": b"",
    "blank.csv": b"   \n\n",
    "nan.csv": b"0,0\nnan,1\n2,2\n",
    "inf.csv": b"0,0\ninf,1\n2,2\n",
    "one.csv": b"0,0\n",
    "same.csv": b"1,1\n1,1\n1,1\n",
    "text.csv": b"hello world\nthis is text\n",
    "ragged.csv": b"0,0\n1,2,3\n2,2\n",
    "onecol.csv": b"1\n2\n3\n",
    "binary.csv": bytes(range(256)),
    "latin1.csv": "x,y\n0,0\n1,\xe9\n".encode("latin-1"),
    "shape.xyz": b"0,0\n1,1\n",
    "tiny.csv": _csv(A_PTS * 1e-300),
    "huge.csv": _csv(A_PTS * 1e200),
    "point.svg": _svg('<path d="M 10 10 Z"/>'),
    "notxml.svg": b"<svg><path d='M 0 0 L 1 1'>",
    "entity.svg": (b'<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY a "aaaa">]>'
                   b'<svg xmlns="http://www.w3.org/2000/svg"><path d="M 0 0 L &a; 1"/></svg>'),
    "noshape.svg": _svg("<text>hi</text>"),
    "selfuse.svg": _svg('<g id="g"><use href="#g"/></g>'),
    "bigint.json": ('{"points": [[0, ' + "9" * 5000 + '], [1, 1]]}').encode(),
    "bigfloat.json": b'{"points": [[0, 1e400], [1, 1]]}',
    "overflowint.json": ('{"points": [[0, 1' + "0" * 400 + '], [1, 1]]}').encode(),
    "list.json": b"[[0, 0], [1, 1]]",
    "nopoints.json": b'{"closed": false}',
    "badclosed.json": b'{"points": [[0, 0], [1, 1]], "closed": "yes"}',
    "deep.json": b"[" * 100000 + b"]" * 100000,
    "trunc.json": b'{"points": [[0, 0], [1,',
    "badparams.json": b'{"points": [[0, 0], [1, 1]], "params": [0, 1' + b"0" * 400 + b"]}",
    "pickle.npy": _npy_pickled(),
    "trunc.npy": _npy_truncated(),
    "magic.npy": b"\x93NUMPY garbage",
    "frame_0000.svg": _svg('<path d="M 0 0 L 10 5 L 20 0 L 30 8"/>'),
    "frames/frame_0000.png": b"an earlier frame",
    "lm.json": b'{"a.csv": {"tip": 0.5}, "b.csv": {"tip": 0.5}}',
    "lm.csv": b'{"a.csv": {"tip": 0.5}, "b.csv": {"tip": 0.5}}',
    "notes.txt": b"my thesis notes\n",
    "walk.bvh": _BVH,
    "ft_huge.bvh": _bvh_frame_time("1e308"),
    "ft_tiny.bvh": _bvh_frame_time("5e-324"),
    "clips/frame_0000.png": _BVH,
    "clips/frames.json": _BVH,
    "frames/frames.json": b"{}",
}


@pytest.fixture
def work(tmp_path) -> Path:
    for name, data in FILES.items():
        p = tmp_path / name
        p.parent.mkdir(exist_ok=True)
        p.write_bytes(data)
    (tmp_path / "adir.csv").mkdir()
    (tmp_path / "outdir.json").mkdir()
    (tmp_path / "link.json").symlink_to(tmp_path / "a.csv")
    os.mkfifo(tmp_path / "fifo")
    return tmp_path


def _snapshot(root: Path) -> dict:
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            p = Path(dirpath, name)
            st = p.lstat()
            rel = str(p.relative_to(root))
            if stat.S_ISREG(st.st_mode):
                out[rel] = ("file", p.read_bytes(), st.st_mtime_ns)
            elif stat.S_ISLNK(st.st_mode):
                out[rel] = ("link", os.readlink(p))
            else:
                out[rel] = ("other", stat.S_IFMT(st.st_mode))
    return out


M = ["match", "{t}/a.csv", "{t}/b.csv"]
FR = ["--frames", "{t}/out"]
D = ["distances", "{t}/a.csv", "{t}/b.csv"]

CASES = {
    # -- usage ---------------------------------------------------------------------------
    "no source": ["match"],
    "no target": ["match", "{t}/a.csv"],
    "unknown option": [*M, "--bogus"],
    "examples extra": ["examples", "foo"],
    "app missing file": ["{t}/missing.csv"],
    "app example no name": ["--example"],
    # -- solver options (SolveOptions bounds) ----------------------------------------------
    "samples text": [*M, "--samples", "abc"],
    "samples 0": [*M, "--samples", "0"],
    "samples 3": [*M, "--samples", "3"],
    "samples 10001": [*M, "--samples", "10001"],
    "samples 1e8": [*M, "--samples", "100000000"],
    "samples huge": [*M, "--samples", "9" * 5000],
    "neighborhood 0": [*M, "--neighborhood", "0"],
    "neighborhood 31": [*M, "--neighborhood", "31"],
    "neighborhood 1e6": [*M, "--neighborhood", "1000000"],
    "max-iter -1": [*M, "--max-iter", "-1"],
    "max-iter 1e9": [*M, "--max-iter", "1000000000"],
    "lam -1": [*M, "--lam", "-1"],
    "lam nan": [*M, "--lam", "nan"],
    "lam inf": [*M, "--lam", "inf"],
    "lam 1e400": [*M, "--lam", "1e400"],
    "lam text": [*M, "--lam", "big"],
    "tol -1": [*M, "--tol", "-1"],
    "tol nan": [*M, "--tol", "nan"],
    "method": [*M, "--method", "nope"],
    # -- landmarks -----------------------------------------------------------------------
    "landmark text": [*M, "--landmark", "oops"],
    "landmark outside": [*M, "--landmark", "1.5:0.2"],
    "landmark negative": [*M, "--landmark", "0.5:-0.1"],
    "landmark nan": [*M, "--landmark", "nan:0.5"],
    "landmark one number": [*M, "--landmark", "0.5"],
    "landmark three": [*M, "--landmark", "0.1:0.2:0.3"],
    "too many landmarks": [*M, *sum((["--landmark", "0.5:0.5"] for _ in range(1001)), [])],
    "hard crossing": [*M, "--hard", "--landmark", "0.2:0.8", "--landmark", "0.8:0.2"],
    # -- export options (bounded, checked before solving) --------------------------------
    "n-frames 1": [*M, *FR, "--n-frames", "1"],
    "n-frames 0": [*M, *FR, "--n-frames", "0"],
    "n-frames 1e8": [*M, *FR, "--n-frames", "100000000"],
    "n-frames text": [*M, *FR, "--n-frames", "many"],
    "pixel budget": [*M, *FR, "--n-frames", "1000", "--size", "8192x8192"],
    "fps 0": [*M, *FR, "--fps", "0"],
    "fps -1": [*M, *FR, "--fps", "-1"],
    "fps nan": [*M, *FR, "--fps", "nan"],
    "fps 1e9": [*M, *FR, "--fps", "1e9"],
    "size 0x0": [*M, *FR, "--size", "0x0"],
    "size huge": [*M, *FR, "--size", "100000x100000"],
    "size text": [*M, *FR, "--size", "big"],
    "size half": [*M, *FR, "--size", "640x"],
    "format": [*M, *FR, "--format", "xyz"],
    "format suffix": [*M, "--frames", "{t}/out.mp4", "--format", "gif"],
    # -- input files ---------------------------------------------------------------------
    "missing source": ["match", "{t}/missing.csv", "{t}/b.csv"],
    "missing target": ["match", "{t}/a.csv", "{t}/missing.csv"],
    "source is a folder": ["match", "{t}/adir.csv", "{t}/b.csv"],
    **{f"bad input {name}": ["match", f"{{t}}/{name}", "{t}/b.csv"] for name in (
        "empty.csv", "blank.csv", "nan.csv", "inf.csv", "one.csv", "same.csv", "text.csv",
        "ragged.csv", "onecol.csv", "binary.csv", "latin1.csv", "shape.xyz", "tiny.csv",
        "huge.csv", "point.svg", "notxml.svg", "entity.svg", "noshape.svg", "selfuse.svg",
        "bigint.json", "bigfloat.json", "overflowint.json", "list.json", "nopoints.json",
        "badclosed.json", "deep.json", "trunc.json", "badparams.json", "pickle.npy",
        "trunc.npy", "magic.npy", "existing.json")},
    "dimension mismatch": ["match", "{t}/a.csv", "{t}/c3.csv"],
    "closed and open": ["match", "{t}/closed.json", "{t}/b.csv"],
    "inputs before outputs": ["match", "{t}/missing.csv", "{t}/b.csv",
                              "--json", "{t}/existing.json"],
    # -- outputs -------------------------------------------------------------------------
    "json exists": [*M, "--json", "{t}/existing.json"],
    "json is the input": [*M, "--json", "{t}/a.csv"],
    "json is the input, overwrite": [*M, "--json", "{t}/a.csv", "--overwrite"],
    "json is the target, overwrite": [*M, "--json", "{t}/b.csv", "--overwrite"],
    "json links to the input": [*M, "--json", "{t}/link.json", "--overwrite"],
    "json via dot-dot": [*M, "--json", "{t}/adir.csv/../a.csv", "--overwrite"],
    "json is a folder": [*M, "--json", "{t}/outdir.json"],
    "json folder missing": [*M, "--json", "{t}/nowhere/r.json"],
    "frames is the input": [*M, "--frames", "{t}/a.csv", "--format", "csv", "--overwrite"],
    "frames exists": [*M, "--frames", "{t}/existing.npy", "--format", "npy"],
    "frames folder has frames": [*M, "--frames", "{t}/frames"],
    "frames would replace input": ["match", "{t}/frame_0000.svg", "{t}/b.csv",
                                   "--frames", "{t}", "--format", "svg", "--overwrite"],
    "frames parent missing": [*M, "--frames", "{t}/nowhere/deeper", "--format", "svg"],
    "frames parent is a file": [*M, "--frames", "{t}/a.csv/sub", "--format", "svg"],
    "json and frames the same": [*M, "--json", "{t}/r.csv", "--frames", "{t}/r.csv",
                                 "--format", "csv"],
    "json socket": [*M, "--json", "{t}/sock"],
    "json name too long": [*M, "--json", "{t}/" + "r" * 300 + ".json"],
    "frames folder name too long": [*M, "--frames", "{t}/" + "f" * 300, "--format", "svg"],
    "distances out name too long": [*D, "--out", "{t}/" + "d" * 300 + ".csv"],
    # -- collection outputs: one rule for --out, --json and --cache (issue 33) ------------
    "distances cache is notes": [*D, "--out", "{t}/D.csv", "--cache", "{t}/notes.txt"],
    "distances cache is notes, overwrite": [*D, "--out", "{t}/D.csv", "--cache",
                                            "{t}/notes.txt", "--overwrite"],
    "distances cache is landmarks": [*D, "--out", "{t}/D.csv", "--landmarks", "{t}/lm.json",
                                     "--cache", "{t}/lm.json", "--overwrite"],
    "distances cache is a device": [*D, "--out", "{t}/D.csv", "--cache", "/dev/null"],
    "distances cache is a fifo": [*D, "--out", "{t}/D.csv", "--cache", "{t}/fifo"],
    "distances cache is a folder": [*D, "--out", "{t}/D.csv", "--cache", "{t}/adir.csv"],
    "distances cache is the out": [*D, "--out", "{t}/D.csv", "--cache", "{t}/D.csv"],
    "distances cache is a link": [*D, "--out", "{t}/D.csv", "--cache", "{t}/link.json"],
    "distances cache folder missing": [*D, "--out", "{t}/D.csv", "--cache", "{t}/no/c"],
    "distances cache is an input": [*D, "--out", "{t}/D.csv", "--cache", "{t}/a.csv"],
    "distances out is landmarks": [*D, "--out", "{t}/lm.csv", "--landmarks", "{t}/lm.csv",
                                   "--overwrite"],
    "distances out is the input": [*D, "--out", "{t}/a.csv", "--overwrite"],
    "distances max-pairs": [*D, "--out", "{t}/D.csv", "--max-pairs", "0"],
    "distances too many pairs": ["distances", "{t}/a.csv", "{t}/b.csv", "{t}/frame_0000.svg",
                                 "--out", "{t}/D.csv", "--max-pairs", "2"],
    "distances jobs huge": [*D, "--out", "{t}/D.csv", "--jobs", "1024"],
    "nearest json is landmarks": ["nearest", "{t}/a.csv", "{t}/b.csv", "--landmarks",
                                  "{t}/lm.json", "--json", "{t}/lm.json", "--overwrite"],
    "nearest cache is notes": ["nearest", "{t}/a.csv", "{t}/b.csv", "--cache",
                               "{t}/notes.txt", "--overwrite"],
    "mean json is landmarks": ["mean", "{t}/a.csv", "{t}/b.csv", "--out", "{t}/m.csv",
                               "--landmarks", "{t}/lm.json", "--json", "{t}/lm.json",
                               "--overwrite"],
    # -- motion outputs and clips ---------------------------------------------------------
    "motion frame time 1e308": ["motion", "{t}/ft_huge.bvh", "{t}/walk.bvh", "--lock-feet"],
    "motion frame time 5e-324": ["motion", "{t}/ft_tiny.bvh", "{t}/walk.bvh", "--lock-feet"],
    "motion frames over a clip": ["motion", "{t}/clips/frame_0000.png", "{t}/walk.bvh",
                                  "--frames", "{t}/clips", "--overwrite"],
    "motion frames over a clip index": ["motion", "{t}/clips/frames.json", "{t}/walk.bvh",
                                        "--frames", "{t}/clips", "--overwrite"],
    "motion json is a clip": ["motion", "{t}/walk.bvh", "{t}/walk.bvh", "--json",
                              "{t}/walk.bvh", "--overwrite"],
    "motion out and json the same": ["motion", "{t}/walk.bvh", "{t}/walk.bvh", "--out",
                                     "{t}/x.bvh", "--json", "{t}/x.bvh"],
    "motion bvh is a device": ["motion", "/dev/zero", "{t}/walk.bvh"],
    "distances mixes dimensions": [*D, "{t}/c3.csv", "--out", "{t}/D.csv"],
    "mean out and json the same": ["mean", "{t}/a.csv", "{t}/b.csv", "--out", "{t}/m.json",
                                   "--json", "{t}/m.json"],
}


def _argv(template: list[str], root: Path) -> list[str]:
    return [a.replace("{t}", str(root)) for a in template]


def test_the_table_is_large_enough():
    assert len(CASES) >= 60


def test_the_valid_files_do_match(work, capsys):
    # the table's cases fail for their own reason, not because the base files are bad
    for source in ("a.csv", "frame_0000.svg"):
        assert main(["match", str(work / source), str(work / "b.csv"), "--samples", "20"]) == 0
    assert "energy" in capsys.readouterr().out


def test_a_usage_mistake_names_the_program_once_and_the_subcommand(capsys):
    assert main(["--no-such-option"]) == 2
    assert capsys.readouterr().err == ("morph-app: error: unrecognized arguments: "
                                       "--no-such-option (see --help)\n")
    assert main(["distances", "--no-such-option"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("morph-app: error: distances: ") and err.count("morph-app") == 1


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_exits_2_with_one_line_and_writes_nothing(name, work, capsys):
    sock = None
    if name == "json socket":
        sock = socket.socket(socket.AF_UNIX)
        sock.bind(str(work / "sock"))
    try:
        before = _snapshot(work)
        rc = main(_argv(CASES[name], work))
        captured = capsys.readouterr()
        after = _snapshot(work)
    finally:
        if sock is not None:
            sock.close()
    assert rc == 2, (name, captured.err)
    assert captured.err.count("\n") == 1, captured.err
    assert captured.err.startswith("morph-app: error:"), captured.err
    assert "Traceback" not in captured.err
    assert "energy" not in captured.out  # nothing was solved
    assert after == before


def test_the_messages_say_what_is_wrong(work, capsys):
    expect = {
        "json is the input, overwrite": "would replace the input",
        "json links to the input": "would replace the input",
        "frames would replace input": "would replace the input",
        "inputs before outputs": "not found",
        "samples 10001": "--samples must be between 4 and 10000",
        "n-frames 1e8": "between 2 and 2000",
        "tiny.csv": "too small",
        "point.svg": "single point",
        "bigint.json": "5000 digits",
        "json socket": "socket",
        "json name too long": "longer than",
        "distances cache is notes, overwrite": "not a morph-app distance cache",
        "distances cache is landmarks": "would replace the input",
        "distances cache is a fifo": "not a regular file",
        "distances cache is the out": "also an output",
        "distances out is landmarks": "would replace the input",
        "distances too many pairs": "--max-pairs",
        "nearest json is landmarks": "would replace the input",
        "mean json is landmarks": "would replace the input",
        "mean out and json the same": "name the same file",
        "distances mixes dimensions": "c3.csv is 3-D",
        "motion frame time 1e308": "ft_huge.bvh: Frame Time must be between",
        "motion frames over a clip": "would replace the input",
        "motion frames over a clip index": "would replace the input",
    }
    for key, words in expect.items():
        name = key if key in CASES else f"bad input {key}"
        sock = None
        if name == "json socket":
            sock = socket.socket(socket.AF_UNIX)
            sock.bind(str(work / "sock"))
        try:
            assert main(_argv(CASES[name], work)) == 2
        finally:
            if sock is not None:
                sock.close()
                (work / "sock").unlink()
        err = capsys.readouterr().err
        assert words in err, (name, err)


# -- internal errors and pluggable subcommands --------------------------------------------------
_PLUGIN = '''
from morph_app.core.errors import InputError, InternalError


def add_parser(sub):
    p = sub.add_parser("fake", help="a test subcommand")
    p.add_argument("what", choices=["ok", "user", "internal", "bug"])
    return p


def run(args):
    if args.what == "user":
        raise InputError("a user mistake")
    if args.what == "internal":
        raise InternalError("an impossible state\\nover two lines")
    if args.what == "bug":
        return {}["missing"]
    print("fake ran")
    return 0
'''


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    import sys

    from morph_app import cli

    (tmp_path / "fake_cmd_for_tests.py").write_text(_PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(cli, "_REGISTRY", dict(cli._REGISTRY))
    monkeypatch.delenv("MORPH_APP_DEBUG", raising=False)
    cli.register_subcommand(cli.Subcommand("fake", "fake_cmd_for_tests", "add_parser", "run",
                                           "a test subcommand"))
    yield
    sys.modules.pop("fake_cmd_for_tests", None)


def test_a_plugged_subcommand_runs_and_is_listed(plugin, capsys):
    import sys

    assert main(["--help"]) == 0
    words = " ".join(capsys.readouterr().out.split())  # argparse wraps the listing
    assert "fake (a test subcommand)" in words
    assert "fake_cmd_for_tests" not in sys.modules  # listed without importing it
    assert main(["fake", "ok"]) == 0
    assert capsys.readouterr().out == "fake ran\n"
    assert main(["fake", "user"]) == 2
    assert capsys.readouterr().err == "morph-app: error: a user mistake\n"


def test_a_missing_plugin_module_is_not_offered(monkeypatch, capsys):
    from morph_app import cli

    monkeypatch.setattr(cli, "_REGISTRY", dict(cli._REGISTRY))
    cli.register_subcommand(cli.Subcommand("ghost", "no_such_module_anywhere.command",
                                           "add_parser", "run"))
    assert main(["--help"]) == 0
    assert "ghost" not in capsys.readouterr().out
    assert main(["ghost"]) == 2  # taken as a file name by the app launcher
    assert "no such file: ghost" in capsys.readouterr().err


@pytest.mark.parametrize("what", ["internal", "bug"])
def test_an_internal_error_is_one_line_exit_1(plugin, capsys, what):
    assert main(["fake", what]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("morph-app: internal error:")
    assert "--debug" in err and "Traceback" not in err


@pytest.mark.parametrize("how", ["flag", "env"])
def test_debug_shows_the_traceback(plugin, capsys, monkeypatch, how):
    argv = ["fake", "internal"]
    if how == "flag":
        argv.append("--debug")
    else:
        monkeypatch.setenv("MORPH_APP_DEBUG", "1")
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and "InternalError: an impossible state" in err


def test_debug_does_not_change_user_errors(plugin, capsys):
    assert main(["fake", "user", "--debug"]) == 2
    assert capsys.readouterr().err == "morph-app: error: a user mistake\n"


def test_collections_subcommands_are_registered_when_their_module_exists():
    from morph_app import _module_available, cli

    names = {c.name for c in cli.available_subcommands()}
    assert {"match", "examples", "motion"} <= names
    present = _module_available("morph_app.cli.collections")
    assert ({"distances", "nearest"} <= names) == present
