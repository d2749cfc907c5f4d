"""Issue 21 (1–3) in the app: correspondence lines at every k-th point, self-crossing
markers and the status note, stretch colouring |φ′| with its legend, and the same lines
and markers in exported frames."""

import numpy as np
import pytest

import morph_app as ma
from morph_app.core.options import SolveOptions
from morph_app.export import export_geodesic
from morph_app.gui.curves.correspondence import MorphOverlays
from morph_app.gui.curves.morph_view import MorphView
from morph_app.gui.curves.stretch import ColouringChoice
from morph_app.gui.render import render_frames
from morph_app.model.curves.document import Document
from morph_app.model.curves.frame_overlays import stretch_bin_of, stretch_colors
from morph_app.model.curves.solve import SolveOutput, SolveRequest, compute_output


def _circle(n=60, r=1.0):
    a = 2 * np.pi * np.arange(n) / n
    return np.c_[r * np.cos(a), r * np.sin(a)]


def _eight(n=60):
    a = 2 * np.pi * np.arange(n) / n
    return np.c_[np.sin(a), 0.6 * np.sin(a) * np.cos(a)]


def _crafted_output(frames):
    """A SolveOutput whose middle frames are a figure-eight between two circles."""
    src = ma.Curve(frames[0], closed=True)
    tgt = ma.Curve(frames[-1], closed=True)
    req = SolveRequest(revision=0, source=src, target=tgt, landmarks=(),
                       settings=SolveOptions())
    n = frames.shape[1]
    return SolveOutput(request_id=1, request=req, result=None, frames=frames,
                       frame_params=np.arange(n) / n, linear_frames=frames)


@pytest.fixture
def view(qtbot):
    doc = Document()
    v = MorphView(doc)
    qtbot.addWidget(v)
    v.resize(700, 500)
    v.show()
    return v


def _solved(view):
    x = np.linspace(0, 1, 60)
    a = ma.Curve(np.c_[x, 0.3 * np.sin(3 * np.pi * x)])
    b = ma.Curve(np.c_[x, 0.3 * np.sin(3 * np.pi * x ** 2)])
    view.doc.apply({"source": a, "target": b,
                    "settings": view.doc.settings.replace(n_samples=60)})
    out = compute_output(1, view.doc.solve_request(with_baseline=False))
    view.doc.set_output(out)
    return out


def _pairs_of(item):
    x, y = item.getData()
    return np.c_[x, y] if x is not None else np.zeros((0, 2))


def test_lines_join_every_kth_point_across_frames(view):
    overlays = MorphOverlays(view)
    _solved(view)
    assert len(_pairs_of(overlays.line_item)) == 0          # off by default
    overlays.step.setValue(7)
    overlays.lines.setChecked(True)
    seg = _pairs_of(overlays.line_item)
    view.set_time(0.4)
    seg = _pairs_of(overlays.line_item)
    # source → the shown frame → target, at points 0, 7, 14, …
    frames = [view.frames[0], view.current_shapes()[0], view.frames[-1]]
    expect = [p for f in range(2) for k in range(0, frames[0].shape[0], 7)
              for p in (frames[f][k], frames[f + 1][k])]
    np.testing.assert_allclose(seg, np.array(expect)[:, :2])
    assert overlays.correspondence_step == 7
    # strobe: point k of each shown shape to point k of the next
    view.strobe.setChecked(True)
    shapes = view.current_shapes()
    seg = _pairs_of(overlays.line_item)
    expect = [p for f in range(len(shapes) - 1) for k in range(0, shapes[0].shape[0], 7)
              for p in (shapes[f][k], shapes[f + 1][k])]
    np.testing.assert_allclose(seg, np.array(expect))


def test_a_crossing_in_between_gets_a_marker_and_a_note(view, qtbot):
    overlays = MorphOverlays(view)
    frames = np.stack([_circle(), _eight(), _eight(), _circle(r=2)])
    with qtbot.waitSignal(overlays.sigMessage, timeout=1000) as note:
        view.doc.set_output(_crafted_output(frames))
    assert "crosses itself" in note.args[0] and "neither key" in note.args[0]
    view.set_time(0.0)                         # the source: simple, no marker
    assert len(overlays.marker_item.data) == 0
    view.set_time(0.5)                         # the eight: one crossing, at its centre
    pts = np.c_[overlays.marker_item.data["x"], overlays.marker_item.data["y"]]
    assert len(pts) == 1
    np.testing.assert_allclose(pts[0], [0.0, 0.0], atol=1e-9)
    overlays.crossings.setChecked(False)
    assert len(overlays.marker_item.data) == 0


def test_no_crossing_no_marker(view, qtbot):
    overlays = MorphOverlays(view)
    frames = np.stack([_circle(), _circle(r=1.5), _circle(r=2)])
    view.doc.set_output(_crafted_output(frames))
    for t in (0.25, 0.5, 0.75):
        view.set_time(t)
        assert len(overlays.marker_item.data) == 0
    assert not overlays.report


def test_stretch_colours_are_the_binned_warp_slope(view):
    choice = ColouringChoice(view)
    out = _solved(view)
    assert not choice.legend.isVisible()
    choice.set_mode("stretch")
    assert choice.legend.isVisible() and view.colouring == "stretch"
    warp, p = out.result.warp, out.frame_params
    # reference: the mean of φ′ over each segment, by a fine midpoint rule on the warp
    ref = []
    for a, b in zip(p[:-1], p[1:], strict=True):
        u = np.linspace(a, b, 2001)
        ref.append(np.mean(np.diff(warp(u)) / np.diff(u)))
    ref_bins = stretch_bin_of(np.array(ref))
    seen = np.full(len(p) - 1, -1)
    assert view.segments.n_groups == len(view._bins)
    for k, (colour, segs) in enumerate(view._bins):
        assert len(set(ref_bins[segs])) == 1     # one colour per bin
        b = ref_bins[segs[0]]
        centre = 2 ** ((b + 0.5) / 15 * 4 - 2)
        np.testing.assert_allclose(colour, stretch_colors([centre])[0], atol=1e-12)
        assert view.segments.group_pen(k).color().getRgbF()[:3] == pytest.approx(
            tuple(colour[:3]), abs=1 / 255)
        seen[segs] = b
    np.testing.assert_array_equal(seen, ref_bins)
    choice.set_mode("parameter")
    assert not choice.legend.isVisible() and view.colouring == "parameter"


def _red(img):
    return (img[..., 0] > 180) & (img[..., 1] < 80) & (img[..., 2] < 80)


def test_exported_frames_show_lines_and_crossing_marks(tmp_path):
    frames = np.stack([_circle(), _eight(), _eight(), _circle(r=2)])
    params = np.arange(60) / 60
    plain = tmp_path / "plain"
    marked = tmp_path / "marked"
    export_geodesic(frames, plain, fmt="png", params=params, closed=True, size=(200, 160),
                    renderer=render_frames)
    export_geodesic(frames, marked, fmt="png", params=params, closed=True, size=(200, 160),
                    correspondence_step=6, mark_crossings=True, renderer=render_frames)
    from PIL import Image

    a = [np.asarray(Image.open(plain / f"frame_{k:04d}.png")) for k in range(4)]
    b = [np.asarray(Image.open(marked / f"frame_{k:04d}.png")) for k in range(4)]
    for k in (1, 2):  # the crossing frames carry a red mark at the centre (the crossing)
        red = _red(b[k]) & ~_red(a[k])
        ys, xs = np.nonzero(red)
        assert len(xs) > 20
        assert abs(xs.mean() - 100) < 6 and abs(ys.mean() - 80) < 6
    for k in (0, 3):  # keys: no marks, but the lines change the picture
        assert not np.any(_red(b[k]) & ~_red(a[k]))
        assert np.any(a[k] != b[k])
    with pytest.raises(ma.InputError, match="correspondence_step"):
        export_geodesic(frames, tmp_path / "x", fmt="png", params=params, closed=True,
                        correspondence_step=-1, renderer=render_frames)


def test_marker_brushes_are_kept_while_the_pairs_stay(view):
    """The markers' brushes follow the pairs' s0 alone: asked again for the same pairs the
    view hands back the very brush objects (a new brush object per marker re-rendered every
    symbol), and a changed pair keeps the brushes of the colours that stayed."""
    first = view._brushes((0.2, 0.5), False, 2)
    again = view._brushes((0.2, 0.5), False, 2)
    assert view._brush_key == ((0.2, 0.5), False)
    assert len(first) == 4 and all(a is b for a, b in zip(first, again, strict=True))
    moved = view._brushes((0.2, 0.7), False, 1)
    assert moved[0] is first[0] and moved[1] is not first[1]
