"""Animated SVG export, by structure: one SMIL ``<animate>`` of ``d`` through every frame,
evaluated here as SMIL defines it and compared with the morph at the eased time."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from web_animation import FPS, N, analytic_t, bezier_y, hands_result, linear_morph, path_points

from morph_app.animation.timing import Timing
from morph_app.cli import main
from morph_app.core.errors import InputError
from morph_app.export import export_geodesic
from morph_app.io.animated_svg import animated_svg, write_animated_svg
from morph_app.io.frame_geometry import fit_view_box

SVG = "{http://www.w3.org/2000/svg}"
SIZE = (320, 240)


class Smil:
    """The ``<animate>`` of the one morph path, parsed."""

    def __init__(self, text: str):
        root = ET.fromstring(text.encode())
        paths = root.findall(f"{SVG}path")
        assert len(paths) == 1
        self.path = paths[0]
        anims = self.path.findall(f"{SVG}animate")
        assert len(anims) == 1
        self.el = a = anims[0]
        self.root = root
        self.values = [path_points(v) for v in a.get("values").split(";")]
        self.raw_values = [v.strip() for v in a.get("values").split(";")]
        self.key_times = np.array([float(v) for v in a.get("keyTimes").split(";")])
        self.mode = a.get("calcMode")
        splines = a.get("keySplines")
        self.splines = (None if splines is None else
                        np.array([[float(v) for v in s.split()] for s in splines.split(";")]))
        assert a.get("dur").endswith("s")
        self.dur = float(a.get("dur")[:-1])

    def at(self, seconds: float) -> np.ndarray:
        """The path's vertices at ``seconds``, as SMIL interpolates (one play, frozen)."""
        tau = min(seconds / self.dur, 1.0)
        i = min(int(np.searchsorted(self.key_times, tau, side="right")) - 1,
                len(self.key_times) - 2)
        x = (tau - self.key_times[i]) / (self.key_times[i + 1] - self.key_times[i])
        y = x if self.mode == "linear" else bezier_y(*self.splines[i], x)
        return (1 - y) * self.values[i] + y * self.values[i + 1]


def test_real_morph_structure(tmp_path):
    """The hands example, eased with holds, written through the export API."""
    res = hands_result()
    schedule = Timing("ease-in-out", hold_start=2, hold_end=3).schedule(12, FPS)
    frames = res.path_at(schedule.t)
    out = tmp_path / "hands.svg"
    assert export_geodesic(frames, out, fmt="animated-svg", params=res.frame_params,
                           closed=res.closed, fps=FPS, size=SIZE, times=schedule.t,
                           loop=True) == [out]
    text = out.read_text()
    smil = Smil(text)
    assert smil.root.get("width") == str(SIZE[0]) and smil.root.get("height") == str(SIZE[1])
    assert smil.el.get("attributeName") == "d"
    assert smil.el.get("repeatCount") == "indefinite"
    assert smil.dur == pytest.approx(len(frames) / FPS)
    # every frame but those inside the holds (one 0 → 2, one 13 → 16), and the last period
    assert len(smil.values) == len(smil.key_times) == len(frames) - 1 - 2 + 1
    assert smil.key_times[0] == 0 and smil.key_times[-1] == 1
    assert np.all(np.diff(smil.key_times) > 0)
    # every value has the same commands: the browser interpolates point by point
    commands = {"".join(c for c in v if c.isalpha()) for v in smil.raw_values}
    assert commands == {"M" + "L" * (len(res.frame_params) - 1) + "Z"}
    box = fit_view_box(frames, SIZE)
    np.testing.assert_allclose(smil.values[0], box.to_pixels(frames[0]), atol=1e-3)
    np.testing.assert_allclose(smil.values[-1], box.to_pixels(frames[-1]), atol=1e-3)
    np.testing.assert_allclose(path_points(smil.path.get("d")), smil.values[0])
    assert smil.mode == "spline" and len(smil.splines) == len(smil.key_times) - 1
    assert np.all((smil.splines >= 0) & (smil.splines <= 1))
    # self-contained: no script, no link, nothing fetched
    assert "<script" not in text and "href" not in text and "url(" not in text


@pytest.mark.parametrize("kind", ["linear", "ease-in", "ease-out"])
def test_smil_plays_the_morph_at_the_eased_time(kind):
    timing = Timing(kind, hold_start=2, hold_end=1)
    frames, schedule, src, tgt = linear_morph(timing, n_frames=9)
    smil = Smil(animated_svg(frames, closed=True, size=SIZE, fps=FPS, times=schedule.t))
    assert smil.mode == ("linear" if kind == "linear" else "spline")
    assert (smil.splines is None) == (kind == "linear")
    assert smil.el.get("fill") == "freeze" and smil.el.get("repeatCount") == "1"
    box = fit_view_box(frames, SIZE)
    for f in (0.0, 1.0, 2.5, 3.25, 6.6, 9.9, 11.5, 20.0):
        t = analytic_t(timing, 9, f / FPS)
        want = box.to_pixels((1 - t) * src + t * tgt)
        np.testing.assert_allclose(smil.at(f / FPS), want, atol=2e-3, err_msg=f"frame {f}")


def test_pingpong_ends_where_it_starts():
    frames, schedule, _, _ = linear_morph(Timing(), n_frames=5)
    smil = Smil(animated_svg(frames, closed=False, fps=10.0, times=schedule.t,
                             pingpong=True, hold_end_s=0.2, loop=True))
    assert smil.dur == pytest.approx(1.2)  # 0.4 s out, 0.2 s held, 0.4 s back, 0.2 s held
    np.testing.assert_allclose(smil.values[0], smil.values[-1])
    np.testing.assert_allclose(smil.at(0.5), smil.values[4])  # on the target
    assert {"".join(c for c in v if c.isalpha()) for v in smil.raw_values} == {"M" + "L" * 47}


def test_transparent_leaves_out_the_background():
    frames, schedule, _, _ = linear_morph(Timing(), n_frames=3)
    plain = ET.fromstring(animated_svg(frames, closed=True).encode())
    clear = ET.fromstring(animated_svg(frames, closed=True, transparent=True).encode())
    assert len(plain.findall(f"{SVG}rect")) == 1 and not clear.findall(f"{SVG}rect")


def test_mistakes_are_input_errors(tmp_path):
    frames, _, _, _ = linear_morph(Timing(), n_frames=3)
    with pytest.raises(InputError, match=r"\.svg"):
        write_animated_svg(tmp_path / "m.html", frames, closed=True)
    write_animated_svg(tmp_path / "m.svg", frames, closed=True)
    with pytest.raises(InputError, match="exists"):
        write_animated_svg(tmp_path / "m.svg", frames, closed=True)
    write_animated_svg(tmp_path / "m.svg", frames, closed=True, overwrite=True)
    with pytest.raises(InputError, match=r"ending in \.svg"):
        export_geodesic(frames, tmp_path / "f", fmt="animated-svg", params=np.arange(N) / N,
                        closed=True)


def test_cli_writes_a_looping_animated_svg(tmp_path, make_curve):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    np.savetxt(a, make_curve(n=60), delimiter=",")
    np.savetxt(b, make_curve(n=70), delimiter=",")
    out = tmp_path / "m.svg"
    assert main(["match", str(a), str(b), "--samples", "40", "--frames", str(out),
                 "--format", "animated-svg", "--n-frames", "6", "--easing", "ease-in-out",
                 "--loop", "--fps", "12"]) == 0
    smil = Smil(out.read_text())
    assert smil.el.get("repeatCount") == "indefinite" and smil.mode == "spline"
    assert smil.dur == pytest.approx(6 / 12) and len(smil.values[0]) == 40
