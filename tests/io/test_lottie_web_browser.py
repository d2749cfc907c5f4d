"""The Lottie export in lottie-web, the reference player, in headless Chromium.

lottie-web is not a dependency: the test runs where ``LOTTIE_WEB_JS`` names a copy of its
``build/player/lottie.min.js`` (``npm pack lottie-web``) and Chromium is installed, and is
skipped elsewhere.
"""

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from web_animation import FPS, N, analytic_t, linear_morph, path_points

from morph_app.animation.timing import Timing
from morph_app.io.frame_geometry import fit_view_box
from morph_app.io.lottie import write_lottie

CHROMIUM = shutil.which("chromium")
PLAYER = os.environ.get("LOTTIE_WEB_JS", "")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None or not Path(PLAYER).is_file(),
    reason="needs headless Chromium and LOTTIE_WEB_JS (lottie-web's lottie.min.js)")
SIZE = (320, 240)


def test_lottie_web_plays_the_morph_at_the_eased_time(tmp_path):
    timing = Timing("ease-in", hold_start=2, hold_end=1)
    frames, schedule, src, tgt = linear_morph(timing, n_frames=9)
    out = write_lottie(tmp_path / "m.json", frames, closed=True, size=SIZE, fps=FPS,
                       times=schedule.t)
    at = [0.0, 1.5, 2.5, 3.25, 6.6, 10.0, 11.0]
    page = tmp_path / "page.html"
    page.write_text(
        '<!doctype html><html><body style="margin:0"><div id="a" style="width:'
        f'{SIZE[0]}px;height:{SIZE[1]}px"></div><script>{Path(PLAYER).read_text()}</script>'
        '<script>const an = lottie.loadAnimation({container: document.getElementById("a"),'
        f' renderer: "svg", loop: false, autoplay: false, animationData: {out.read_text()}}});'
        f"const out = []; for (const f of {json.dumps(at)}) {{ an.goToAndStop(f, true);"
        ' out.push([...document.querySelectorAll("#a path")].map(p => p.getAttribute("d")));}'
        ' const pre = document.createElement("pre"); pre.id = "result";'
        " pre.textContent = JSON.stringify(out); document.body.appendChild(pre);"
        "</script></body></html>")
    run = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                          f"--user-data-dir={tmp_path / 'profile'}",
                          "--virtual-time-budget=5000", "--dump-dom", page.as_uri()],
                         capture_output=True, text=True, timeout=180, check=False)
    assert run.returncode == 0, run.stderr[-2000:]
    found = re.search(r'<pre id="result">(.*?)</pre>', run.stdout, re.S)
    assert found, run.stdout[-2000:]
    drawn = json.loads(found.group(1).replace("&quot;", '"'))
    box = fit_view_box(frames, SIZE)
    for f, paths in zip(at, drawn, strict=True):
        outline = [d for d in paths if d and d.strip()]
        assert len(outline) == 1  # one part; the background is a rect
        t = analytic_t(timing, 9, f / FPS)
        want = box.to_pixels((1 - t) * src + t * tgt)
        np.testing.assert_allclose(path_points(outline[0])[:N], want, atol=2e-3,
                                   err_msg=f"frame {f}")
