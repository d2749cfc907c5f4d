"""`morph-app match` on drawings of several parts and on chains of more than two files."""

from __future__ import annotations

import json

import numpy as np
import pytest
from letter_shapes import digit_8, letter_b
from PIL import Image

import morph_app as ma
from morph_app.cli import main
from morph_app.io.svg import shape_from_svg, shape_to_svg


@pytest.fixture
def letter_files(tmp_path):
    b, eight = tmp_path / "b.svg", tmp_path / "8.svg"
    b.write_text(shape_to_svg([ma.Curve(p, closed=True) for p in letter_b()]))
    # the 8's file lists its holes lower first
    parts = [ma.Curve(p, closed=True) for p in digit_8(x=2.0)]
    eight.write_text(shape_to_svg([parts[0], parts[2], parts[1]]))
    return b, eight


def test_shape_svg_round_trip(letter_files):
    shape = shape_from_svg(letter_files[0].read_bytes())
    assert shape.holes == [False, True, True]
    for got, want in zip(shape.parts, letter_b(), strict=True):
        np.testing.assert_allclose(got.points, want[: len(got.points)], atol=1e-9)


def test_match_pairs_the_parts_of_two_svgs(letter_files, capsys, tmp_path):
    b, eight = letter_files
    out = tmp_path / "frames"
    assert main(["match", str(b), str(eight), "--closed", "--samples", "40", "--json",
                 str(tmp_path / "r.json"), "--frames", str(out), "--n-frames", "4",
                 "--size", "120x100"]) == 0
    text = capsys.readouterr().out
    assert "3 pairs (0->0, 1->2, 2->1)" in text and "wrote 5 file(s)" in text
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["pairs"] == [[0, 0], [1, 2], [2, 1]] and len(doc["matches"]) == 3
    first = np.asarray(Image.open(out / "frame_0000.png"))
    assert first.shape == (100, 120, 4)
    # the B's holes are holes: white pixels surrounded by the fill colour
    assert (first[..., :3] == 255).all(axis=2).sum() > 0


def test_match_svg_frames_of_parts(letter_files, tmp_path):
    b, eight = letter_files
    out = tmp_path / "svgf"
    assert main(["match", str(b), str(eight), "--samples", "32", "--frames", str(out),
                 "--format", "svg", "--n-frames", "3"]) == 0
    assert (out / "frame_0002.svg").read_text().count('class="part"') == 3


def test_chain_of_three_curve_files(tmp_path, capsys):
    t = np.linspace(0, 1, 50)
    files = []
    for k, a in enumerate((0.2, 0.7, 0.1)):
        files.append(tmp_path / f"k{k}.csv")
        np.savetxt(files[-1], np.c_[t, a * np.sin(np.pi * t)], delimiter=",")
    out = tmp_path / "chain.npy"
    assert main(["match", *map(str, files), "--samples", "40", "--frames", str(out),
                 "--format", "npy", "--n-frames", "5", "--json", "-"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["key_times"] == [0.0, 0.5, 1.0] and len(doc["matches"]) == 2
    frames = np.load(out)
    chain = ma.match_chain([ma.io.load_curve(f) for f in files], n_samples=40)
    np.testing.assert_allclose(frames[2], chain.key_frame(1), atol=1e-12)


@pytest.mark.parametrize("extra, words", [
    (["--landmark", "0.1:0.2"], "--landmark S0:S1 pairs one curve"),
    (["--landmark", "1@0.1"], "--landmark expects I@S0:J@S1"),
    (["--landmark", "7@0.1:1@0.2"], "source part 7 is not one of 0..2"),
    (["--frames", "x.json", "--format", "lottie"], "exports as png, gif, mp4, svg"),
    (["--lines", "3"], "--lines"),
])
def test_curve_only_options_are_refused_in_one_line(letter_files, tmp_path, capsys, extra,
                                                    words):
    b, eight = letter_files
    extra = [str(tmp_path / e) if e.endswith(".json") else e for e in extra]
    assert main(["match", str(b), str(eight), "--samples", "16", *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and len(err.splitlines()) == 1


def test_chain_of_multi_part_files(letter_files, tmp_path, capsys):
    b, eight = letter_files
    out = tmp_path / "chain.gif"
    assert main(["match", str(b), str(eight), str(b), "--samples", "24", "--frames", str(out),
                 "--format", "gif", "--n-frames", "5", "--size", "80x60", "--json", "-"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["key_times"] == [0.0, 0.5, 1.0] and len(doc["tracks"]) == 3
    with Image.open(out) as im:
        assert im.n_frames == 5


def test_part_landmarks_pin_and_are_audited_per_pair(letter_files, capsys):
    """``--landmark I@S0:J@S1 --audit``: the landmark pins its pair, the audit is per part."""
    b, eight = letter_files
    assert main(["match", str(b), str(eight), "--samples", "24", "--landmark",
                 "1@0.0:1@0.5", "--landmark", "0@0.0:0@0.0", "--audit", "--json", "-"]) == 0
    out = capsys.readouterr()
    doc = json.loads(out.out)
    assert [1, 1] in doc["pairs"] and [0, 0] in doc["pairs"]   # the file's lower hole first
    audit = doc["audit"]["pairs"]
    assert [p["pair"] for p in audit] == [[0, 0], [1, 1]]
    assert [p["landmarks"] for p in audit] == [[1], [0]] and all(p["count"] == 1 for p in audit)
    # the same costs as the library's audit with the command's settings (--lam unset:
    # LANDMARK_LAM, --max-iter 200, --tol 1e-6)
    import argparse

    from morph_app.cli.match import add_match_parser
    from morph_app.cli.options import solve_options_from_args

    args = add_match_parser(argparse.ArgumentParser().add_subparsers()).parse_args(
        [str(b), str(eight), "--samples", "24"])
    options = solve_options_from_args(args, True, max_iter=args.max_iter, tol=args.tol)
    shapes = [ma.io.load_shape(f).parts for f in (b, eight)]
    want = ma.audit_shape_landmarks(shapes[0], shapes[1], [((1, 0.0), (1, 0.5)),
                                                           ((0, 0.0), (0, 0.0))],
                                    options=options)
    assert [p["total_cost"] for p in audit] == pytest.approx(
        [p.total_cost for p in want], rel=1e-9)
    assert "source part 1 -> target part 1: 1 landmark" in out.err


def test_part_landmarks_on_two_curves_or_a_chain_are_refused(letter_files, tmp_path, capsys):
    b, eight = letter_files
    t = np.linspace(0, 1, 20)
    a = tmp_path / "a.csv"
    np.savetxt(a, np.c_[t, np.sin(t)], delimiter=",")
    assert main(["match", str(a), str(a), "--landmark", "0@0.1:0@0.2"]) == 2
    assert "names parts of drawings of several parts" in capsys.readouterr().err
    assert main(["match", str(b), str(eight), str(b), "--landmark", "0@0.1:0@0.2"]) == 2
    assert "a chain takes landmarks in the library" in capsys.readouterr().err
