"""Geodesic export: PNG sequences, GIF, MP4, SVG frames and path data, read back."""

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from PIL import Image

import morph_app as ma
from morph_app.export import export_geodesic
from morph_app.gui.render import render_frames
from morph_app.io.encoders import gif_durations
from morph_app.io.frame_geometry import fit_view_box, landmark_points
from morph_app.model import palette

K, N = 8, 120
SIZE = (161, 121)  # odd on purpose: MP4 must pad


@pytest.fixture
def morph():
    """A circle morphing into a wavy ellipse, (K, N, 2), with its frame parameters."""
    s = np.arange(N) / N
    circle = np.c_[np.cos(2 * np.pi * s), np.sin(2 * np.pi * s)]
    ellipse = np.c_[2.5 * np.cos(2 * np.pi * s) + 1.0,
                    0.7 * np.sin(2 * np.pi * s) + 0.2 * np.sin(6 * np.pi * s)]
    t = np.linspace(0, 1, K)[:, None, None]
    return (1 - t) * circle + t * ellipse, s


def export(morph, out, fmt, **kw):
    frames, s = morph
    kw.setdefault("size", SIZE)
    kw.setdefault("renderer", render_frames)
    return export_geodesic(frames, out, fmt=fmt, params=s, closed=True, **kw)


def test_png_sequence(tmp_path, morph):
    files = export(morph, tmp_path / "png", "png", landmark_params=[0.0, 0.3], fps=12)
    pngs = sorted((tmp_path / "png").glob("frame_*.png"))
    assert [p.name for p in pngs] == [f"frame_{k:04d}.png" for k in range(K)]
    assert files[:-1] == pngs and files[-1].name == "frames.json"
    arrays = [np.asarray(Image.open(p)) for p in pngs]
    assert all(a.shape == (SIZE[1], SIZE[0], 4) for a in arrays)
    for a, b in zip(arrays, arrays[1:], strict=False):
        assert np.mean(np.any(a != b, axis=2)) > 0.001  # consecutive frames differ
    index = json.loads((tmp_path / "png" / "frames.json").read_text())
    assert index["fps"] == 12 and index["size"] == list(SIZE) and index["count"] == K
    np.testing.assert_allclose([f["t"] for f in index["frames"]], np.linspace(0, 1, K))


def test_png_shows_parameter_colours_and_landmarks(tmp_path, morph):
    frames, s = morph
    lm = [0.3]
    export_geodesic(frames, tmp_path / "png", fmt="png", params=s, closed=True,
                    landmark_params=lm, size=(400, 300), renderer=render_frames)
    box = fit_view_box(frames, (400, 300))
    bins = palette.color_bins(s, closed=True)
    k = K // 2
    img = np.asarray(Image.open(tmp_path / "png" / f"frame_{k:04d}.png")).astype(float)
    px = box.to_pixels(frames[k])
    checked = 0
    for colour, segs in bins[::4]:
        j = segs[len(segs) // 2]
        x, y = np.round(0.5 * (px[j] + px[(j + 1) % N])).astype(int)
        got = img[y, x, :3] / 255
        assert np.max(np.abs(got - colour[:3])) < 0.12, (j, got, colour)
        checked += 1
    assert checked >= 4
    # the landmark dot sits at the frame point of its source parameter on every frame
    for k in (0, K - 1):
        img = np.asarray(Image.open(tmp_path / "png" / f"frame_{k:04d}.png"))
        x, y = np.round(box.to_pixels(landmark_points(frames[k], s, lm, True))[0]).astype(int)
        assert np.all(img[y, x, :3] > 235)  # white fill of the marker


def test_transparent_png(tmp_path, morph):
    export(morph, tmp_path / "png", "png", transparent=True)
    a = np.asarray(Image.open(tmp_path / "png" / "frame_0000.png"))
    assert a[0, 0, 3] == 0 and a[..., 3].max() == 255


@pytest.mark.parametrize("fps, pingpong, hold", [(25, False, 0.0), (30, True, 0.5)])
def test_gif_frames_and_durations(tmp_path, morph, fps, pingpong, hold):
    out = tmp_path / "m.gif"
    export(morph, out, "gif", fps=fps, pingpong=pingpong, hold_end_s=hold)
    im = Image.open(out)
    n = 2 * K - 2 if pingpong else K
    assert im.n_frames == n
    durations = []
    for k in range(n):
        im.seek(k)
        durations.append(im.info["duration"])
    assert durations == gif_durations(K, fps, pingpong=pingpong, hold_end_s=hold)
    base = 10 * round(100 / fps)
    assert min(durations) == base >= 20
    assert durations[K - 1] == base + 10 * round(100 * hold)
    assert im.info.get("loop") == 0


def test_transparent_gif_does_not_smear(tmp_path, morph):
    frames, s = morph
    out = tmp_path / "t.gif"
    export_geodesic(frames, out, fmt="gif", params=s, closed=True, size=SIZE,
                    transparent=True, renderer=render_frames)
    im = Image.open(out)
    seen = []
    for k in range(K):
        im.seek(k)
        seen.append(np.asarray(im.convert("RGBA")))
    first, last = seen[1], seen[-1]
    assert first[0, 0, 3] == 0 and last[0, 0, 3] == 0
    # pixels drawn in frame 1 only (the overlays are on every frame) are transparent
    # again in the last frame: frames are disposed, not painted over each other
    ref = export_geodesic(frames, tmp_path / "ref", fmt="png", params=s, closed=True,
                          size=SIZE, transparent=True, renderer=render_frames)
    last_png = np.asarray(Image.open(ref[K - 1]))
    only_first = (first[..., 3] > 0) & (last_png[..., 3] == 0)
    assert only_first.sum() > 50
    assert np.all(last[only_first, 3] == 0)


def test_mp4_reads_back(tmp_path, morph):
    import imageio_ffmpeg

    out = tmp_path / "m.mp4"
    export(morph, out, "mp4", fps=10)
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    count = sum(1 for _ in reader)
    assert count == K
    assert tuple(meta["size"]) == (SIZE[0] + 1, SIZE[1] + 1)  # padded to even


def test_svg_frames(tmp_path, morph):
    files = export(morph, tmp_path / "svg", "svg", landmark_params=[0.1, 0.6])
    svgs = sorted((tmp_path / "svg").glob("frame_*.svg"))
    assert len(svgs) == K and files[-1].name == "frames.json"
    ns = "{http://www.w3.org/2000/svg}"
    ds = []
    for p in svgs:
        root = ET.parse(p).getroot()
        assert root.get("width") == str(SIZE[0])
        segs = [e for e in root.iter(f"{ns}path") if e.get("class") == "segment"]
        colours = {e.get("stroke") for e in segs}
        assert len(colours) >= 20  # the parametrization colour bins
        assert colours <= {palette.to_hex(c) for c, _ in palette.color_bins(morph[1], closed=True)}
        marks = [g for g in root.iter(f"{ns}g") if g.get("class") == "landmark"]
        assert [m.find(f"{ns}text").text for m in marks] == ["a", "b"]
        ds.append(" ".join(e.get("d") for e in segs))
    assert all(a != b for a, b in zip(ds, ds[1:], strict=False))


@pytest.mark.parametrize("ext", ["npy", "csv"])
def test_path_data(tmp_path, morph, make_curve, ext):
    frames = np.stack([make_curve(n=20, d=3) for _ in range(4)])
    out = tmp_path / f"path.{ext}"
    export_geodesic(frames, out, fmt=ext, params=np.arange(20) / 19, closed=False)
    if ext == "npy":
        back = np.load(out, allow_pickle=False)
    else:
        table = np.loadtxt(out, delimiter=",", skiprows=1)
        np.testing.assert_array_equal(table[:, :2], np.indices((4, 20)).reshape(2, -1).T)
        back = table[:, 2:].reshape(4, 20, 3)
    assert np.max(np.abs(back - frames)) < 1e-12


def test_existing_outputs_refused_unless_overwrite(tmp_path, morph):
    out = tmp_path / "m.gif"
    out.write_bytes(b"old")
    with pytest.raises(ma.InputError, match="exists"):
        export(morph, out, "gif")
    assert out.read_bytes() == b"old"
    export(morph, out, "gif", overwrite=True)
    assert Image.open(out).n_frames == K
    folder = tmp_path / "png"
    export(morph, folder, "png")
    with pytest.raises(ma.InputError, match="earlier frame"):
        export(morph, folder, "png")
    frames, s = morph
    export_geodesic(frames[:3], folder, fmt="png", params=s, closed=True, size=SIZE,
                    overwrite=True, renderer=render_frames)
    assert len(list(folder.glob("frame_*.png"))) == 3  # no stale frames left


@pytest.mark.parametrize("kw, words", [
    ({"fmt": "webm"}, "unknown export format"),
    ({"fps": 0}, "fps"),
    ({"size": (8, 100)}, "size"),
    ({"frames": np.zeros((0, N, 2))}, "no frames"),
    ({"frames": np.zeros((3, N, 3))}, "2-D"),
    ({"params": np.linspace(1, 0, N)}, "params"),
    ({"landmark_params": [1.5]}, "landmark"),
])
def test_bad_arguments_write_nothing(tmp_path, morph, kw, words):
    frames, s = morph
    args = {"frames": frames, "fmt": "png", "params": s, **kw}
    with pytest.raises(ma.InputError, match=words):
        export_geodesic(args.pop("frames"), tmp_path / "out", closed=True,
                        renderer=render_frames, **args)
    assert not (tmp_path / "out").exists()


def test_label_names():
    assert [palette.label_for(i) for i in (0, 1, 25, 26, 27, 51, 52)] == \
        ["a", "b", "z", "aa", "ab", "az", "ba"]


def test_parameter_colours_wrap_for_closed_curves():
    c = palette.parameter_colors([0.0, 1e-9, 0.5, 1.0 - 1e-9, 1.0], closed=True)
    assert np.max(np.abs(c[0] - c[-1])) < 1e-9 and np.max(np.abs(c[1] - c[3])) < 1e-6
    assert np.max(np.abs(c[0] - c[2])) > 0.2
    o = palette.parameter_colors([0.0, 1.0], closed=False)
    assert np.max(np.abs(o[0] - o[1])) > 0.1  # open ends are told apart


def test_real_match_path(tmp_path, make_curve):
    src = ma.Curve(make_curve(n=60))
    tgt = ma.Curve(make_curve(n=70))
    res = ma.match(src, tgt, n_samples=40)
    frames = res.path(8)
    files = export_geodesic(frames, tmp_path / "real.gif", fmt="gif", params=res.frame_params,
                            closed=res.closed, size=(120, 90), renderer=render_frames)
    assert Image.open(files[0]).n_frames == 8


@pytest.mark.parametrize("fmt", ["png", "gif", "mp4"])
def test_an_image_export_without_a_renderer_writes_nothing(tmp_path, morph, fmt):
    frames, s = morph
    out = tmp_path / ("png" if fmt == "png" else f"m.{fmt}")
    with pytest.raises(ma.InputError, match="renderer"):
        export_geodesic(frames, out, fmt=fmt, params=s, closed=True, size=SIZE)
    assert not out.exists()


def test_the_export_orchestration_loads_no_qt():
    import subprocess
    import sys

    code = ("import sys, morph_app.export; "
            "print(sorted(m for m in sys.modules if m.startswith(('PySide6', 'pyqtgraph', "
            "'morph_app.gui'))))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert res.stdout.strip() == "[]", res.stderr
