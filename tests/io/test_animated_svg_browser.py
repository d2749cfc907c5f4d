"""The animated SVG in a real browser: headless Chromium (Debian's ``chromium``) plays it.

Skipped where Chromium is not installed. The page inlines the exported SVG unchanged and
only pauses its clock at a chosen time (``setCurrentTime``), as a seek bar would.
"""

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from scipy.spatial import cKDTree
from web_animation import FPS, analytic_t, hands_result, linear_morph, path_points

from morph_app.animation.timing import Timing
from morph_app.export import export_geodesic
from morph_app.io.animated_svg import write_animated_svg
from morph_app.io.frame_geometry import fit_view_box

CHROMIUM = shutil.which("chromium") or (
    "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None)
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium is not installed")
SIZE = (320, 240)


def _page(svg: Path, script: str) -> str:
    body = svg.read_text().split("?>", 1)[1]  # the SVG inline, as a web page embeds it
    return ('<!doctype html><html><body style="margin:0;overflow:hidden">' + body
            + f"<script>{script}</script></body></html>")


def _chromium(tmp_path: Path, html: str, *args: str) -> str:
    page = tmp_path / f"page{len(list(tmp_path.glob('page*')))}.html"
    page.write_text(html)
    run = subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
         "--force-device-scale-factor=1", f"--user-data-dir={tmp_path / 'profile'}",
         f"--window-size={SIZE[0]},{SIZE[1]}", *args, page.as_uri()],
        capture_output=True, text=True, timeout=180, check=False)
    assert run.returncode == 0, run.stderr[-2000:]
    return run.stdout


def _screenshot(tmp_path: Path, svg: Path, seconds: float) -> np.ndarray:
    shot = tmp_path / f"shot_{seconds:g}.png"
    pause = ('const s=document.querySelector("svg");s.pauseAnimations();'
             f"s.setCurrentTime({seconds});")
    _chromium(tmp_path, _page(svg, pause), f"--screenshot={shot}")
    return np.asarray(Image.open(shot).convert("L"), dtype=float)


def _near(dark: np.ndarray, outline: np.ndarray, closed: bool) -> np.ndarray:
    """Distance of each dark pixel (x, y) to the polyline ``outline``, densely sampled."""
    pts = np.vstack([outline, outline[:1]]) if closed else outline
    dense = np.vstack([np.linspace(a, b, 20, endpoint=False) for a, b in zip(pts, pts[1:],
                                                                              strict=False)])
    return cKDTree(dense).query(dark)[0]


def test_chromium_shows_source_then_target(tmp_path):
    """The hands example: a screenshot at the start shows the source outline, one at the
    end the target (dark pixels on it, and along all of it)."""
    res = hands_result()
    schedule = Timing("ease-in-out", hold_start=2, hold_end=2).schedule(10, FPS)
    frames = res.path_at(schedule.t)
    svg = tmp_path / "hands.svg"
    export_geodesic(frames, svg, fmt="animated-svg", params=res.frame_params, closed=True,
                    fps=FPS, size=SIZE, times=schedule.t)
    box = fit_view_box(frames, SIZE)
    src, tgt = box.to_pixels(frames[0]), box.to_pixels(frames[-1])
    duration = len(frames) / FPS
    for seconds, want, other in ((0.0, src, tgt), (duration, tgt, src)):
        img = _screenshot(tmp_path, svg, seconds)
        assert img.shape == (SIZE[1], SIZE[0])
        ys, xs = np.nonzero(img < 128)
        dark = np.c_[xs, ys] + 0.5
        assert len(dark) > 100
        assert np.percentile(_near(dark, want, True), 99) < 2.5
        assert np.mean(_near(dark, other, True) > 3.0) > 0.2  # not the other key
        covered = cKDTree(dark).query(want)[0]
        assert np.max(covered) < 2.5  # the whole outline is drawn


def test_chromium_interpolates_at_the_eased_time(tmp_path):
    """Chromium's animated ``d`` between frames is the morph at the eased time: the
    keySplines continue ease-in between the frames as the timing settings say."""
    timing = Timing("ease-in", hold_start=1)
    frames, schedule, src, tgt = linear_morph(timing, n_frames=7)
    svg = write_animated_svg(tmp_path / "m.svg", frames, closed=True, size=SIZE, fps=FPS,
                             times=schedule.t)
    times = [0.0, 1.5 / FPS, 2.25 / FPS, 4.6 / FPS, 6.9 / FPS]
    script = f"""
const s = document.querySelector("svg"), p = document.querySelector("path");
s.pauseAnimations();
const frame = () => new Promise(r => setTimeout(r, 100));  // the clock samples it
(async () => {{
  const out = [];
  for (const t of {json.dumps(times)}) {{
    s.setCurrentTime(t); await frame(); out.push(getComputedStyle(p).d);
  }}
  const pre = document.createElement("pre"); pre.id = "result";
  pre.textContent = JSON.stringify(out); document.body.appendChild(pre);
}})();"""
    dom = _chromium(tmp_path, _page(svg, script), "--virtual-time-budget=10000",
                    "--dump-dom")
    found = re.search(r'<pre id="result">(.*?)</pre>', dom, re.S)
    assert found, dom[-2000:]
    shapes = json.loads(found.group(1).replace("&quot;", '"'))
    box = fit_view_box(frames, SIZE)
    for seconds, d in zip(times, shapes, strict=True):
        t = analytic_t(timing, 7, seconds)
        want = box.to_pixels((1 - t) * src + t * tgt)
        got = path_points(d.removeprefix("path(").strip('")'))
        np.testing.assert_allclose(got, want, atol=0.02, err_msg=f"at {seconds} s")
