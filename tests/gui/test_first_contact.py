"""What a new user meets in the first ten minutes (issue 14), driven by events offscreen."""

import numpy as np
import pyqtgraph as pg
import pytest
from app_driver import SOLVE_MS, click, load_pair, mouse, settle, to_data, to_pixel
from PySide6.QtCore import QEvent, QPoint, QPointF, QSettings, Qt
from PySide6.QtGui import QKeySequence
from PySide6.QtWidgets import QCheckBox, QDoubleSpinBox, QWidgetAction

from morph_app import Curve
from morph_app.core.options import Method
from morph_app.gui.curves.canvas import EMPTY_BOX
from morph_app.model.curves import edits
from morph_app.model.curves.document import LandmarkPair


# -- 1: the first stroke on an empty canvas keeps its shape ------------------------------
def test_the_first_stroke_on_an_empty_canvas_keeps_its_shape(window, qtbot):
    canvas = window.canvas
    canvas.set_tool("draw")
    canvas.smooth_spin.setValue(0.0)
    canvas.points_spin.setValue(100)
    qtbot.wait(20)
    vp = canvas.plot.viewport()
    before = canvas.view_box.viewRange()
    # a circle of 70 pixels radius in the middle of the view, drawn with real events
    c = QPoint(vp.width() // 2, vp.height() // 2)
    angles = np.linspace(0, 2 * np.pi, 41)
    pixels = [QPoint(c.x() + round(70 * np.cos(a)), c.y() + round(70 * np.sin(a)))
              for a in angles]
    expected = np.array([to_data(canvas, p) for p in pixels])  # before any event
    ranges = []
    mouse(vp, QEvent.Type.MouseButtonPress, pixels[0], Qt.MouseButton.LeftButton)
    for p in pixels[1:]:
        qtbot.wait(20)  # pyqtgraph's scene drops moves faster than its rate limit
        mouse(vp, QEvent.Type.MouseMove, p, Qt.MouseButton.LeftButton)
        ranges.append(canvas.view_box.viewRange())
    mouse(vp, QEvent.Type.MouseButtonRelease, pixels[-1], Qt.MouseButton.NoButton)
    qtbot.wait(20)
    assert not any(canvas.view_box.autoRangeEnabled())  # nothing re-zooms by itself
    assert not canvas.plot.getPlotItem().autoBtn.isVisible()
    for r in [*ranges, canvas.view_box.viewRange()]:  # the view never moved
        np.testing.assert_allclose(r, before, rtol=0, atol=1e-12)
    src = window.doc.source
    assert src is not None and len(src) == 100
    centre = expected[:-1].mean(axis=0)
    radius = np.linalg.norm(expected[0] - centre)
    px = float(np.linalg.norm(to_data(canvas, QPoint(1, 0)) - to_data(canvas, QPoint(0, 0))))
    # every point on the drawn circle (a 40-gon), to within a few pixels
    d = np.abs(np.linalg.norm(src.points - centre, axis=1) - radius)
    assert np.max(d) < 4 * px
    # and it goes all the way round: no self-intersecting squiggle
    ang = np.unwrap(np.arctan2(*(src.points - centre).T[::-1]))
    step = np.diff(ang) * np.sign(ang[-1] - ang[0])  # data y points up: either way round
    assert abs(ang[-1] - ang[0]) > 1.8 * np.pi and np.all(step > 0)


def test_an_empty_canvas_opens_on_the_default_box_and_fit_returns_to_it(window, qtbot,
                                                                         curves):
    vb = window.canvas.view_box

    def contains_box():
        (x0, x1), (y0, y1) = vb.viewRange()
        (a0, a1), (b0, b1) = EMPTY_BOX
        return x0 <= a0 + 1e-9 and x1 >= a1 - 1e-9 and y0 <= b0 + 1e-9 and y1 >= b1 - 1e-9

    assert contains_box()
    vb.setRange(xRange=(10, 10.05), yRange=(10, 10.05), padding=0)
    window.canvas.fit_view()  # F on an empty canvas: back to the default box
    assert contains_box()
    load_pair(qtbot, window, *curves)
    window.undo_stack.undo()
    window.undo_stack.undo()
    window.canvas.fit_view()
    assert contains_box()


# -- 3: File > New, Help ---------------------------------------------------------------
def test_file_new_asks_about_unsaved_changes_and_empties_the_document(window, qtbot, curves):
    assert window.menus.new.shortcut() == QKeySequence(QKeySequence.StandardKey.New)
    load_pair(qtbot, window, *curves)
    window.push(edits.add_landmark(window.doc, 0.5))
    asked = []
    window.ask_unsaved = lambda: asked.append(1) or "cancel"
    window.menus.new.trigger()
    assert asked and window.doc.source is not None  # cancelled: nothing lost
    window.ask_unsaved = lambda: "discard"
    window.menus.new.trigger()
    d = window.doc
    assert d.source is None and d.target is None and d.landmarks == () and d.output is None
    assert not window.modified and window.undo_stack.count() == 0
    assert window.canvas.tool == "draw"
    assert window.morph_view.output is None


def test_help_has_getting_started_with_a_picture_and_about(window, qtbot):
    from morph_app.gui.help import PICTURE, show_about, show_getting_started

    texts = [a.text().replace("&", "") for a in window.menuBar().actions()[-1].menu().actions()]
    assert any("Getting started" in t for t in texts) and any("About" in t for t in texts)
    dlg = show_getting_started(window)
    assert PICTURE.is_file() and dlg.has_picture
    assert "File ▸ New" in dlg.text.text() and "Landmark" in dlg.text.text()
    dlg.close()
    box = show_about(window)
    import morph_app

    assert morph_app.__version__ in box.text()
    box.close()


# -- 4: every control reachable at 1280 x 800 ------------------------------------------
def test_the_window_fits_1280_pixels(window):
    assert window.minimumSizeHint().width() <= 1280
    assert window.minimumSize().width() <= 1280


def test_the_tool_bar_folds_plain_actions_which_its_own_menu_shows(window):
    # Qt's "»" menu of a tool bar outside a main window shows plain actions; a widget in
    # a tool bar would show as an empty entry, so the option rows use OptionBar instead
    for act in window.canvas.toolbar.actions():
        assert not isinstance(act, QWidgetAction)


@pytest.mark.parametrize("bar_of", ["canvas", "morph_view"])
def test_the_overflow_menu_holds_every_control_that_does_not_fit(window, qtbot, bar_of):
    bar = getattr(window, bar_of).options_bar
    window.splitter.setSizes([300, 300])
    # narrow: some fold away (once the resize has been laid out, however long that takes)
    qtbot.waitUntil(lambda: bool(bar.hidden_controls()) and bar.more.isVisible(),
                    timeout=5000)
    hidden = bar.hidden_controls()
    bar._fill_menu()
    in_menu = [a.data() for a in bar.menu.actions()]
    assert set(map(id, in_menu)) == set(map(id, hidden))
    for c in bar.controls():  # every control is either in the row or in the menu
        assert c.isVisibleTo(bar) or c in hidden
    # the entries work: a check box entry toggles the real check box, a spin box sets it
    for act in bar.menu.actions():
        c = act.data()
        if isinstance(c, QCheckBox):
            was = c.isChecked()
            act.trigger()
            assert c.isChecked() != was
        elif isinstance(c, QDoubleSpinBox) and isinstance(act, QWidgetAction):
            spin = act.defaultWidget().findChild(QDoubleSpinBox)
            spin.setValue(c.minimum() + c.singleStep())
            assert c.value() == pytest.approx(c.minimum() + c.singleStep())
    window.splitter.setSizes([2000, 2000])


# -- 5: a click on the target places the partner -----------------------------------------
def test_a_click_on_the_target_places_the_partner(window, qtbot, curves):
    src, tgt = curves
    load_pair(qtbot, window, src, tgt.transformed(None, [0.0, -0.8]))
    canvas = window.canvas
    window.canvas.fit_view()
    canvas.set_tool("landmark")
    vp = canvas.plot.viewport()
    qtbot.wait(20)
    click(vp, to_pixel(canvas, src.sample([0.3])[0]))
    assert len(window.doc.landmarks) == 1 and not window.doc.landmarks[0].matched
    tgt_now = window.doc.target
    click(vp, to_pixel(canvas, tgt_now.sample([0.6])[0]))
    pair = window.doc.landmarks[0]
    assert pair.matched and pair.s1 == pytest.approx(0.6, abs=0.02)
    assert window.undo_stack.undoText() == "Place partner of landmark a"
    # with two pairs, the one selected in the list gets the partner
    click(vp, to_pixel(canvas, src.sample([0.7])[0]))
    window.landmark_list.table.selectRow(0)
    click(vp, to_pixel(canvas, tgt_now.sample([0.4])[0]))
    assert window.doc.landmarks[0].s1 == pytest.approx(0.4, abs=0.02)
    assert not window.doc.landmarks[1].matched


# -- 6: predicted stays predicted ------------------------------------------------------
def test_predicted_stays_predicted_after_save_and_reopen(window, qtbot, curves, tmp_path):
    load_pair(qtbot, window, *curves)
    window.push(edits.add_landmark(window.doc, 0.3, 0.4))
    window.push(edits.add_landmark(window.doc, 0.6))
    settle(qtbot, window)
    path = tmp_path / "work.morph.json"
    assert window.save_to(str(path))
    window.new_document()
    assert window.open_project(str(path))
    settle(qtbot, window)
    lms = window.doc.landmarks
    assert lms[0] == LandmarkPair(0.3, 0.4) and not lms[1].matched
    assert window.landmark_list.table.item(1, 3).text() == "unmatched (predicted)"
    assert window.doc.output.request.landmarks == ((0.3, 0.4),)


# -- 7: labels never overlap -----------------------------------------------------------
def test_labels_overlap_neither_each_other_nor_the_markers(window, qtbot, curves):
    from morph_app.model.labels import boxes_overlap

    src, tgt = curves
    load_pair(qtbot, window, src, tgt)
    # partners on nearly the same spots, pairs close together: "c" over "b?" before
    for s0, s1 in ((0.40, 0.41), (0.42, None), (0.44, 0.43), (0.46, None), (0.0, 0.0)):
        window.push(edits.add_landmark(window.doc, s0, s1))
    settle(qtbot, window)
    canvas = window.canvas
    for zoom in (1.0, 0.3):
        canvas.view_box.scaleBy((1 / zoom, 1 / zoom))
        qtbot.wait(30)
        boxes = canvas.label_boxes()
        marks = canvas.marker_pixels()
        assert len(boxes) == len(marks) == 10
        starts = [canvas.view_box.mapViewToScene(QPointF(*c.points[0]))
                  for c in (window.doc.source, window.doc.target)]
        marks = np.vstack([marks, [[q.x(), q.y()] for q in starts]])
        for i, b in enumerate(boxes):
            for c in boxes[i + 1:]:
                assert not boxes_overlap(b, c)
            for x, y in marks:
                assert not boxes_overlap(b, (x - 6.5, y - 6.5, 13, 13))


# -- 8: the words fit the method -------------------------------------------------------
def test_progress_and_status_name_the_method_that_runs(window, qtbot, curves):
    load_pair(qtbot, window, *curves)
    panel = window.solver_panel
    panel.set_progress(0, 1.5)
    assert "step" not in panel.progress.format() and "DP" in panel.progress.format()
    window.push(edits.change_settings(window.doc, method="gradient", max_iter=30))
    panel.set_progress(3, 1.5)
    assert panel.progress.format().startswith("gradient step 3/30")
    # hard landmarks: the solve is DP, and status bar, progress and plot all say so
    window.push(edits.change_settings(window.doc, method="dp+gradient", landmark_mode="hard",
                                      lam=5.0))
    # λ never weighs hard landmarks; the descent still runs while none is matched
    assert not panel.lam_slider.isEnabled() and panel.max_iter.isEnabled()
    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        window.push(edits.add_landmark(window.doc, 0.5, 0.6))
    settle(qtbot, window)
    assert panel.method_run() is Method.DP
    assert not panel.lam_slider.isEnabled() and not panel.lam_spin.isEnabled()
    assert not panel.max_iter.isEnabled() and "no effect" in panel.lam_spin.toolTip()
    assert "DP (hard landmarks)" in window.result_label.text()
    assert "dp+gradient" not in window.result_label.text()
    assert "DP" in window.convergence.plot.getPlotItem().titleLabel.text
    panel.set_progress(0, 1.0)
    assert "step" not in panel.progress.format()


# -- 9: no SI prefixes ---------------------------------------------------------------------
def test_no_axis_uses_si_prefix_scaling(window, qtbot, curves):
    load_pair(qtbot, window, *curves)
    plots = window.findChildren(pg.PlotWidget)
    assert len(plots) >= 4
    for w in plots:
        for name in ("left", "bottom", "right", "top"):
            assert not w.getPlotItem().getAxis(name).autoSIPrefix, (w, name)


# -- 10: the whole path in view; anchors -------------------------------------------------
def test_the_morph_view_shows_the_whole_path_and_anchors_pin_the_ends(window, qtbot):
    x = np.linspace(0, 1, 80)
    src = Curve(np.stack([x, 0.25 * np.sin(3 * np.pi * x)], axis=1))
    tgt = Curve(np.stack([x, 0.8 * np.sin(np.pi * x) ** 2], axis=1))
    load_pair(qtbot, window, src, tgt)
    mv = window.morph_view
    (x0, x1), (y0, y1) = mv.plot.getPlotItem().getViewBox().viewRange()
    allp = mv.output.frames.reshape(-1, 2)
    assert allp[:, 0].min() >= x0 and allp[:, 0].max() <= x1
    assert allp[:, 1].min() >= y0 and allp[:, 1].max() <= y1
    assert "Both ends" in mv.anchor.toolTip() and "shapes do not change" in mv.anchor.toolTip()
    mv.anchor.setCurrentIndex(mv.anchor.findData("ends"))
    mv.set_time(0.44)
    shape = mv.current_shapes()[0]
    f = mv.output.frames
    np.testing.assert_allclose(shape[0], 0.56 * f[0, 0] + 0.44 * f[-1, 0], atol=1e-9)
    np.testing.assert_allclose(shape[-1], 0.56 * f[0, -1] + 0.44 * f[-1, -1], atol=1e-9)
    mv.anchor.setCurrentIndex(mv.anchor.findData("centroid"))


# -- 11: loading an example clears the views at once -----------------------------------
def test_loading_an_example_clears_the_views_and_says_solving(window, qtbot, curves):
    load_pair(qtbot, window, *curves)
    window.push(edits.add_landmark(window.doc, 0.5, 0.5))
    settle(qtbot, window)
    assert window.open_example("fig3-merge-last")
    # before any event runs: no old result, label or energy on screen
    assert window.doc.output is None and window.morph_view.output is None
    assert window.morph_view._empty.isVisible()
    assert window.morph_view._empty.textItem.toPlainText() == "solving…"
    assert window.result_label.text() == "solving…"
    assert window.morph_view.shown_labels() == []
    assert window.convergence.steps == []
    settle(qtbot, window)


# -- 12: the time slider jumps to the click ------------------------------------------------
def test_a_click_on_the_time_slider_groove_jumps_there(window, qtbot, curves):
    load_pair(qtbot, window, *curves)
    sl = window.morph_view.slider
    target = sl.value_at(0.75 * sl.width(), sl.height() / 2)
    assert target == pytest.approx(750, abs=25)
    click(sl, QPoint(round(0.75 * sl.width()), sl.height() // 2))
    assert sl.value() == pytest.approx(750, abs=25)
    assert window.morph_view.t == pytest.approx(0.75, abs=0.025)
    assert sl.pageStep() == 100


# -- 13: docks keep their sizes, the warp legend fits --------------------------------------
def test_a_dock_shown_again_keeps_its_size_and_the_warp_legend_fits(window, qtbot):
    dock = window.docks["Warp"]
    qtbot.wait(50)
    size = (dock.width(), dock.height())
    dock.toggleViewAction().trigger()
    qtbot.wait(50)
    assert not dock.isVisible()
    dock.toggleViewAction().trigger()
    qtbot.waitUntil(lambda: abs(dock.width() - size[0]) <= 12, timeout=2000)
    assert abs(dock.height() - size[1]) <= 12
    legend = window.warp_plot.legend
    assert legend.wordWrap() and "landmarks" in legend.text()
    assert legend.height() >= legend.heightForWidth(legend.width())


# -- 14: window state per mode ---------------------------------------------------------------
def _settings(tmp_path):
    return QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)


def test_quitting_in_motion_mode_brings_curves_mode_back_whole(qtbot, tmp_path, monkeypatch):
    monkeypatch.setenv("MORPH_APP_RECOVERY_DIR", str(tmp_path / "recovery"))
    from morph_app.gui.main_window import MainWindow

    win = MainWindow(settings=_settings(tmp_path))
    qtbot.addWidget(win)
    win.show()
    qtbot.waitExposed(win)
    win.docks["Convergence"].hide()  # the user's own choice in Curves mode
    qtbot.wait(50)
    sizes = {n: (d.width(), d.height()) for n, d in win.docks.items() if d.isVisible()}
    win.tabs.setCurrentWidget(win.motion_panel)
    assert not any(d.isVisible() for d in win.docks.values())
    win.tabs.setCurrentIndex(0)  # back in Curves mode: as the user left it, same sizes
    qtbot.wait(50)
    assert {n for n, d in win.docks.items() if d.isVisible()} == set(win.docks) - {
        "Convergence"}
    for n, (w, h) in sizes.items():
        d = win.docks[n]
        assert abs(d.width() - w) <= 2 and abs(d.height() - h) <= 2, n
    win.tabs.setCurrentWidget(win.motion_panel)
    win.close()  # quit while the Motion tab shows
    motion_layout = win.window_state.state("motion")
    assert motion_layout is not None and not motion_layout.isEmpty()
    again = MainWindow(settings=_settings(tmp_path))
    qtbot.addWidget(again)
    again.show()
    qtbot.waitExposed(again)
    assert again.tabs.currentIndex() == 0
    assert all(d.isVisible() for d in again.docks.values())  # Curves mode, whole
    assert again.window_state.state("motion") == motion_layout  # the Motion layout was kept
    again.close()


def test_a_screenshot_window_never_reads_the_saved_layout(qtbot, tmp_path, monkeypatch):
    monkeypatch.setenv("MORPH_APP_RECOVERY_DIR", str(tmp_path / "recovery"))
    from morph_app.gui.main_window import MainWindow

    settings = _settings(tmp_path)
    win = MainWindow(settings=settings)
    qtbot.addWidget(win)
    win.show()
    qtbot.waitExposed(win)
    win.docks["Convergence"].setFloating(True)  # a layout a screenshot must not inherit
    win.close()
    saved = bytes(settings.value("window/state/curves"))
    assert saved
    shot = MainWindow(settings=_settings(tmp_path), restore_window_state=False)
    qtbot.addWidget(shot)
    shot.show()
    qtbot.waitExposed(shot)
    assert all(d.isVisible() for d in shot.docks.values())
    assert not shot.docks["Convergence"].isFloating()
    shot.close()
    assert bytes(_settings(tmp_path).value("window/state/curves")) == saved  # not overwritten
    # the saved layout is there to be read: an ordinary window does read it
    again = MainWindow(settings=_settings(tmp_path))
    qtbot.addWidget(again)
    again.show()
    qtbot.waitExposed(again)
    assert again.docks["Convergence"].isFloating()
    again.close()


# -- 15: undo in words -----------------------------------------------------------------------
def test_undo_names_every_command_in_words(window, qtbot):
    p = window.solver_panel
    p.mode.setCurrentIndex(p.mode.findData("hard"))
    assert window.menus.undo.text() == "&Undo Set landmarks to hard"
    p.samples.setValue(120)
    assert window.undo_stack.undoText() == "Set samples to 120"
    p.auto.setChecked(False)
    assert "_" not in window.undo_stack.undoText()
    for k in range(window.undo_stack.count()):
        assert "_" not in window.undo_stack.text(k)


# -- 16: the export name follows the format ------------------------------------------------
def test_the_export_name_follows_the_format(window, qtbot, curves, tmp_path):
    load_pair(qtbot, window, *curves)
    dlg = window.export_dialog()
    try:
        names = {}
        for key in ("png", "gif", "svg", "mp4", "csv", "npy", "png"):
            dlg.fmt.setCurrentIndex(dlg.fmt.findData(key))
            names[key] = dlg.path.text()
        assert names["png"].endswith("morph_frames") and names["gif"].endswith("morph.gif")
        assert names["svg"].endswith("morph_frames") and names["mp4"].endswith("morph.mp4")
        assert names["csv"].endswith("morph.csv") and names["npy"].endswith("morph.npy")
        dlg.path.setText(str(tmp_path / "wave.mp4"))
        dlg.fmt.setCurrentIndex(dlg.fmt.findData("svg"))
        assert dlg.path.text() == str(tmp_path / "wave")
        dlg.fmt.setCurrentIndex(dlg.fmt.findData("gif"))
        assert dlg.path.text() == str(tmp_path / "wave.gif")
    finally:
        dlg.close()


def test_morph_view_labels_cover_no_dot_of_any_shape(window, qtbot, curves):
    from morph_app.model.labels import boxes_overlap

    load_pair(qtbot, window, *curves)
    for s0 in (0.30, 0.32, 0.34):
        window.push(edits.add_landmark(window.doc, s0, s0))
    settle(qtbot, window)
    mv = window.morph_view
    mv.strobe.setChecked(True)
    qtbot.wait(30)
    vb = mv.plot.getPlotItem().getViewBox()
    dots = [vb.mapViewToScene(QPointF(*p)) for p in mv._marker_pts]
    assert len(dots) == 3 * mv.strobe_k.value()
    boxes = mv.label_boxes()
    assert mv.shown_labels() == ["a", "b", "c"]
    for i, b in enumerate(boxes):
        for c in boxes[i + 1:]:
            assert not boxes_overlap(b, c)
        for d in dots:
            assert not boxes_overlap(b, (d.x() - 4.5, d.y() - 4.5, 9, 9))


def test_the_busy_indicator_animates_only_for_a_solve_that_takes_a_while(window, qtbot):
    from morph_app.gui.curves.solver_panel import BUSY_AFTER_MS, DONE_AFTER_MS

    panel = window.solver_panel
    panel.set_busy(True)
    assert panel.progress.maximum() == 1 and panel.progress.format().startswith("solving")
    assert panel.cancel_btn.isEnabled()
    qtbot.wait(BUSY_AFTER_MS // 4)
    assert panel.progress.maximum() == 1  # a quick solve never animates
    qtbot.waitUntil(lambda: panel.progress.maximum() == 0, timeout=BUSY_AFTER_MS * 5)
    panel.set_busy(False)
    qtbot.waitUntil(lambda: panel.progress.format() == "done", timeout=DONE_AFTER_MS * 10)
    assert panel.progress.maximum() == 1 and not panel.cancel_btn.isEnabled()
    # solves back to back (a drag's previews): the bar keeps saying "solving"
    for _ in range(5):
        panel.set_busy(True)
        panel.set_busy(False)
        panel.set_busy(True)
        assert panel.progress.format().startswith("solving") and panel.cancel_btn.isEnabled()
    panel.set_busy(False)
    qtbot.waitUntil(lambda: panel.progress.format() == "done", timeout=DONE_AFTER_MS * 10)
    qtbot.wait(BUSY_AFTER_MS * 2)
    assert panel.progress.maximum() == 1 and panel.progress.format() == "done"
