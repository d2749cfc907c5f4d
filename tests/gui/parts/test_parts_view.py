"""PartsView: the pairing of two multi-part shapes, same colour per pair, re-pair by drag."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QEvent, QPointF, Qt
from PySide6.QtGui import QMouseEvent
from PySide6.QtWidgets import QApplication

import morph_app as ma

T = np.linspace(0, 2 * np.pi, 48, endpoint=False)


def ring(r, x, y, cw=False, squash=1.0):
    t = -T if cw else T
    return ma.Curve(np.c_[x + r * np.cos(t), y + squash * r * np.sin(t)], closed=True)


def eight_like(scale=1.0, holes_lower_first=False):
    parts = [ring(1.0 * scale, 0, 0, squash=2.0), ring(0.4 * scale, 0, 0.9 * scale, cw=True),
             ring(0.5 * scale, 0, -0.9 * scale, cw=True)]
    return [parts[0], parts[2], parts[1]] if holes_lower_first else parts


@pytest.fixture
def view(qtbot):
    from morph_app.gui.parts.view import PartsView

    v = PartsView(eight_like(), eight_like(1.2, holes_lower_first=True), n_samples=32)
    qtbot.addWidget(v)
    v.resize(900, 420)
    v.show()
    qtbot.waitUntil(lambda: v.result is not None, timeout=120_000)
    yield v
    v.close()


def pens_of(view, items):
    return [it.opts["pen"] for it in items]


def test_pairs_by_place_and_one_colour_per_pair(view):
    assert view.result.pairs == [(0, 0), (1, 2), (2, 1)]
    colours = [p.color().name() for p in pens_of(view, view._part_items)]
    # source and target line of each pair, in pair order: the same colour twice
    assert colours[0::2] == colours[1::2] and len(set(colours[0::2])) == 3
    morph = [p.color().name() for p in pens_of(view, view._morph_items)]
    assert morph == colours[0::2]
    assert not any(p.style() == Qt.PenStyle.DashLine for p in pens_of(view, view._part_items))
    assert "1 → 2" in view.status.text()


def test_dropping_a_part_re_pairs_and_empty_space_lets_it_vanish(view, qtbot):
    lower_target = view.target_parts[1].points.mean(axis=0) + [view._offsets[2], 0.0]
    with qtbot.waitSignal(view.solved, timeout=120_000):
        view.drop_on(1, lower_target)          # upper hole of the source onto the lower
    assert (1, 1) in view.result.pairs and view.pins == [(1, 1)]
    with qtbot.waitSignal(view.solved, timeout=120_000):
        view.drop_on(2, (view._offsets[2] + 50.0, 50.0))
    assert (2, None) in view.result.pairs and (None, 2) in view.result.pairs
    dashed = [p.style() == Qt.PenStyle.DashLine for p in pens_of(view, view._part_items)]
    assert sum(dashed) == 2                     # the vanishing and the appearing part
    assert "2 vanishes" in view.status.text() and "2 appears" in view.status.text()


def test_a_mouse_drag_from_a_source_part_re_pairs(view, qtbot):
    widget = view.plot.viewport()
    src = view.source_parts[1].points[0] + [view._offsets[0], 0.0]
    dst = view.target_parts[1].points[0] + [view._offsets[2], 0.0]

    def pixel(p):
        scene = view.view_box.mapViewToScene(QPointF(float(p[0]), float(p[1])))
        return QPointF(view.plot.mapFromScene(scene))

    a, b = pixel(src), pixel(dst)
    left = Qt.MouseButton.LeftButton
    app = QApplication.instance()
    app.sendEvent(widget, QMouseEvent(QEvent.Type.MouseButtonPress, a, a, left, left,
                                      Qt.KeyboardModifier.NoModifier))
    for w in np.linspace(0.1, 1.0, 8):
        p = a + (b - a) * float(w)
        app.sendEvent(widget, QMouseEvent(QEvent.Type.MouseMove, p, p, Qt.MouseButton.NoButton,
                                          left, Qt.KeyboardModifier.NoModifier))
    with qtbot.waitSignal(view.solved, timeout=120_000):
        app.sendEvent(widget, QMouseEvent(QEvent.Type.MouseButtonRelease, b, b, left,
                                          Qt.MouseButton.NoButton,
                                          Qt.KeyboardModifier.NoModifier))
    assert view.pins == [(1, 1)] and (1, 1) in view.result.pairs


def test_slider_scrubs_the_morph(view):
    view.slider.setValue(0)
    start = view._morph_items[0].getData()
    view.slider.setValue(100)
    end = view._morph_items[0].getData()
    assert not np.allclose(start[1], end[1])
    # at t = 1 the outline is the target's, shifted into the middle panel
    step = view._offsets[1] - view._offsets[0]
    target = view.result.path_at([1.0])[0][0]
    np.testing.assert_allclose(end[0][:-1], target[:, 0] + view._offsets[2] - step)


def test_export_draws_every_part(view, tmp_path):
    from PIL import Image

    written = view.export(tmp_path / "m.gif", n_frames=4, size=(120, 80))
    with Image.open(written[0]) as im:
        assert im.n_frames == 4
    frames = view.export(tmp_path / "frames", n_frames=3, size=(120, 80))
    assert [p.suffix for p in frames] == [".png"] * 3 + [".json"]


def test_the_app_opens_two_drawings_of_several_parts_in_the_parts_view(qtbot, tmp_path):
    from morph_app.gui.parts.window import open_parts_window
    from morph_app.io.svg import shape_to_svg

    (tmp_path / "a.svg").write_text(shape_to_svg(eight_like()))
    (tmp_path / "b.svg").write_text(shape_to_svg(eight_like(1.3)))
    (tmp_path / "one.svg").write_text(shape_to_svg(eight_like()[:1]))
    assert open_parts_window([tmp_path / "one.svg", tmp_path / "one.svg"]) is None
    assert open_parts_window([tmp_path / "a.svg", tmp_path / "missing.svg"]) is None
    win = open_parts_window([str(tmp_path / "a.svg"), str(tmp_path / "b.svg")], n_samples=24)
    qtbot.addWidget(win)
    qtbot.waitUntil(lambda: win.result is not None, timeout=120_000)
    assert len(win.result.pairs) == 3 and "parts" in win.windowTitle()
    win.close()
