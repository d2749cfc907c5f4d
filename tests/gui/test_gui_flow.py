"""The app driven as a user would: draw, place and drag landmarks, solve, undo, cancel."""

import numpy as np
import pytest
from app_driver import SOLVE_MS, load_pair, mouse, settle, to_data
from PySide6.QtCore import QEvent, QPoint, Qt

import morph_app as ma
from morph_app.model.curves import edits
from morph_app.model.curves.mouse import MouseEvent


def test_draw_a_curve_with_real_mouse_events(window, qtbot):
    canvas = window.canvas
    canvas.set_tool("draw")
    canvas.smooth_spin.setValue(0.0)
    canvas.points_spin.setValue(64)
    canvas.view_box.setRange(xRange=(0, 1), yRange=(-0.5, 0.5), padding=0)
    qtbot.wait(20)
    vp = canvas.plot.viewport()
    pixels = [QPoint(120 + 12 * k, 330 - 5 * k) for k in range(25)]
    # data coordinates of the pixels now: the first curve makes the canvas zoom to it
    a, b = to_data(canvas, pixels[0]), to_data(canvas, pixels[-1])
    px = float(np.linalg.norm(to_data(canvas, QPoint(1, 0)) - to_data(canvas, QPoint(0, 0))))
    mouse(vp, QEvent.Type.MouseButtonPress, pixels[0], Qt.MouseButton.LeftButton)
    for p in pixels[1:]:
        qtbot.wait(20)  # pyqtgraph's scene drops moves faster than its rate limit
        mouse(vp, QEvent.Type.MouseMove, p, Qt.MouseButton.LeftButton)
    mouse(vp, QEvent.Type.MouseButtonRelease, pixels[-1], Qt.MouseButton.NoButton)
    src = window.doc.source
    assert src is not None and len(src) == 64 and not src.closed
    # every point lies on the drawn straight stroke, from its first to its last pixel
    d = b - a
    normal = np.array([-d[1], d[0]]) / np.linalg.norm(d)
    assert np.max(np.abs((src.points - a) @ normal)) < px
    # the stroke starts where the press was (within the drag threshold of a few pixels)
    assert np.linalg.norm(src.points[0] - a) < 8 * px
    assert np.linalg.norm(src.points[-1] - b) < 2 * px
    seg = src.segment_lengths()
    assert np.max(np.abs(seg - seg.mean())) < 1e-6 * seg.mean() + 1e-9  # uniform arc length
    window.undo_stack.undo()
    assert window.doc.source is None


def test_landmark_add_drag_solve_and_morph_view(window, qtbot, curves):
    src, tgt = curves
    load_pair(qtbot, window, src, tgt, lam=1000.0)
    canvas = window.canvas
    disp = canvas.dispatcher
    canvas.set_tool("landmark")
    s0 = 0.5
    p = src.sample([s0])[0]
    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        disp.press(MouseEvent("press", tuple(p)))
        disp.release(MouseEvent("release", tuple(p)))
    settle(qtbot, window)
    assert len(window.doc.landmarks) == 1 and not window.doc.landmarks[0].matched
    predicted = window.doc.pair_params(0)[1]
    assert predicted == pytest.approx(float(window.doc.output.result.warp(s0)), abs=1e-9)

    # drag the partner marker along the target to 0.8 (several moves, one undo step)
    canvas.set_tool("edit")
    start = tgt.sample([predicted])[0]
    n_before = window.undo_stack.count()
    disp.press(MouseEvent("press", tuple(start)))
    for s in np.linspace(predicted, 0.8, 6)[1:]:
        disp.move(MouseEvent("move", tuple(tgt.sample([s])[0])))
        qtbot.wait(5)
    disp.release(MouseEvent("release", tuple(tgt.sample([0.8])[0])))
    assert window.undo_stack.count() == n_before + 1
    pair = window.doc.landmarks[0]
    assert pair.matched and pair.s1 == pytest.approx(0.8, abs=0.01)
    window.solve()
    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        pass
    settle(qtbot, window)
    out = window.doc.output
    assert out.request.landmarks == ((pair.s0, pair.s1),)
    # the landmark is honoured (λ large): φ(s0) ≈ s1
    assert abs(float(out.result.warp(pair.s0)) - pair.s1) < 0.03
    # and the energy is the one the core reports for this warp
    ref = ma.match(src, tgt, landmarks=[(pair.s0, pair.s1)], lam=1000.0, n_samples=60)
    assert out.result.energy == pytest.approx(ref.energy, rel=1e-9)

    # the morph view draws the frame at t: check the data handed to setData
    view = window.morph_view
    view.strobe.setChecked(False)
    view.set_time(0.5)
    k = (len(out.frames) - 1) // 2
    shape = out.frames[k] if (len(out.frames) - 1) % 2 == 0 else None
    if shape is None:
        u = 0.5 * (len(out.frames) - 1) - np.floor(0.5 * (len(out.frames) - 1))
        shape = (1 - u) * out.frames[k] + u * out.frames[k + 1]
    drawn = []
    assert view.segments.n_groups == len(view._bins)
    for k, (_col, segs) in enumerate(view._bins):
        x, y = view.segments.group_data(k)
        assert len(x) == 2 * len(segs)
        drawn.append(np.stack([x, y], axis=1))
        assert np.max(np.abs(drawn[-1][0::2] - shape[segs])) < 1e-12
        assert np.max(np.abs(drawn[-1][1::2] - shape[segs + 1])) < 1e-12
    n_segs = sum(len(d) for d in drawn) // 2
    assert n_segs == len(out.frame_params) - 1  # every segment of the open curve once
    # frame 0 of the geodesic is the source itself
    assert np.max(np.abs(out.frames[0] - src.sample(out.frame_params))) < 1e-9

    # undo the drag: the pair is unmatched again; redo restores it
    window.undo_stack.undo()
    assert not window.doc.landmarks[0].matched
    window.undo_stack.redo()
    assert window.doc.landmarks[0].s1 == pytest.approx(pair.s1)


def test_cancel_a_running_gradient_descent(window, qtbot, curves):
    src, tgt = curves
    load_pair(qtbot, window, src, tgt)
    window.push(edits.change_settings(window.doc, auto_solve=False))
    import time

    def slow_match(*args, callback=None, **kw):
        # the real solver, with a slow progress hook so the solve is surely still running
        def cb(step, energy):
            time.sleep(0.01)
            if callback is not None:
                callback(step, energy)
        return ma.match(*args, callback=cb, **kw)

    window.controller.solve_fn = slow_match
    window.push(edits.change_settings(window.doc, method="gradient", max_iter=5000,
                                      tol=1e-14))
    old = window.doc.output
    progress = []
    window.controller.sigProgress.connect(lambda r, s, e: progress.append(s))
    window.solve()
    # the descent reports steps of the full problem only, after its coarse levels (which
    # take seconds on a busy machine): cancel once the solve runs, steps or not
    qtbot.waitUntil(lambda: window.controller.busy, timeout=SOLVE_MS)
    qtbot.wait(300)
    assert window.controller.busy and window.solver_panel.cancel_btn.isEnabled()
    with qtbot.waitSignal(window.controller.sigCancelled, timeout=SOLVE_MS):
        window.solver_panel.cancel_btn.click()
    settle(qtbot, window)
    assert window.doc.output is old  # nothing from the cancelled solve is shown
    # Cancel greys out once no solve follows (a drag's previews keep it as it is)
    qtbot.waitUntil(lambda: not window.solver_panel.cancel_btn.isEnabled(), timeout=2000)
    assert window.convergence.steps == sorted(window.convergence.steps)


def test_two_quick_requests_only_the_last_is_shown(window, qtbot, curves):
    src, tgt = curves
    load_pair(qtbot, window, src, tgt)
    window.push(edits.change_settings(window.doc, auto_solve=False))
    window.push(edits.add_landmark(window.doc, 0.5, 0.7))
    shown = []
    window.controller.sigResult.connect(shown.append)
    c = window.controller
    r1 = c.submit(window.doc.solve_request())
    window.push(edits.change_settings(window.doc, lam=50.0))
    r2 = c.submit(window.doc.solve_request())
    settle(qtbot, window)
    assert [o.request_id for o in shown] == [r2] and r1 < r2
    assert window.doc.output.request.settings.lam == 50.0


def test_dragging_keeps_results_coming_and_ends_on_the_final_state(window, qtbot, curves):
    src, tgt = curves
    load_pair(qtbot, window, src, tgt, lam=100.0, n_samples=120)
    assert window.controller.preview_samples < 120
    window.push(edits.add_landmark(window.doc, 0.5, 0.5))
    settle(qtbot, window)
    shown = []
    window.controller.sigResult.connect(shown.append)
    disp = window.canvas.dispatcher
    window.canvas.set_tool("edit")
    disp.press(MouseEvent("press", tuple(tgt.sample([0.5])[0])))
    for s in np.linspace(0.5, 0.75, 25):
        disp.move(MouseEvent("move", tuple(tgt.sample([s])[0])))
        qtbot.wait(8)
    disp.release(MouseEvent("release", tuple(tgt.sample([0.75])[0])))
    settle(qtbot, window)
    ids = [o.request_id for o in shown]
    assert len(ids) >= 2 and ids == sorted(ids)
    # results during the drag were coarse previews; the release re-solved on the full grid
    assert any(o.request.settings.n_samples == window.controller.preview_samples
               for o in shown[:-1])
    final = window.doc.output
    assert final is shown[-1] and final.request.settings.n_samples == 120
    assert final.request.landmarks == ((0.5, window.doc.landmarks[0].s1),)
    assert final.baseline_frames is not None


def test_close_during_a_solve_stops_the_thread(qtbot, curves, bare_window):
    from morph_app.gui.common.jobs import live_jobs

    win = bare_window
    src, tgt = curves
    win.push(edits.change_settings(win.doc, auto_solve=False, method="gradient",
                                   max_iter=100000, tol=1e-15, n_samples=150))
    win.push(edits.set_curve(win.doc, "source", src))
    win.push(edits.set_curve(win.doc, "target", tgt))
    win.solve()
    assert live_jobs()
    win.close()
    assert not live_jobs()  # cancelled and joined by the close


def test_unsaved_changes_are_asked_about_on_close(window, qtbot, curves):
    src, _ = curves
    window.push(edits.set_curve(window.doc, "source", src))
    asked = []
    window.ask_unsaved = lambda: asked.append(1) or "cancel"
    window.close()
    assert asked and window.isVisible()  # cancelled: still open
    window.ask_unsaved = lambda: "discard"


def test_motion_mode_hides_the_curve_docks_and_curves_mode_restores_them(window):
    if window.motion_panel is None:
        pytest.skip("no motion panel")
    assert window.docks["Solver"].isVisible()
    window.tabs.setCurrentWidget(window.motion_panel)
    assert not any(d.isVisible() for d in window.docks.values())
    window.tabs.setCurrentIndex(0)
    assert all(d.isVisible() for d in window.docks.values())


def test_landmark_free_comparison_is_solved_once_while_landmarks_change():
    import morph_app as ma
    from morph_app.model.curves.document import Document, LandmarkPair
    from morph_app.model.curves.solve import ComparisonCache, compute_output

    calls = []

    def counting(*args, **kwargs):
        calls.append(kwargs["options"].lam)
        return ma.match(*args, **kwargs)

    x = np.linspace(0, 1, 60)
    doc = Document()
    doc.apply({"source": ma.Curve(np.c_[x, np.sin(3 * np.pi * x)]),
               "target": ma.Curve(np.c_[x, np.sin(2 * np.pi * x)])})
    doc.apply({"settings": doc.settings.replace(lam=5.0, n_samples=60)})
    cache = ComparisonCache()
    for s1 in (0.4, 0.5, 0.6):
        doc.apply({"landmarks": (LandmarkPair(0.5, s1),)})
        out = compute_output(1, doc.solve_request(with_baseline=True), solve_fn=counting,
                             cache=cache)
        assert out.baseline_result.landmark_energy == 0.0
    assert calls.count(0.0) == 1 and calls.count(5.0) == 3
