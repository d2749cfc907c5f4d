"""SVG frames carry the same faint source/target overlay as the image exports."""

import re

import numpy as np

from morph_app.export import export_geodesic
from morph_app.model import palette


def test_every_svg_frame_has_the_source_and_target_overlay(tmp_path):
    t = np.linspace(0, 1, 30)
    src = np.c_[t, np.sin(2 * np.pi * t)]
    tgt = np.c_[t, 0.5 * np.cos(2 * np.pi * t)]
    frames = np.stack([(1 - s) * src + s * tgt for s in np.linspace(0, 1, 4)])
    written = export_geodesic(frames, tmp_path / "f", fmt="svg", params=t, closed=False)
    svgs = [p for p in written if p.suffix == ".svg"]
    assert len(svgs) == 4
    hexes = ["#" + "".join(f"{round(v * 255):02x}" for v in c[:3])
             for c in (palette.SOURCE_COLOR, palette.TARGET_COLOR)]
    for path in svgs:
        text = path.read_text()
        overlays = re.findall(r'<path class="overlay"[^>]*stroke="(#[0-9a-f]{6})"[^>]*'
                              r'stroke-opacity="0.28"[^>]*d="([^"]*)"', text)
        assert [c for c, _ in overlays] == hexes
        # the overlay lies under the curve: it comes before the first segment
        assert text.index('class="overlay"') < text.index('class="segment"')
        # the source overlay has one vertex per source point
        assert overlays[0][1].count(" L ") == len(t) - 1


def test_svg_frames_carry_correspondence_lines_and_crossing_marks(tmp_path):
    from morph_app.animation.crossings import self_crossings

    # a loop that folds over itself in the middle frame only: keys simple, in-between crossing
    t = np.linspace(0, 1, 40)
    src = np.c_[t, 0.0 * t]
    mid = np.c_[np.sin(2 * np.pi * t) * 0.3 + t, 0.3 * np.sin(4 * np.pi * t)]
    frames = np.stack([src, mid, src + [0.0, 0.1]])
    assert not self_crossings(frames[0]) and not self_crossings(frames[2])
    assert self_crossings(frames[1])
    written = export_geodesic(frames, tmp_path / "f", fmt="svg", params=t, closed=False,
                              correspondence_step=10, mark_crossings=True)
    texts = [p.read_text() for p in written if p.suffix == ".svg"]
    for text in texts:
        d = re.search(r'<path class="correspondence"[^>]*d="([^"]*)"', text).group(1)
        # source -> frame -> target for points 0, 10, 20, 30: 2 segments each
        assert d.count("M ") == 2 * 4
    assert [text.count('class="crossing"') for text in texts] == \
        [0, len(self_crossings(frames[1])), 0]
