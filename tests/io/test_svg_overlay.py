"""SVG frames carry the same faint source/target overlay as the image exports."""

import re

import numpy as np

from morph_app.gui.export import export_geodesic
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
