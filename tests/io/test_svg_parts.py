"""Multi-part SVG: every subpath a part, holes by the fill rule, outlines and holes oriented."""

from __future__ import annotations

import numpy as np
import pytest

import morph_app as ma
from morph_app.io.shape_files import load_shape
from morph_app.io.svg import curve_from_svg, shape_from_svg

SQUARE = "M 0 0 L 10 0 L 10 10 L 0 10 Z"
SQUARE_BACK = "M 0 0 L 0 10 L 10 10 L 10 0 Z"
INNER = "M 3 3 L 7 3 L 7 7 L 3 7 Z"          # drawn the same way round as SQUARE


def svg(*paths: str) -> bytes:
    body = "".join(paths)
    return f'<svg xmlns="http://www.w3.org/2000/svg">{body}</svg>'.encode()


def area(points):
    x, y = points[:, 0], points[:, 1]
    return 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)


def test_evenodd_path_gives_outline_and_hole():
    data = svg(f'<path fill-rule="evenodd" fill="black" d="{SQUARE} {INNER}"/>')
    shape = shape_from_svg(data)
    assert len(shape) == 2 and shape.holes == [False, True] and shape.elements == [0, 0]
    outline, hole = shape.parts
    assert outline.closed and hole.closed
    assert area(outline.points) > 0 > area(hole.points)  # ccw outline, cw hole (y up)
    np.testing.assert_allclose(sorted(map(tuple, hole.points)),
                               sorted([(3, -3), (7, -3), (7, -7), (3, -7)]))
    # the single-curve API keeps reading the outline alone, and says so
    with pytest.warns(UserWarning, match="2 subpaths"):
        first = curve_from_svg(data)
    np.testing.assert_allclose(sorted(map(tuple, first.points)),
                               sorted(map(tuple, outline.points)))


def test_nonzero_rule_needs_the_hole_drawn_the_other_way():
    same_way = shape_from_svg(svg(f'<path fill="black" d="{SQUARE} {INNER}"/>'))
    assert same_way.holes == [False, False]            # winding 2 inside: filled
    other_way = shape_from_svg(svg(f'<path fill="black" d="{SQUARE_BACK} {INNER}"/>'))
    assert other_way.holes == [False, True]
    assert area(other_way.parts[0].points) > 0 > area(other_way.parts[1].points)


def test_evenodd_island_in_a_hole_is_an_outline_again():
    island = "M 4.5 4.5 L 5.5 4.5 L 5.5 5.5 L 4.5 5.5 Z"
    shape = shape_from_svg(svg(f'<path fill-rule="evenodd" d="{SQUARE} {INNER} {island}"/>'))
    assert shape.holes == [False, True, False]
    assert [area(p.points) > 0 for p in shape.parts] == [True, False, True]


def test_several_paths_and_open_strokes_are_parts():
    data = svg(f'<path d="{SQUARE}"/>',
               '<path fill="none" stroke="black" d="M 20 0 C 25 10 30 -10 35 0"/>',
               '<circle cx="50" cy="5" r="4"/>')
    shape = shape_from_svg(data, samples=64)
    assert [p.closed for p in shape.parts] == [True, False, True]
    assert shape.holes == [False, False, False] and shape.elements == [0, 1, 2]
    assert len(shape.parts[1]) == 64
    # the stroke keeps its ends (y negated)
    np.testing.assert_allclose(shape.parts[1].points[[0, -1]], [[20, 0], [35, 0]], atol=1e-9)


def test_unfilled_rings_have_no_holes_and_point_subpaths_are_skipped():
    data = svg(f'<path fill="none" stroke="black" fill-rule="evenodd" d="M 1 1 Z {SQUARE} '
               f'{INNER}"/>')
    shape = shape_from_svg(data)
    assert len(shape) == 2 and shape.holes == [False, False]


def test_transforms_apply_to_every_part():
    data = svg(f'<g transform="translate(100 0) scale(2)"><path fill-rule="evenodd" '
               f'd="{SQUARE} {INNER}"/></g>')
    shape = shape_from_svg(data)
    assert shape.parts[1].points[:, 0].min() == pytest.approx(106.0)
    assert shape.parts[1].points[:, 1].min() == pytest.approx(-14.0)


def test_load_shape_reads_svg_parts_and_other_files_as_one(tmp_path):
    (tmp_path / "b.svg").write_bytes(svg(f'<path fill-rule="evenodd" d="{SQUARE} {INNER}"/>'))
    ma.io.save_curve(tmp_path / "c.json", ma.Curve(np.eye(3, 2), closed=False))
    assert load_shape(tmp_path / "b.svg").holes == [False, True]
    one = load_shape(tmp_path / "c.json")
    assert len(one) == 1 and one.holes == [False]
    with pytest.raises(ma.InputError, match="nothing.svg: file not found"):
        load_shape(tmp_path / "nothing.svg")
    (tmp_path / "dots.svg").write_bytes(svg('<path d="M 1 1 Z M 2 2 Z"/>'))
    with pytest.raises(ma.InputError, match="dots.svg"):
        load_shape(tmp_path / "dots.svg")


def test_loaded_letters_pair_by_place():
    # a "B"-like drawing (one evenodd path: outline, two holes) against an "8"-like one
    # whose file lists the holes lower first: the holes pair by place
    b = svg('<path fill-rule="evenodd" d="M 0 0 L 6 0 L 6 20 L 0 20 Z '
            'M 1 2 L 5 2 L 5 8 L 1 8 Z M 1 12 L 5 12 L 5 18 L 1 18 Z"/>')
    eight = svg('<path fill-rule="evenodd" d="M 0 0 L 6 0 L 6 20 L 0 20 Z"/>',
                '<circle cx="3" cy="15" r="2" fill="white"/>',
                '<circle cx="3" cy="5" r="2.5" fill="white"/>')
    src, tgt = shape_from_svg(b), shape_from_svg(eight, samples=40)
    res = ma.match_shapes(src.parts, tgt.parts, n_samples=40)
    # B's upper hole (y -2..-8 after the y flip) is part 1; the 8's upper circle part 2
    assert res.pairs == [(0, 0), (1, 2), (2, 1)]
