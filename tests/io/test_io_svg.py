"""SVG import/export: transforms, viewBox, sampling, element choice, and safety."""

import socket
import urllib.request
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import morph_app as ma
from morph_app.io import load_curve, save_curve

NS = 'xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"'


def write_svg(tmp_path, body, head="", name="shape.svg"):
    path = tmp_path / name
    path.write_text(f"<svg {NS} {head}>{body}</svg>")
    return path


def test_translate_and_scale_land_where_expected(tmp_path):
    path = write_svg(tmp_path, '<g transform="translate(10,20)">'
                     '<rect x="0" y="0" width="2" height="1" transform="scale(3)"/></g>')
    c = load_curve(path)
    assert c.closed
    # page corners (10,20) (16,20) (16,23) (10,23), y negated
    np.testing.assert_allclose(c.points, [[10, -20], [16, -20], [16, -23], [10, -23]],
                               atol=1e-9)


def test_viewbox_scales_into_the_viewport(tmp_path):
    path = write_svg(tmp_path, '<polyline points="5,5 25,5 25,15"/>',
                     head='width="100" height="100" viewBox="0 0 50 50"')
    np.testing.assert_allclose(load_curve(path).points, [[10, -10], [50, -10], [50, -30]],
                               atol=1e-9)


def test_polyline_keeps_its_vertices(tmp_path):
    verts = [(0.5, 1.25), (3.0, -2.0), (7.5, 4.0), (9.0, 9.0), (12.0, 0.0)]
    pts = " ".join(f"{x},{y}" for x, y in verts)
    c = load_curve(write_svg(tmp_path, f'<polyline points="{pts}"/>'), svg_samples=500)
    assert not c.closed
    np.testing.assert_allclose(c.points, [(x, -y) for x, y in verts], atol=1e-12)


def test_straight_path_keeps_vertices_and_z_closes(tmp_path):
    c = load_curve(write_svg(tmp_path, '<path d="M 0 0 L 4 0 L 4 3 Z"/>'))
    assert c.closed
    np.testing.assert_allclose(c.points, [[0, 0], [4, 0], [4, -3]], atol=1e-12)


def test_circle_points_at_radius_uniform_in_arc_length(tmp_path):
    c = load_curve(write_svg(tmp_path, '<circle cx="20" cy="30" r="5"/>'), svg_samples=120)
    assert c.closed and len(c) == 120
    r = np.linalg.norm(c.points - [20.0, -30.0], axis=1)
    assert np.max(np.abs(r - 5.0)) < 1e-9
    pts, _ = c.nodes()
    steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert np.max(np.abs(steps / steps.mean() - 1.0)) < 1e-3


def test_rotated_ellipse(tmp_path):
    c = load_curve(write_svg(tmp_path, '<ellipse cx="0" cy="0" rx="4" ry="2" '
                             'transform="translate(1,2) rotate(30)"/>'))
    # undo y negation, translation and rotation: the points satisfy (x/4)² + (y/2)² = 1
    p = c.points * [1, -1] - [1, 2]
    a = np.deg2rad(-30)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    q = p @ rot.T
    assert np.max(np.abs((q[:, 0] / 4) ** 2 + (q[:, 1] / 2) ** 2 - 1)) < 1e-9


def test_cubic_sampled_on_the_curve(tmp_path):
    c = load_curve(write_svg(tmp_path, '<path d="M 0 0 C 10 0 10 10 0 10"/>'), svg_samples=80)
    assert not c.closed and len(c) == 80
    # independent dense evaluation of the Bézier: every sample lies on it
    t = np.linspace(0, 1, 20001)[:, None]
    p0, p1, p2, p3 = (np.array(v, float) for v in ([0, 0], [10, 0], [10, 10], [0, 10]))
    dense = ((1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t**2 * p2
             + t**3 * p3) * [1, -1]
    dist = np.min(np.linalg.norm(c.points[:, None] - dense[None], axis=2), axis=1)
    assert np.max(dist) < 1e-3
    steps = np.linalg.norm(np.diff(c.points, axis=0), axis=1)
    assert np.max(np.abs(steps / steps.mean() - 1.0)) < 0.01
    np.testing.assert_allclose(c.points[[0, -1]], [[0, 0], [0, -10]], atol=1e-9)


def test_choose_by_id_and_index(tmp_path):
    path = write_svg(tmp_path, '<polyline id="first" points="0,0 1,0"/>'
                     '<g><polyline id="second" points="0,0 0,5 5,5"/></g>')
    assert len(load_curve(path)) == 2
    assert len(load_curve(path, svg_element="second")) == 3
    assert len(load_curve(path, svg_element=1)) == 3
    with pytest.raises(ma.InputError, match="'first', 'second'"):
        load_curve(path, svg_element="third")
    with pytest.raises(ma.InputError, match="out of range"):
        load_curve(path, svg_element=5)


def test_no_shapes(tmp_path):
    with pytest.raises(ma.InputError, match="no shapes"):
        load_curve(write_svg(tmp_path, "<text>hello</text>"))


def test_malformed_xml_names_line(tmp_path):
    path = tmp_path / "bad.svg"
    path.write_text(f"<svg {NS}>\n<path d='M 0 0 L 1 1'>\n</svg>")
    with pytest.raises(ma.InputError, match="line 3"):
        load_curve(path)


def test_save_writes_a_path_with_fitting_viewbox(tmp_path, make_curve):
    curve = ma.Curve(make_curve(n=30) * 50 + 7)
    save_curve(tmp_path / "c.svg", curve)
    root = ET.parse(tmp_path / "c.svg").getroot()
    paths = root.findall("{http://www.w3.org/2000/svg}path")
    assert len(paths) == 1
    x0, y0, w, h = (float(v) for v in root.get("viewBox").split())
    page = curve.points * [1, -1]
    assert np.all(page[:, 0] > x0) and np.all(page[:, 0] < x0 + w)
    assert np.all(page[:, 1] > y0) and np.all(page[:, 1] < y0 + h)
    with pytest.raises(ma.InputError, match="2-D"):
        save_curve(tmp_path / "d.svg", ma.Curve(make_curve(n=10, d=3)))


@pytest.fixture
def no_network(monkeypatch):
    """Record (and block) every attempt to open a URL or a socket."""
    calls = []

    def refuse(*args, **kwargs):
        calls.append(args)
        raise AssertionError("network access attempted")

    monkeypatch.setattr(urllib.request, "urlopen", refuse)
    monkeypatch.setattr(socket.socket, "connect", refuse)
    return calls


@pytest.mark.parametrize("prolog", [
    # billion laughs
    '<!DOCTYPE svg [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;">]>',
    '<!DOCTYPE svg [<!ENTITY x SYSTEM "http://127.0.0.1:9/secret">]>',
    '<!DOCTYPE svg [<!ENTITY x SYSTEM "file:///etc/passwd">]>',
    '<!DOCTYPE svg [<!ELEMENT svg ANY>]>',
])
def test_entities_refused_and_nothing_fetched(tmp_path, no_network, prolog):
    body = "<desc>&b;</desc>" if "ENTITY b" in prolog else ""
    text = f'{prolog}<svg {NS}>{body}<polyline points="0,0 1,1"/></svg>'
    path = tmp_path / "evil.svg"
    path.write_text('<?xml version="1.0"?>' + text)
    with pytest.raises(ma.InputError, match="refused|entit"):
        load_curve(path)
    # the same in UTF-16, where a byte search for "<!ENTITY" finds nothing
    path.write_bytes(('<?xml version="1.0" encoding="UTF-16"?>' + text).encode("utf-16"))
    with pytest.raises(ma.InputError, match="refused|entit"):
        load_curve(path)
    assert no_network == []


def test_external_use_and_image_never_fetched(tmp_path, no_network, monkeypatch):
    import PIL.Image

    opened = []
    monkeypatch.setattr(PIL.Image, "open", lambda *a, **k: opened.append(a))
    path = write_svg(tmp_path, '<image href="http://127.0.0.1:9/x.png" width="5" height="5"/>'
                     '<image xlink:href="file:///etc/passwd" width="5" height="5"/>'
                     '<use href="http://127.0.0.1:9/other.svg#shape"/>'
                     '<polyline points="0,0 2,0 2,2"/>')
    c = load_curve(path)
    assert len(c) == 3
    assert no_network == [] and opened == []


def test_use_cycle_and_use_bomb_refused(tmp_path):
    cyc = write_svg(tmp_path, '<g id="g"><use href="#g"/></g><polyline points="0,0 1,1"/>',
                    name="cycle.svg")
    with pytest.raises(ma.InputError, match="refers to itself"):
        load_curve(cyc)
    levels = ['<polyline id="l0" points="0,0 1,1"/>']
    for k in range(1, 9):
        uses = "".join(f'<use href="#l{k - 1}"/>' for _ in range(10))
        levels.append(f'<g id="l{k}">{uses}</g>')
    bomb = write_svg(tmp_path, "<defs>" + "".join(levels) + "</defs>", name="bomb.svg")
    with pytest.raises(ma.InputError, match="expands"):
        load_curve(bomb)
