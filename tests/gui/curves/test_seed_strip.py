"""The start-point strip under the morph (issue 32): it shows the closed search's screen of
the result on screen, a click there makes the morph start at the clicked point, and it hides
for open curves."""

from __future__ import annotations

import numpy as np
from app_driver import SOLVE_MS, load_pair, settle
from PySide6.QtCore import QPoint, QPointF, Qt

import morph_app as ma
from morph_app.model.curves import edits


def _blobs():
    t = np.linspace(0.0, 1.0, 80, endpoint=False)
    r = 1.0 + 0.25 * np.cos(3 * 2 * np.pi * t) + 0.2 * np.sin(2 * np.pi * t)  # no symmetry
    src = np.c_[r * np.cos(2 * np.pi * t), r * np.sin(2 * np.pi * t)]
    tgt = np.roll(src, 20, axis=0) * 1.3  # re-seeded: the source's start is its point 20
    return ma.Curve(src, closed=True), ma.Curve(tgt, closed=True)


def _shown(qtbot, window):
    """Wait until the strip has drawn the last result (it draws a few ms after it)."""
    settle(qtbot, window)
    qtbot.waitUntil(lambda: not window.seed_strip._later.isActive(), timeout=5000)


def _click_strip(qtbot, window, seed):
    """Click the strip at ``seed`` and wait for the solve that follows."""
    strip = window.seed_strip
    vb = strip.plot.getPlotItem().getViewBox()
    y = float(np.mean(vb.viewRange()[1]))
    scene = vb.mapViewToScene(QPointF(seed, y))
    px = strip.plot.mapFromScene(scene)
    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        qtbot.mouseClick(strip.plot.viewport(), Qt.MouseButton.LeftButton,
                         pos=QPoint(px.x(), px.y()))
    _shown(qtbot, window)


def test_strip_shows_the_screen_and_a_click_moves_the_start(window, qtbot):
    src, tgt = _blobs()
    load_pair(qtbot, window, src, tgt, n_samples=60, lam=100.0)
    _shown(qtbot, window)
    strip, result = window.seed_strip, window.doc.output.result
    assert strip.isVisible() and not strip.stale
    sc = result.seed_costs
    assert strip.seed_costs is sc
    xs, ys = strip._dots.getData()
    np.testing.assert_allclose(xs, sc.seeds[np.isfinite(sc.costs)])
    np.testing.assert_allclose(ys, sc.costs[np.isfinite(sc.costs)])
    assert strip._chosen.value() == np.mod(result.warp.values[0], 1.0)
    assert abs(sc.chosen - 0.25) < 2 / 60

    # a click at another start: a pair from the source's start to there, and the morph
    # starts near it (soft pair, λ = 100)
    _click_strip(qtbot, window, 0.7)
    pairs = window.doc.landmarks
    assert len(pairs) == 1 and pairs[0].s0 == 0.0 and abs(pairs[0].s1 - 0.7) < 0.02
    start = np.mod(window.doc.output.result.warp.values[0], 1.0)
    assert abs(start - pairs[0].s1) < 0.02
    assert strip.isVisible() and not strip.stale  # a soft pair: the search still ran

    # a second click moves that pair instead of adding one; undo takes it back
    _click_strip(qtbot, window, 0.5)
    assert len(window.doc.landmarks) == 1 and abs(window.doc.landmarks[0].s1 - 0.5) < 0.02
    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        window.undo_stack.undo()
    _shown(qtbot, window)
    assert abs(window.doc.landmarks[0].s1 - 0.7) < 0.02

    # hard: the pair fixes the start, no search runs: the last screen stays, faded
    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        window.push(edits.change_settings(window.doc, landmark_mode="hard"))
    _shown(qtbot, window)
    assert window.doc.output.result.seed_costs is None
    assert strip.isVisible() and strip.stale
    assert abs(strip._chosen.value() - window.doc.landmarks[0].s1) < 1e-9
    assert "fixed" in strip.caption
    assert "fixed" in strip.plot.getPlotItem().titleLabel.text


def test_strip_hides_for_open_curves(window, qtbot, curves):
    load_pair(qtbot, window, *curves)
    _shown(qtbot, window)
    assert window.doc.output.result.seed_costs is None
    assert not window.seed_strip.isVisible()


def test_with_lambda_zero_a_click_makes_the_start_pair_hard_in_one_undo_step(window, qtbot):
    src, tgt = _blobs()
    load_pair(qtbot, window, src, tgt, n_samples=60)  # λ = 0: a soft pair would do nothing
    _shown(qtbot, window)
    assert window.doc.settings.lam == 0.0
    _click_strip(qtbot, window, 0.6)
    doc = window.doc
    assert doc.settings.landmark_mode.value == "hard" and len(doc.landmarks) == 1
    assert np.mod(doc.output.result.warp.values[0], 1.0) == doc.landmarks[0].s1
    assert window.seed_strip.stale  # the pair fixed the start; the old screen is faded
    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        window.undo_stack.undo()
    _shown(qtbot, window)
    assert doc.settings.landmark_mode.value == "soft" and doc.landmarks == ()
    assert not window.seed_strip.stale
