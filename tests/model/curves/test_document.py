"""The app's model (document, edits, mouse interactions, stroke, crossings) without Qt."""


import numpy as np
import pytest
from fake_canvas import FakeCanvas, line

from morph_app import Curve, InputError, SolveOptions
from morph_app.model.curves import edits
from morph_app.model.curves.document import (
    Document,
    LandmarkPair,
    settings_from_project,
    settings_to_project,
)
from morph_app.model.curves.mouse import MouseDispatcher, MouseEvent
from morph_app.model.curves.stroke import stroke_to_curve
from morph_app.model.palette import label_for


def test_the_model_imports_no_qt():
    """In a fresh interpreter: importing every model module loads no Qt at all."""
    import subprocess
    import sys

    code = ("import sys, pkgutil, importlib, morph_app.model as m; "
            "[importlib.import_module('morph_app.model.' + i.name) "
            "for i in pkgutil.iter_modules(m.__path__)]; "
            "bad = [k for k in sys.modules if k.split('.')[0] in "
            "('PySide6', 'pyqtgraph', 'superqt') or k.startswith('morph_app.gui')]; "
            "print(bad); sys.exit(1 if bad else 0)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr


def test_apply_emits_once_per_changed_field_and_returns_old_values():
    doc = Document()
    seen = []
    doc.events.source.connect(lambda v: seen.append(("source", v)))
    doc.events.landmarks.connect(lambda v: seen.append(("landmarks", v)))
    doc.events.changed.connect(lambda names: seen.append(("changed", names)))
    c = line()
    old = doc.apply({"source": c, "landmarks": (LandmarkPair(0.5),)})
    assert old == {"source": None, "landmarks": ()}
    assert seen == [("source", c), ("landmarks", (LandmarkPair(0.5),)),
                    ("changed", {"source", "landmarks"})]
    rev = doc.revision
    doc.apply({"source": c})  # no change: no event, no revision bump
    assert len(seen) == 3 and doc.revision == rev


def test_apply_rejects_out_of_range_landmarks():
    doc = Document()
    with pytest.raises(InputError, match="outside"):
        doc.apply({"landmarks": (LandmarkPair(1.5),)})
    assert doc.landmarks == ()


def test_settings_are_solve_options_and_round_trip_through_a_project():
    doc = Document()
    assert isinstance(doc.settings, SolveOptions)
    with pytest.raises(InputError, match="unknown method"):
        edits.change_settings(doc, method="magic")
    with pytest.raises(InputError, match="lam must be a finite number >= 0"):
        edits.change_settings(doc, lam=-1.0)
    # the bounds are SolveOptions' (the same words as match)
    with pytest.raises(InputError, match="n_samples must be between 4 and"):
        edits.change_settings(doc, n_samples=3)
    s = SolveOptions(method="gradient", lam=3.5, n_samples=90, rotation=False)
    assert settings_from_project(settings_to_project(s)) == s
    assert "auto_solve" not in settings_to_project(s)
    with pytest.raises(InputError, match="n_samples"):
        settings_from_project({"n_samples": "many"})
    assert settings_from_project({"rotation": None}).rotation is None
    assert settings_from_project({"future_key": 1, "lam": 2}).lam == 2.0
    # auto-solve is the app's preference beside the options, changed by the same edit
    ed = edits.change_settings(doc, auto_solve=False, lam=1.0)
    doc.apply(ed.changes)
    assert doc.auto_solve is False and doc.settings.lam == 1.0


def test_solve_request_needs_two_compatible_curves_and_passes_matched_pairs_only():
    doc = Document()
    with pytest.raises(InputError, match="source and a target"):
        doc.solve_request()
    doc.apply({"source": line(), "target": Curve([[0, 0], [1, 0], [1, 1]], closed=True)})
    with pytest.raises(InputError, match="both open or both closed"):
        doc.solve_request()
    doc.apply({"target": line(1.0), "landmarks": (LandmarkPair(0.2, 0.3), LandmarkPair(0.6))})
    req = doc.solve_request()
    assert req.landmarks == ((0.2, 0.3),)
    assert req.revision == doc.revision


def test_unmatched_partner_is_predicted_by_the_warp():
    from morph_app import Warp
    from morph_app.model.curves.solve import SolveOutput

    class Res:
        warp = Warp([0, 0.5, 1], [0, 0.8, 1])
        reversed = False

    doc = Document()
    doc.apply({"source": line(), "target": line(1.0), "landmarks": (LandmarkPair(0.25),)})
    assert doc.pair_params(0) == (0.25, 0.25)  # no result yet: identity
    req = doc.solve_request()
    frames = np.zeros((2, 3, 2))
    doc.set_output(SolveOutput(1, req, Res(), frames, np.zeros(3), frames))
    assert doc.pair_params(0) == pytest.approx((0.25, 0.4))


def _core_refusal(pairs, closed):
    """What ``match`` says about ``pairs`` as hard landmarks (None: it accepts them)."""
    import morph_app as ma

    t = np.linspace(0, 1, 40, endpoint=not closed)
    pts = np.c_[np.cos(2 * np.pi * t), np.sin(2 * np.pi * t)] if closed else np.c_[t, t * t]
    c = ma.Curve(pts, closed=closed)
    try:
        ma.match(c, c, landmarks=pairs, landmark_mode="hard", n_samples=20, neighborhood=3)
    except InputError as exc:
        return str(exc)
    return None


@pytest.mark.parametrize("pairs, closed, flagged", [
    ([(0.2, 0.2), (0.5, 0.6), (0.8, 0.9)], False, set()),
    ([(0.2, 0.7), (0.5, 0.3), (0.8, 0.9)], False, {0, 1}),
    ([(0.2, 0.5), (0.2, 0.6)], False, {0, 1}),  # one source point, two targets
    ([(0.3, 0.5), (0.6, 0.5)], False, {0, 1}),  # two source points, one target
    # closed: a cyclic shift of the target order is no crossing, across the seam too
    ([(0.1, 0.6), (0.4, 0.9), (0.7, 0.2)], True, set()),
    ([(0.1, 0.3), (0.5, 0.6), (0.9, 0.1)], True, set()),
    ([(0.9, 0.1), (0.1, 0.3)], True, set()),
    # three pairs out of cyclic order: any one could move, so all three are flagged
    ([(0.1, 0.3), (0.5, 0.1), (0.9, 0.6)], True, {0, 1, 2}),
    ([(0.1, 0.6), (0.4, 0.2), (0.7, 0.9)], True, {0, 1, 2}),
    # one pair dragged past two others: it alone is to move, not the pairs it crosses
    ([(0.1, 0.5), (0.2, 0.6), (0.3, 0.7), (0.4, 0.55), (0.5, 0.8)], False, {3}),
    ([(0.1, 0.35), (0.2, 0.2), (0.3, 0.3), (0.6, 0.7), (0.8, 0.9)], True, {0}),
])
def test_the_app_flags_exactly_what_the_core_refuses_in_its_words(pairs, closed, flagged):
    doc = Document()
    t = np.linspace(0, 1, 30, endpoint=not closed)
    c = Curve(np.c_[np.cos(2 * np.pi * t), np.sin(2 * np.pi * t)] if closed else np.c_[t, t],
              closed=closed)
    doc.apply({"source": c, "target": c,
               "landmarks": tuple(LandmarkPair(a, b) for a, b in pairs)})
    found = doc.crossings()
    assert doc.crossing() == flagged
    refusal = _core_refusal(pairs, closed)
    assert (refusal is None) == (not flagged)
    assert found.message == refusal


def test_unmatched_pairs_are_not_checked_for_crossings():
    doc = Document()
    doc.apply({"source": line(), "target": line(1.0),
               "landmarks": (LandmarkPair(0.2, 0.5), LandmarkPair(0.2), LandmarkPair(0.4, 0.1))})
    found = doc.crossings()
    assert found.indices == {0, 2} and found.pairs == ((0, 2),)
    assert "pairs 1 and 2" in found.message  # numbered among the matched pairs, as solved


def test_stroke_to_curve_is_uniform_in_arc_length_and_smooths():
    rng = np.random.default_rng(3)
    t = np.linspace(0, 1, 300) ** 2  # very uneven spacing
    pts = np.stack([np.cos(2 * np.pi * t), np.sin(2 * np.pi * t)], axis=1)
    c = stroke_to_curve(pts[:-1], closed=True, n=64, smoothing=0.0)
    seg = c.segment_lengths()
    assert len(c) == 64 and c.closed
    assert np.max(np.abs(seg - seg.mean())) < 1e-3 * seg.mean()
    noisy = np.stack([np.linspace(0, 1, 400), 0.02 * rng.normal(size=400)], axis=1)
    rough = stroke_to_curve(noisy, closed=False, n=100, smoothing=0.0)
    smooth = stroke_to_curve(noisy, closed=False, n=100, smoothing=0.02)
    assert smooth.length() < 0.6 * rough.length()
    assert np.allclose(smooth.points[0], noisy[0]) and np.allclose(smooth.points[-1], noisy[-1])
    with pytest.raises(InputError):
        stroke_to_curve([[0, 0], [0, 0]], closed=False, n=10)


def test_reverse_and_set_start_carry_landmarks():
    doc = Document()
    circ = Curve(np.stack([np.cos(np.linspace(0, 2 * np.pi, 40, endpoint=False)),
                           np.sin(np.linspace(0, 2 * np.pi, 40, endpoint=False))], 1), closed=True)
    doc.apply({"source": circ, "target": circ, "landmarks": (LandmarkPair(0.25, 0.5),)})
    p_before = doc.source.sample([0.25])[0]
    doc.apply(edits.set_start(doc, "source", 0.1).changes)
    assert doc.landmarks[0].s0 == pytest.approx(0.15)
    assert np.allclose(doc.source.sample([doc.landmarks[0].s0])[0], p_before)
    q_before = doc.target.sample([0.5])[0]
    doc.apply(edits.reverse_curve(doc, "target").changes)
    assert doc.landmarks[0].s1 == pytest.approx(0.5)
    assert np.allclose(doc.target.sample([doc.landmarks[0].s1])[0], q_before)
    with pytest.raises(InputError, match="open"):
        doc.apply({"source": line()})
        edits.set_start(doc, "source", 0.3)


def test_label_for():
    assert [label_for(i) for i in (0, 1, 25, 26, 27)] == ["a", "b", "z", "aa", "ab"]


# -- mouse interactions with fake events ---------------------------------------------------
def drag(disp, points):
    disp.press(MouseEvent("press", points[0]))
    for p in points[1:]:
        disp.move(MouseEvent("move", p))
    disp.release(MouseEvent("release", points[-1]))


def test_freehand_draw_makes_a_resampled_curve():
    doc = Document()
    ctx = FakeCanvas(doc)
    ctx.tool = "draw"
    xs = np.linspace(0, 1, 30)
    drag(MouseDispatcher(ctx), [(x, x**2) for x in xs])
    assert doc.source is not None and len(doc.source) == 80 and not doc.source.closed
    assert np.allclose(doc.source.points[:, 1], doc.source.points[:, 0] ** 2, atol=2e-3)
    assert ctx.previews[-1] is None  # the preview is cleared at the release


def test_add_landmark_then_drag_target_marker_matches_it_in_one_edit_key():
    doc = Document()
    doc.apply({"source": line(0.0), "target": line(1.0)})
    ctx = FakeCanvas(doc)
    ctx.tool = "landmark"
    disp = MouseDispatcher(ctx)
    drag(disp, [(0.3, 0.01), (0.35, 0.0), (0.4, 0.0)])
    assert len(doc.landmarks) == 1 and not doc.landmarks[0].matched
    assert doc.landmarks[0].s0 == pytest.approx(0.4)
    assert len({e.merge_key for e in ctx.pushed}) == 1  # add + slide = one undo step
    ctx.tool = "edit"
    ctx.pushed.clear()
    drag(disp, [(0.4, 1.0), (0.5, 1.02), (0.7, 1.0)])  # the predicted partner sits at 0.4
    assert doc.landmarks[0].matched and doc.landmarks[0].s1 == pytest.approx(0.7)
    assert len(ctx.pushed) == 2 and len({e.merge_key for e in ctx.pushed}) == 1
    ctx.tool = "landmark"
    disp.press(MouseEvent("press", (0.5, 0.5)))  # off the curve: a message, not a pair
    assert len(doc.landmarks) == 1 and "click on the source" in ctx.reports[-1]


def test_rotate_and_move_drags_transform_from_the_press_state():
    doc = Document()
    sq = Curve([[0, 0], [1, 0], [1, 1], [0, 1]], closed=True)
    doc.apply({"source": sq})
    ctx = FakeCanvas(doc)
    ctx.tool = "rotate"
    ctx.pick_radius = 0.2
    c = sq.centroid()
    drag(MouseDispatcher(ctx), [(1.0, 0.5), (c[0] + 0.3, c[1] + 0.3), (0.5, 1.0)])  # 90 degrees
    expected = (sq.points - c) @ np.array([[0, -1], [1, 0]]).T + c
    assert np.max(np.abs(doc.source.points - expected)) < 1e-12
    ctx.tool = "move"
    drag(MouseDispatcher(ctx), [(0.5, 1.0), (0.7, 1.0), (0.5, 2.0)])
    assert np.max(np.abs(doc.source.points - (expected + [0, 1]))) < 1e-12


def test_polyline_clicks_close_on_first_point():
    doc = Document()
    ctx = FakeCanvas(doc)
    ctx.tool = "polyline"
    ctx.role = "target"
    disp = MouseDispatcher(ctx)
    for p in [(0, 0), (1, 0), (1, 1), (0, 1), (0.01, 0.01)]:
        disp.press(MouseEvent("press", p))
        disp.release(MouseEvent("release", p))
    assert doc.target is not None and doc.target.closed and len(doc.target) == 80
    assert doc.target.length() == pytest.approx(4.0, rel=1e-3)


def test_closing_and_opening_gives_the_curve_back_and_landmarks_stay_put():
    doc = Document()
    x = np.linspace(0, 1, 60)
    wave = Curve(np.stack([x, np.sin(3 * np.pi * x)], axis=1))
    doc.apply({"source": wave, "target": line(), "landmarks": (LandmarkPair(0.5, 0.4),)})
    before = doc.source.sample([0.5])[0]
    doc.apply(edits.set_closed(doc, "source", True).changes)
    assert doc.source.closed
    np.testing.assert_allclose(doc.source.sample([doc.landmarks[0].s0])[0], before, atol=1e-12)
    doc.apply(edits.set_closed(doc, "source", False).changes)
    assert not doc.source.closed
    np.testing.assert_allclose(doc.source.points, wave.points)
    assert doc.landmarks[0].s0 == pytest.approx(0.5)
