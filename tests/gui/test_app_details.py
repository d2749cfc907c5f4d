"""Issue 30, the app in the details: exports that never clobber each other, where untitled
work is exported, and the small things a first-time user runs into (each driven here)."""

from pathlib import Path

from app_driver import SOLVE_MS, settle


def _export(qtbot, dlg, out, fmt):
    dlg.fmt.setCurrentIndex(dlg.fmt.findData(fmt))
    dlg.path.setText(str(out))
    dlg.n_frames.setValue(3)
    dlg.width_.setValue(64)
    dlg.height_.setValue(48)
    dlg.written, dlg.error = [], None
    started = dlg.start()
    if started:
        qtbot.waitUntil(lambda: bool(dlg.written or dlg.error) and not dlg.runner.busy,
                        timeout=SOLVE_MS)
        assert dlg.error is None, dlg.error
    return started


def test_an_export_never_rewrites_another_exports_folder(window, qtbot, tmp_path):
    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        window.open_example("fig3-elastic")
    settle(qtbot, window)
    dlg = window.export_dialog()
    out = tmp_path / "frames"
    assert _export(qtbot, dlg, out, "svg")
    before = {f.name: f.read_bytes() for f in out.iterdir()}
    assert "frames.json" in before and len([n for n in before if n.endswith(".svg")]) == 3
    asked = []
    dlg.ask = lambda q: asked.append(q) or False
    assert not _export(qtbot, dlg, out, "png")  # asked, declined: nothing written
    assert "another export" in asked[0] and "SVG" in asked[0] and "frames-2" in asked[0]
    assert {f.name: f.read_bytes() for f in out.iterdir()} == before
    dlg.ask = lambda q: True  # yes: into the new folder it named
    assert _export(qtbot, dlg, out, "png")
    assert dlg.path.text() == str(tmp_path / "frames-2")
    assert len(list((tmp_path / "frames-2").glob("frame_*.png"))) == 3
    assert {f.name: f.read_bytes() for f in out.iterdir()} == before  # untouched
    # the same format again is the old question: replace its own earlier frames
    asked.clear()
    dlg.ask = lambda q: asked.append(q) or False
    assert not _export(qtbot, dlg, out, "svg")
    assert asked and "Replace?" in asked[0] and "another export" not in asked[0]
    dlg.close()


def test_untitled_work_exports_to_a_folder_the_user_sees(window, qtbot, tmp_path):
    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        window.open_example("fig3-elastic")
    settle(qtbot, window)
    assert window.doc.file_path is None  # an example is untitled work
    dlg = window.export_dialog()
    try:
        shown = Path(dlg.path.text())
        assert shown.is_absolute() and shown.parent.is_dir() and not shown.exists()
        assert shown.parent != Path.cwd() or Path.cwd() == Path.home()
    finally:
        dlg.close()


# -- 3: audit verdicts a newcomer can trust ------------------------------------------------
def _open_audited(window, qtbot, name):
    with qtbot.waitSignal(window.audit.sigAudit, timeout=SOLVE_MS,
                          check_params_cb=lambda v: v is not None):
        window.open_example(name)
    settle(qtbot, window)


def test_pairs_that_cost_nothing_read_0_and_draw_no_bar(window, qtbot):
    from morph_app.gui.curves.landmark_audit import BAR_ROLE

    _open_audited(window, qtbot, "fig3-first-to-middle")  # the 5.55e-17 bars
    table = window.landmark_list.table
    for i in range(2):
        assert table.item(i, 4).text() == "0"
        assert table.item(i, 4).data(BAR_ROLE) is None
        assert table.item(i, 3).text() == "matched"


def test_stale_verdicts_are_greyed_until_the_new_audit_lands(window, qtbot):
    from morph_app.gui.curves.landmark_audit import STALE_ROLE
    from morph_app.model.curves import edits

    _open_audited(window, qtbot, "fig3-merge-last")
    table = window.landmark_list.table
    verdict = table.item(1, 3)
    assert verdict.text() == "costs far more!" and not table.item(1, 4).data(STALE_ROLE)
    normal = verdict.foreground().color().name()
    stale_seen, fresh = [], []
    window.audit.sigStale.connect(stale_seen.append)
    window.audit.sigAudit.connect(fresh.append)
    window.push(edits.change_settings(window.doc, lam=150.0))  # a new solve, same pairs
    qtbot.waitUntil(lambda: stale_seen[:1] == [True], timeout=SOLVE_MS)
    assert table.item(1, 4).data(STALE_ROLE) is True
    assert table.item(1, 3).foreground().color().name() != normal
    assert "previous solve" in table.item(1, 4).toolTip()
    qtbot.waitUntil(lambda: any(v is not None for v in fresh), timeout=SOLVE_MS)
    assert stale_seen[-1] is False and not table.item(1, 4).data(STALE_ROLE)
    assert window.audit.view.pairs == tuple((p.s0, p.s1) for p in window.doc.landmarks)


# -- 5: the details ------------------------------------------------------------------------
def _labels(axis):
    from PySide6.QtGui import QImage, QPainter

    img = QImage(8, 8, QImage.Format.Format_ARGB32)
    painter = QPainter(img)
    try:
        specs = axis.generateDrawSpecs(painter)
    finally:
        painter.end()
    return specs[2]  # (rect, flags, text) of each label drawn


def test_axes_at_a_1e_3_scale_show_their_ticks(window, qtbot):
    import numpy as np
    from app_driver import load_pair

    from morph_app import Curve

    x = np.linspace(0.0, 1.0, 60)
    small = 1e-3
    load_pair(qtbot, window, Curve(small * np.c_[x, 0.4 * np.sin(3 * x)]),
              Curve(small * np.c_[x, 0.4 * np.cos(2 * x)]))
    window.morph_view.plot.getPlotItem().getViewBox().autoRange()
    for plot in (window.canvas.plot, window.morph_view.plot):
        axis = plot.getPlotItem().getAxis("left")
        qtbot.waitUntil(lambda axis=axis: len(_labels(axis)) >= 3, timeout=5000)
        texts = [t for _, _, t in _labels(axis)]
        assert any(t not in ("0", "-0") for t in texts), texts


def test_the_convergence_plots_top_tick_stays_clear_of_its_title(qtbot):
    import numpy as np

    from morph_app.core.options import Method
    from morph_app.gui.curves.convergence_plot import ConvergencePlot

    plot = ConvergencePlot()
    qtbot.addWidget(plot)
    plot.resize(300, 160)
    plot.show()
    qtbot.waitExposed(plot)
    plot.set_method(Method.GRADIENT)
    plot.set_history(list(0.28 + 0.0100001 * np.exp(-np.arange(40) / 8)))  # top tick 0.290
    qtbot.wait(50)
    item = plot.plot.getPlotItem()
    axis = item.getAxis("left")
    labels = _labels(axis)
    assert labels
    title = item.titleLabel.sceneBoundingRect()
    top = min((axis.mapRectToScene(r) for r, _, _ in labels), key=lambda r: r.top())
    assert top.top() >= title.bottom() + 4, (top.top(), title.bottom())  # a clear gap


def test_the_landmark_list_shows_its_rows_and_the_state_words_at_1280x800(window, qtbot):
    _open_audited(window, qtbot, "hands-wrong")
    table = window.landmark_list.table
    qtbot.wait(50)
    words = [table.item(i, 3).text() for i in range(table.rowCount())]
    assert words == ["contradictory?", "costs far more!"]
    assert table.viewport().height() >= 3 * table.rowHeight(0)  # three rows at least
    metrics = table.fontMetrics()
    for i, text in enumerate(words):
        assert table.rowHeight(i) < 2 * metrics.height()  # one line, not wrapped
        assert table.columnWidth(3) >= metrics.horizontalAdvance(text) + 6  # not elided


def test_png_and_gif_exports_follow_the_stretch_colouring(window, qtbot, tmp_path):
    import numpy as np
    from PIL import Image

    from morph_app.model.curves.frame_overlays import stretch_bins

    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        window.open_example("hands-wrong")  # strong stretches and compressions
    settle(qtbot, window)
    out = window.doc.output
    colours = np.array([c[:3] for c, _ in stretch_bins(out.result.warp, out.frame_params,
                                                       True)]) * 255.0

    def near_stretch_colours(path):
        rgb = np.asarray(Image.open(path).convert("RGB"), dtype=float).reshape(-1, 1, 3)
        return int((np.abs(rgb - colours[None]).max(axis=2) < 6).any(axis=1).sum())

    counts = {}
    for mode in ("parameter", "stretch"):
        window.colouring.set_mode(mode)
        dlg = window.export_dialog()
        assert dlg.colouring.currentData() == mode  # the dialog starts as the view shows
        assert _export(qtbot, dlg, tmp_path / f"{mode}-png", "png")
        counts[mode] = near_stretch_colours(tmp_path / f"{mode}-png" / "frame_0001.png")
        assert _export(qtbot, dlg, tmp_path / f"{mode}.gif", "gif")
        gif = Image.open(tmp_path / f"{mode}.gif")
        gif.seek(1)
        gif.convert("RGB").save(tmp_path / f"{mode}-gif-1.png")
        counts[mode + " gif"] = near_stretch_colours(tmp_path / f"{mode}-gif-1.png")
        dlg.close()
    assert counts["stretch"] > 3 * max(counts["parameter"], 10), counts
    assert counts["stretch gif"] > 3 * max(counts["parameter gif"], 10), counts


def test_a_suggested_pair_has_one_label(window, qtbot):
    import numpy as np
    from app_driver import load_pair

    from morph_app import Curve

    x = np.linspace(0, 1, 80)
    load_pair(qtbot, window, Curve(np.c_[x, 0.3 * np.sin(3 * np.pi * x)]),
              Curve(np.c_[1.3 * x, 0.3 * np.sin(3 * np.pi * x ** 1.4)]), n_samples=80)
    panel = window.suggestions
    with qtbot.waitSignal(panel.runner.sigResult, timeout=SOLVE_MS):
        window.suggest_landmarks()
    ghosts = panel.pending.ghosts(window.doc)
    assert len(ghosts) >= 2
    shown = [lbl for lbl in panel.ghosts.labels if lbl.isVisible()]
    assert sorted(lbl.toPlainText() for lbl in shown) == sorted(g.letter + "?" for g in ghosts)
    ends = panel.ghosts.shown()
    for k, lbl in enumerate(shown):  # between its two ends, naming neither curve
        mid = 0.5 * (ends[k] + ends[k + len(ghosts)])
        np.testing.assert_allclose([lbl.pos().x(), lbl.pos().y()], mid)
    qtbot.waitUntil(lambda: panel.runner.idle and window.audit.runner.idle, timeout=SOLVE_MS)


def _in_front(window, name):
    """Whether dock ``name`` is visible and not behind a tab of its group."""
    dock = window.docks[name]
    return dock.isVisible() and not dock.visibleRegion().isEmpty()


def test_getting_started_raises_the_solver_panel_it_points_to(window, qtbot):
    from morph_app.gui.help import show_getting_started

    window.docks["Timing"].raise_()  # the Solver panel behind the Timing tab
    qtbot.waitUntil(lambda: not _in_front(window, "Solver"), timeout=2000)
    dlg = show_getting_started(window)
    try:
        qtbot.waitUntil(lambda: _in_front(window, "Solver"), timeout=2000)
        assert "panel:Solver" in dlg.text.text()
        window.docks["Suggest"].raise_()  # the text's Landmarks link raises that list
        qtbot.waitUntil(lambda: not _in_front(window, "Landmarks"), timeout=2000)
        dlg.text.linkActivated.emit("panel:Landmarks")
        qtbot.waitUntil(lambda: _in_front(window, "Landmarks"), timeout=2000)
        # from another mode, a link goes back to the Curves mode where the panels are
        window.tabs.setCurrentIndex(1)
        qtbot.waitUntil(lambda: not window.docks["Solver"].isVisible(), timeout=2000)
        dlg.text.linkActivated.emit("panel:Solver")
        qtbot.waitUntil(lambda: _in_front(window, "Solver"), timeout=2000)
        assert not window.in_motion_mode
    finally:
        dlg.close()


def test_every_slider_jumps_to_the_click(window, qtbot):
    from PySide6.QtCore import QPoint, Qt
    from PySide6.QtTest import QTest

    def click_at(slider, fraction):
        x = round(fraction * slider.width())
        QTest.mouseClick(slider, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier,
                         QPoint(x, slider.height() // 2))
        span = slider.maximum() - slider.minimum()
        return (slider.value() - slider.minimum()) / span

    window.tabs.setCurrentIndex(1)  # Motion: its blend-weight slider
    motion = window.motion_panel.options.t_slider
    qtbot.waitUntil(motion.isVisible, timeout=2000)
    assert abs(click_at(motion, 0.8) - 0.8) < 0.08  # Qt's default would page by a step
    window.tabs.setCurrentIndex(0)
    morph = window.morph_view.slider
    qtbot.waitUntil(morph.isVisible, timeout=2000)
    assert abs(click_at(morph, 0.7) - 0.7) < 0.08
    lam = window.solver_panel.lam_slider
    assert abs(click_at(lam, 0.25) - 0.25) < 0.12


def test_closing_the_app_leaves_the_heap_out_of_the_last_collection(qtbot, tmp_path,
                                                                    monkeypatch):
    import gc

    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QApplication

    from morph_app.gui.app import run_app
    from morph_app.gui.main_window import MainWindow

    monkeypatch.setenv("MORPH_APP_RECOVERY_DIR", str(tmp_path / "recovery"))
    monkeypatch.setenv("MORPH_APP_NO_SETTINGS", "1")
    app = QApplication.instance()

    def close_it():
        for w in app.topLevelWidgets():
            if isinstance(w, MainWindow) and w.isVisible():
                w.close()  # the last window: app.exec() returns

    QTimer.singleShot(300, close_it)
    before = gc.get_freeze_count()
    try:
        assert run_app([], None) == 0
        assert gc.get_freeze_count() > before  # what makes the process end at once
    finally:
        gc.unfreeze()


def test_file_new_after_a_closed_example_draws_open_curves_again(window, qtbot):
    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        window.open_example("hands-fingertips")
    settle(qtbot, window)
    assert window.canvas.closed_box.isChecked()
    assert window.new_document()
    assert window.doc.source is None and not window.canvas.closed_box.isChecked()
