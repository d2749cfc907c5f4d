"""A MatchResult in a notebook: summary and SVG strobe as HTML, the same strobe as PNG,
both in the app's parametrization colours."""

import io
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from PIL import Image

import morph_app as ma
from morph_app.core.display import STROBE_SHAPES, parameter_rgb, strobe_svg
from morph_app.model.palette import parameter_colors

SVG = "{http://www.w3.org/2000/svg}"


@pytest.fixture(scope="module")
def open_result():
    t = np.linspace(0, 1, 50)
    return ma.match(np.c_[t, np.sin(3 * t)], np.c_[t, t ** 2], landmarks=[(0.5, 0.4)],
                    n_samples=40)


@pytest.fixture(scope="module")
def closed_result():
    th = np.linspace(0, 2 * np.pi, 80, endpoint=False)
    a = ma.Curve(np.c_[np.cos(th), 0.5 * np.sin(th)], closed=True)
    b = ma.Curve(np.c_[np.cos(th) * (1 + 0.3 * np.cos(3 * th)), np.sin(th)], closed=True)
    return ma.match(a, b, n_samples=40)


@pytest.mark.parametrize("closed", [False, True])
def test_colours_are_the_apps(closed):
    t = np.linspace(0, 1, 37)
    np.testing.assert_allclose(parameter_rgb(t, closed), parameter_colors(t, closed)[:, :3])


def test_html_has_the_numbers_and_a_strobe(open_result):
    html = open_result._repr_html_()
    assert f"distance {open_result.distance:.4g}" in html and "1 landmark" in html
    svg = ET.fromstring(html[html.index("<svg"):html.index("</svg>") + 6])
    circles = svg.findall(f"{SVG}circle")
    assert len(circles) == STROBE_SHAPES  # one landmark on every shape
    # the landmark dots run left to right, one per shape
    xs = [float(c.get("cx")) for c in circles]
    assert xs == sorted(xs)
    allowed = {"#" + "".join(f"{round(255 * v):02x}" for v in rgb)
               for rgb in parameter_rgb((np.arange(24) + 0.5) / 24, False)}
    strokes = {p.get("stroke") for p in svg.findall(f"{SVG}path")}
    assert strokes <= allowed and len(strokes) > 10


def test_closed_outlines_are_closed_in_the_svg(closed_result):
    svg = ET.fromstring(strobe_svg(closed_result, k=2))
    segs = sum(p.get("d").count("M") for p in svg.findall(f"{SVG}path"))
    n = len(closed_result.frame_params)
    assert segs == 2 * n  # n segments per closed shape, the closing one included


@pytest.mark.parametrize("which", ["open_result", "closed_result"])
def test_png_is_the_strobe_in_colour(request, which):
    res = request.getfixturevalue(which)
    png = res._repr_png_()
    with Image.open(io.BytesIO(png)) as im:
        rgb = np.asarray(im.convert("RGB"), dtype=float)
    assert rgb.shape[0] == 160 and rgb.shape[1] > 4 * 160
    flat = rgb.reshape(-1, 3)
    # the colours of both ends of the parametrization are drawn
    for t in (0.05, 0.8):
        want = 255 * parameter_rgb([t], res.closed)[0]
        assert np.min(np.linalg.norm(flat - want, axis=1)) < 25
    # and every shape: ink in each sixth of the width
    ink = np.any(rgb < 200, axis=2)
    for cell in np.array_split(ink, STROBE_SHAPES, axis=1):
        assert cell.any()


def test_ipython_picks_the_html(open_result):
    ip = pytest.importorskip("IPython.core.formatters")
    formatter = ip.DisplayFormatter()
    data, _ = formatter.format(open_result)
    assert "text/html" in data and "image/png" in data
    assert data["image/png"][:8] == b"\x89PNG\r\n\x1a\n"
