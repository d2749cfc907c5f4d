"""Real letters: DejaVu Sans glyphs (TrueType outlines, nonzero fill) as SVG paths.

The glyphs' contours are drawn as a type designer drew them: outer contours one way round,
counters (holes) the other, all in one path under the default nonzero rule. Skips where
fontTools or the font is missing.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import morph_app as ma
from morph_app.io.svg import shape_from_svg

FONT = Path("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")


@pytest.fixture(scope="module")
def glyph_svg():
    ttlib = pytest.importorskip("fontTools.ttLib")
    pens = pytest.importorskip("fontTools.pens.svgPathPen")
    if not FONT.is_file():
        pytest.skip(f"{FONT} not found")
    font = ttlib.TTFont(str(FONT))
    glyphs, cmap = font.getGlyphSet(), font.getBestCmap()

    def make(char: str, reverse_contours: bool = False) -> bytes:
        pen = pens.SVGPathPen(glyphs)
        glyphs[cmap[ord(char)]].draw(pen)
        d = pen.getCommands()
        if reverse_contours:  # the file lists the contours in the other order
            d = " ".join("M" + c for c in reversed(d.split("M")[1:]))
        # font units are y-up: flip them into SVG's page, the loader flips back
        return (f'<svg xmlns="http://www.w3.org/2000/svg"><path transform="scale(1 -1)" '
                f'd="{d}"/></svg>').encode()

    return make


def centre_y(curve):
    return float(curve.centroid()[1])


def test_counters_of_real_glyphs_are_holes(glyph_svg):
    b = shape_from_svg(glyph_svg("B"), samples=80)
    assert len(b) == 3 and sorted(b.holes) == [False, True, True]
    assert not b.holes[int(np.argmax([p.length() for p in b.parts]))]  # the outer contour
    percent = shape_from_svg(glyph_svg("%"), samples=80)
    assert len(percent) == 5 and sum(percent.holes) == 2
    i = shape_from_svg(glyph_svg("i"))
    assert i.holes == [False, False]
    for shape in (b, percent, i):   # outlines counter-clockwise, holes clockwise
        for part, hole in zip(shape.parts, shape.holes, strict=True):
            x, y = part.points[:, 0], part.points[:, 1]
            area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
            assert (area < 0) == hole


def test_glyph_b_to_8_pairs_outline_and_counters_by_place(glyph_svg):
    b = shape_from_svg(glyph_svg("B"), samples=80)
    eight = shape_from_svg(glyph_svg("8", reverse_contours=True), samples=80)
    res = ma.match_shapes(b.parts, eight.parts, n_samples=48)
    outline_b = b.holes.index(False)
    outline_8 = eight.holes.index(False)
    assert (outline_b, outline_8) in res.pairs
    holes = [(i, j) for i, j in res.pairs if i != outline_b]
    assert len(holes) == 2 and all(j is not None for _, j in holes)
    for i, j in holes:  # upper counter with upper counter
        others_b = [centre_y(b.parts[k]) for k, _ in holes if k != i]
        others_8 = [centre_y(eight.parts[m]) for _, m in holes if m != j]
        assert (centre_y(b.parts[i]) > others_b[0]) == (centre_y(eight.parts[j]) > others_8[0])


def test_glyph_i_to_j_pairs_stem_and_dot_listed_backwards(glyph_svg):
    i = shape_from_svg(glyph_svg("i"))
    j = shape_from_svg(glyph_svg("j", reverse_contours=True), samples=80)
    res = ma.match_shapes(i.parts, j.parts, n_samples=48)
    stem_i = int(np.argmax([p.length() for p in i.parts]))
    stem_j = int(np.argmax([p.length() for p in j.parts]))
    assert (stem_i, stem_j) in res.pairs and (1 - stem_i, 1 - stem_j) in res.pairs
