"""Lottie export: its structure, and python-lottie (the reference tooling) loading it and
rendering the source, the target and eased in-betweens."""

import io
import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from web_animation import FPS, N, analytic_t, hands_result, linear_morph, path_points

from morph_app.animation.timing import Timing
from morph_app.cli import main
from morph_app.core.errors import InputError
from morph_app.export import export_geodesic
from morph_app.io.frame_geometry import fit_view_box
from morph_app.io.lottie import STROKE_WIDTH, write_lottie

lottie = pytest.importorskip("lottie")
from lottie.exporters.svg import export_svg  # noqa: E402
from lottie.parsers.tgs import parse_tgs  # noqa: E402

SIZE = (320, 240)


def _rendered_outline(animation, frame: float) -> np.ndarray:
    """The outline python-lottie draws at ``frame``: the vertices of its SVG path."""
    buf = io.BytesIO()
    export_svg(animation, buf, frame=frame, pretty=False)
    paths = [el for el in ET.fromstring(buf.getvalue()).iter()
             if el.tag.endswith("path") and el.get("d")]
    assert len(paths) == 1
    return path_points(paths[0].get("d"))


def _path_keys(doc):
    layer = doc["layers"][0]
    group = layer["shapes"][0]
    shape = next(it for it in group["it"] if it["ty"] == "sh")
    return shape["ks"]["k"]


def test_real_morph_loads_and_renders_source_and_target(tmp_path):
    """The hands example, eased with holds: python-lottie renders the first frame as the
    source outline and the last as the target, point for point."""
    res = hands_result()
    timing = Timing("ease-in-out", hold_start=2, hold_end=3)
    schedule = timing.schedule(12, FPS)
    frames = res.path_at(schedule.t)
    out = tmp_path / "hands.json"
    written = export_geodesic(frames, out, fmt="lottie", params=res.frame_params,
                              closed=res.closed, fps=FPS, size=SIZE, times=schedule.t)
    assert written == [out]
    anim = parse_tgs(str(out))
    assert anim.frame_rate == FPS and (anim.width, anim.height) == SIZE
    assert anim.in_point == 0 and anim.out_point == len(frames)
    box = fit_view_box(frames, SIZE)
    src, tgt = box.to_pixels(frames[0]), box.to_pixels(frames[-1])
    assert np.max(np.abs(src - tgt)) > 20  # the two keys differ visibly
    first = _rendered_outline(anim, 0)
    last = _rendered_outline(anim, anim.out_point - 1)
    closed_src = np.vstack([src, src[:1]])  # the renderer closes the outline
    closed_tgt = np.vstack([tgt, tgt[:1]])
    assert first.shape == closed_src.shape
    np.testing.assert_allclose(first, closed_src, atol=2e-3)
    np.testing.assert_allclose(last, closed_tgt, atol=2e-3)
    # the holds hold: the source until frame 2, the target from the last morph frame on
    np.testing.assert_allclose(_rendered_outline(anim, 1.5), closed_src, atol=2e-3)
    np.testing.assert_allclose(_rendered_outline(anim, len(frames) - 2.5), closed_tgt,
                               atol=2e-3)


@pytest.mark.parametrize("kind", ["linear", "ease-in"])
def test_in_betweens_follow_the_timing(tmp_path, kind):
    """Between keyframes python-lottie shows the morph at the eased time itself (the morph
    is straight in t, and Hermite timing is exact for ease-in)."""
    timing = Timing(kind, hold_start=2)
    frames, schedule, src, tgt = linear_morph(timing, n_frames=9)
    out = write_lottie(tmp_path / "m.json", frames, closed=True, size=SIZE, fps=FPS,
                       times=schedule.t)
    anim = parse_tgs(str(out))
    box = fit_view_box(frames, SIZE)
    for f in (2.5, 3.25, 4.5, 7.8):
        t = analytic_t(timing, 9, f / FPS)
        want = box.to_pixels((1 - t) * src + t * tgt)
        got = _rendered_outline(anim, f)[:N]
        np.testing.assert_allclose(got, want, atol=2e-3)
    if kind == "ease-in":  # and it is not the linear in-between
        t_lin = (3.25 - 2) / 8
        lin = box.to_pixels((1 - t_lin) * src + t_lin * tgt)
        assert np.max(np.abs(_rendered_outline(anim, 3.25)[:N] - lin)) > 1.0


def test_structure(tmp_path):
    timing = Timing("ease-out", hold_start=1, hold_end=2)
    frames, schedule, _, _ = linear_morph(timing, n_frames=6)
    out = write_lottie(tmp_path / "m.json", frames, closed=False, size=SIZE, fps=FPS,
                       times=schedule.t, transparent=True)
    doc = json.loads(out.read_text())
    assert doc["fr"] == FPS and (doc["w"], doc["h"]) == SIZE and doc["op"] == len(frames)
    assert [layer["ty"] for layer in doc["layers"]] == [4]  # one shape layer, no background
    keys = _path_keys(doc)
    assert [k["t"] for k in keys] == [0, 1, 2, 3, 4, 5, 6, 8]  # the end hold: 6 to 8
    assert {len(k["s"][0]["v"]) for k in keys} == {N}  # equal vertex counts
    assert not any(k["s"][0]["c"] for k in keys)
    held = [bool(k.get("h")) for k in keys[:-1]]
    assert held == [True] + [False] * 5 + [True]
    group = doc["layers"][0]["shapes"][0]["it"]
    stroke = next(it for it in group if it["ty"] == "st")
    assert stroke["w"]["k"] == STROKE_WIDTH and not any(it["ty"] == "fl" for it in group)
    with_bg = json.loads(write_lottie(tmp_path / "bg.json", frames, closed=False, size=SIZE,
                                      times=schedule.t).read_text())
    assert [layer["ty"] for layer in with_bg["layers"]] == [4, 1]


def test_pingpong_and_hold(tmp_path):
    frames, schedule, _, _ = linear_morph(Timing(), n_frames=5)
    out = write_lottie(tmp_path / "m.json", frames, closed=True, fps=10.0, pingpong=True,
                       hold_end_s=0.2, times=schedule.t)
    anim = parse_tgs(str(out))
    assert anim.out_point == 12  # 4 forward, 2 on the target, 4 back, 2 on the source
    np.testing.assert_allclose(_rendered_outline(anim, 12), _rendered_outline(anim, 0))
    np.testing.assert_allclose(_rendered_outline(anim, 5), _rendered_outline(anim, 4))


def test_mistakes_are_input_errors(tmp_path):
    frames, schedule, _, _ = linear_morph(Timing(), n_frames=4)
    with pytest.raises(InputError, match=r"\.json"):
        write_lottie(tmp_path / "m.lottie", frames, closed=True)
    with pytest.raises(InputError, match="2-D"):
        write_lottie(tmp_path / "m.json", np.zeros((3, 5, 3)), closed=True)
    write_lottie(tmp_path / "m.json", frames, closed=True)
    with pytest.raises(InputError, match="exists"):
        write_lottie(tmp_path / "m.json", frames, closed=True)
    with pytest.raises(InputError, match=r"ending in \.json"):
        export_geodesic(frames, tmp_path / "x.svg", fmt="lottie", params=np.arange(N) / N,
                        closed=True)


def test_cli_writes_a_lottie(tmp_path, make_curve, capsys):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    np.savetxt(a, make_curve(n=60), delimiter=",")
    np.savetxt(b, make_curve(n=70), delimiter=",")
    out = tmp_path / "m.json"
    assert main(["match", str(a), str(b), "--samples", "40", "--frames", str(out),
                 "--format", "lottie", "--n-frames", "8", "--easing", "ease-in",
                 "--hold-end", "2", "--size", "200x150", "--fps", "30"]) == 0
    anim = parse_tgs(str(out))
    assert anim.frame_rate == 30 and anim.out_point == 10
    assert main(["match", str(a), str(b), "--frames", str(tmp_path / "m.svg"),
                 "--format", "lottie"]) == 2
    assert "ending in .json" in capsys.readouterr().err
