"""Exports of multi-part morphs: every part drawn, holes as holes (even-odd fill)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

import morph_app as ma
from morph_app.io.frame_geometry import fit_view_box
from morph_app.io.shape_frames import FILL, export_shapes, render_shape_images


def ring(r, x=0.0, y=0.0, n=60, cw=False):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False) * (-1 if cw else 1)
    return np.c_[x + r * np.cos(t), y + r * np.sin(t)]


@pytest.fixture(scope="module")
def o_to_disc():
    # an "O" (outline and hole) to a filled disc: the hole vanishes, closing up
    src = [ma.Curve(ring(2.0), closed=True), ma.Curve(ring(1.0, cw=True), closed=True)]
    tgt = [ma.Curve(ring(2.2, x=0.5), closed=True)]
    res = ma.match_shapes(src, tgt, n_samples=40)
    assert res.pairs == [(0, 0), (1, None)]
    return res


def pixel(image, box, point):
    x, y = box.to_pixels(np.array([point]))[0]
    return image[int(round(y)), int(round(x))]


def test_png_frames_draw_the_hole_as_a_hole_until_it_closes(o_to_disc, tmp_path):
    frames = o_to_disc.path(3)
    closed = [True, True]
    images = render_shape_images(frames, closed=closed, size=(200, 160))
    box = fit_view_box(np.vstack([p for f in frames for p in f]), (200, 160))
    fill = np.round(np.array(FILL) * 255)
    # frame 0: the centre is the hole (white), the ring between radius 1 and 2 is filled
    np.testing.assert_allclose(pixel(images[0], box, (0.0, 0.0))[:3], 255, atol=2)
    np.testing.assert_allclose(pixel(images[0], box, (1.5, 0.0))[:3], fill, atol=2)
    np.testing.assert_allclose(pixel(images[0], box, (-1.9, 1.9))[:3], 255, atol=2)
    # last frame: the hole has shrunk to a point, the disc is filled through its centre
    np.testing.assert_allclose(pixel(images[-1], box, (0.3, 0.3))[:3], fill, atol=2)
    written = export_shapes(frames, tmp_path / "png", fmt="png", closed=closed, size=(200, 160))
    assert [p.name for p in written] == ["frame_0000.png", "frame_0001.png", "frame_0002.png",
                                         "frames.json"]
    np.testing.assert_array_equal(np.asarray(Image.open(written[0])), images[0])


def test_svg_frames_fill_evenodd_and_stroke_every_part(o_to_disc, tmp_path):
    frames = o_to_disc.path(4)
    written = export_shapes(frames, tmp_path / "svg", fmt="svg", closed=[True, True],
                            size=(300, 200))
    assert len(written) == 5
    text = written[0].read_text()
    assert text.count('fill-rule="evenodd"') == 1 and text.count('class="part"') == 2
    fill_d = text.split('class="fill"')[1].split('d="')[1].split('"')[0]
    assert fill_d.count("M ") == 2 and fill_d.count(" Z") == 2  # outline and hole together
    meta = json.loads(written[-1].read_text())
    assert len(meta["frames"]) == 4


def test_open_strokes_are_stroked_not_filled(tmp_path):
    t = np.linspace(0, 1, 30)
    frames = [[ring(1.0), np.c_[t * 3 - 1.5, 0.0 * t + 1.5]]] * 2
    text_files = export_shapes(frames, tmp_path / "o", fmt="svg", closed=[True, False])
    text = text_files[0].read_text()
    fill_d = text.split('class="fill"')[1].split('d="')[1].split('"')[0]
    assert fill_d.count("M ") == 1


def test_gif_and_mp4(o_to_disc, tmp_path):
    frames = o_to_disc.path(4)
    gif = export_shapes(frames, tmp_path / "m.gif", fmt="gif", closed=[True, True],
                        size=(96, 64), fps=10)
    with Image.open(gif[0]) as im:
        assert im.n_frames == 4 and im.size == (96, 64)
    mp4 = export_shapes(frames, tmp_path / "m.mp4", fmt="mp4", closed=[True, True],
                        size=(96, 64), fps=10)
    assert mp4[0].stat().st_size > 0


@pytest.mark.parametrize("kwargs, words", [
    (dict(fmt="lottie", out="x.json"), "exports as png, gif, mp4, svg"),
    (dict(fmt="gif", out="x.png"), "ending in .gif"),
    (dict(fmt="svg", out="f", closed=[True]), "1 closed flags for 2 parts"),
])
def test_mistakes_are_input_errors(o_to_disc, tmp_path, kwargs, words):
    kwargs = {"closed": [True, True], **kwargs}
    kwargs["out"] = tmp_path / kwargs["out"]
    with pytest.raises(ma.InputError, match=words):
        export_shapes(o_to_disc.path(2), **kwargs)
