"""Issue 33 on the command line: motion outputs and clips, strict JSON, the cache's
warnings and a failed cache save, each an exit code and one line naming the file."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from morph_app.cli import main

DATA = Path(__file__).resolve().parent / "data"
WALK = DATA / "cmu_07_01_walk_30fps.bvh"


def _with_frame_time(tmp_path, value: str) -> Path:
    text = WALK.read_text()
    lines = [f"Frame Time: {value}" if ln.startswith("Frame Time:") else ln
             for ln in text.splitlines()]
    out = tmp_path / f"ft_{len(list(tmp_path.iterdir()))}.bvh"
    out.write_text("\n".join(lines) + "\n")
    return out


@pytest.mark.parametrize("value", ["1e308", "5e-324", "0", "-0.03", "1e-9", "3600"])
def test_an_absurd_frame_time_is_exit_2_naming_the_file(tmp_path, capsys, value):
    clip = _with_frame_time(tmp_path, value)
    assert main(["motion", str(clip), str(WALK), "--lock-feet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and clip.name in err and "Frame Time" in err


def test_motion_frames_never_replace_input_clips_in_the_folder(tmp_path, capsys):
    for name in ("frame_0000.png", "frames.json"):
        clip = tmp_path / name
        clip.write_bytes(WALK.read_bytes())
        rc = main(["motion", str(clip), str(WALK), "--frames", str(tmp_path), "--overwrite"])
        assert rc == 2
        assert "would replace the input" in capsys.readouterr().err
        assert clip.read_bytes() == WALK.read_bytes()
        clip.unlink()


def test_motion_out_json_and_frames_are_distinct(tmp_path, capsys):
    rc = main(["motion", str(WALK), str(WALK), "--out", str(tmp_path / "x.bvh"), "--json",
               str(tmp_path / "x.bvh")])
    assert rc == 2 and "name the same file" in capsys.readouterr().err


def test_a_bvh_input_is_bounded(tmp_path, capsys, monkeypatch):
    from morph_app.motion import bvh

    monkeypatch.setattr(bvh, "MAX_BVH_BYTES", 1000)
    assert main(["motion", str(WALK), str(WALK)]) == 2
    assert "too large for a BVH clip" in capsys.readouterr().err


def test_strict_json_has_no_infinity():
    from morph_app.io.strict_json import strict_json_text

    text = strict_json_text({"ratio": math.inf, "x": [1.0, -math.inf, math.nan],
                             "a": np.array([np.inf, 2.0]), "n": np.float32(3.5)})

    def refuse(name):
        raise AssertionError(f"{name} in strict JSON")

    assert json.loads(text, parse_constant=refuse) == {
        "ratio": None, "x": [1.0, None, None], "a": [None, 2.0], "n": 3.5}


# -- the cache on the command line ------------------------------------------------------------
@pytest.fixture
def curves(tmp_path):
    t = np.linspace(0, 1, 40)
    for k in range(3):
        np.savetxt(tmp_path / f"c{k}.csv", np.c_[t, np.sin(2 * np.pi * t * (1 + 0.2 * k))],
                   delimiter=",")
    return tmp_path


def _distances(folder, *extra):
    return main(["distances", *(str(folder / f"c{k}.csv") for k in range(3)), "--out",
                 str(folder / "D.csv"), "--samples", "30", "--jobs", "1", *extra])


def test_a_corrupt_cache_is_rebuilt_with_a_one_line_warning(curves, capsys):
    cache = curves / "d.cache"
    assert _distances(curves, "--cache", str(cache)) == 0
    cache.write_bytes(cache.read_bytes()[:-30])  # a damaged cache of ours
    capsys.readouterr()
    assert _distances(curves, "--cache", str(cache), "--overwrite") == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "corrupt" in err[0] and "rebuilt" in err[0]
    assert _distances(curves, "--cache", str(cache), "--overwrite") == 0
    assert capsys.readouterr().err == ""  # readable again


def test_a_failed_cache_save_still_writes_the_matrix_then_exits_2(curves, capsys,
                                                                  monkeypatch):
    import os

    from morph_app.collections.cache import PairCache

    def full_disk(self, records):  # the cache is created, appending its pairs fails
        raise OSError(28, os.strerror(28))

    monkeypatch.setattr(PairCache, "_append", full_disk)
    assert _distances(curves, "--cache", str(curves / "d.cache")) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "d.cache" in err and "No space left" in err
    assert (curves / "D.csv").is_file()  # the result is not lost with the cache


def test_max_pairs_is_in_the_help(capsys):
    assert main(["distances", "--help"]) == 0
    assert "--max-pairs" in capsys.readouterr().out
