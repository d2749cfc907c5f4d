"""The morph view's one item for all colour bins: what it draws, where, in which pen."""

import numpy as np
import pyqtgraph as pg
import pytest
from PySide6.QtCore import QPointF

from morph_app.gui.common.segments_item import ColourSegments
from morph_app.gui.common.style import make_plot, pen

RED, BLUE = (0.9, 0.05, 0.05, 1.0), (0.05, 0.1, 0.9, 1.0)


@pytest.fixture
def plot(qtbot):
    w = make_plot(aspect=False)
    qtbot.addWidget(w)
    w.resize(400, 400)
    w.show()
    qtbot.waitExposed(w)
    vb = w.getPlotItem().getViewBox()
    vb.setRange(xRange=(0, 1), yRange=(0, 1), padding=0)
    vb.disableAutoRange()
    return w


def _pixels(w):
    img = w.grab().toImage()
    arr = np.array([[img.pixelColor(x, y).getRgb()[:3] for x in range(img.width())]
                    for y in range(0, img.height())], dtype=int)
    return arr


def _scene_px(w, x, y):
    vb = w.getPlotItem().getViewBox()
    p = w.mapFromScene(vb.mapViewToScene(QPointF(x, y)))
    return p.x(), p.y()


def test_each_group_is_drawn_in_its_own_pen_where_its_segments_are(plot):
    item = ColourSegments()
    plot.addItem(item)
    # red: a horizontal segment at y = 0.25; blue: two vertical segments at x = 0.7, 0.8
    red = np.array([[0.1, 0.25], [0.5, 0.25]])
    blue = np.array([[0.7, 0.5], [0.7, 0.9], [0.8, 0.5], [0.8, 0.9]])
    item.set_groups([red, np.zeros((0, 2)), blue], [pen(RED, 3), pen(RED, 3), pen(BLUE, 3)])
    img = _pixels(plot)
    is_red = (img[..., 0] > 180) & (img[..., 1] < 90) & (img[..., 2] < 90)
    is_blue = (img[..., 2] > 180) & (img[..., 0] < 90) & (img[..., 1] < 110)
    ys, xs = np.nonzero(is_red)
    x0, y0 = _scene_px(plot, 0.1, 0.25)
    x1, _ = _scene_px(plot, 0.5, 0.25)
    assert len(xs) > 50
    assert np.all(np.abs(ys - y0) <= 3) and xs.min() >= x0 - 3 and xs.max() <= x1 + 3
    ys, xs = np.nonzero(is_blue)
    cols = sorted({round(x) for x in (_scene_px(plot, 0.7, 0)[0], _scene_px(plot, 0.8, 0)[0])})
    assert len(xs) > 50
    assert all(min(abs(x - c) for c in cols) <= 3 for x in xs)  # only at the two columns
    # no segment joins the end of one pair to the start of the next (connect="pairs")
    mid_y = round(_scene_px(plot, 0.75, 0.7)[1])
    between = round(_scene_px(plot, 0.75, 0.7)[0])
    assert not is_blue[mid_y - 2:mid_y + 3, between - 2:between + 3].any()


def test_bounds_follow_the_data_and_pad_the_pen_in_pixels(plot):
    item = ColourSegments()
    plot.addItem(item)
    assert item.dataBounds(0) == (None, None) and item.boundingRect().isEmpty()
    pts = np.array([[0.2, 0.3], [0.6, 0.1], [np.nan, 0.5], [0.4, np.nan]])
    item.set_groups([pts], [pen(RED, 4)])
    assert item.dataBounds(0) == (0.2, 0.6) and item.dataBounds(1) == (0.1, 0.3)
    r = item.boundingRect()
    px = item.pixelVectors()[0].length()
    assert r.left() < 0.2 - px and r.right() > 0.6 + px  # the pen's half width, in pixels
    assert r.left() > 0.2 - 10 * px and r.top() < 0.1
    # zoomed in: the same pixel padding is less in data units
    plot.getPlotItem().getViewBox().setRange(xRange=(0, 0.5), yRange=(0, 0.5), padding=0)
    plot.grab()  # the view box applies a new range at its next paint
    r2 = item.boundingRect()
    assert 0.2 - r2.left() < 0.2 - r.left()


def test_a_pen_equal_to_the_current_one_is_kept_and_counts_must_match(qtbot):
    item = ColourSegments()
    a = pen(RED, 2.5)
    item.set_groups([np.zeros((2, 2))], [a])
    kept = item.group_pen(0)
    item.set_groups([np.ones((2, 2))], [pen(RED, 2.5)])
    assert item.group_pen(0) is kept
    item.set_groups([np.ones((2, 2))], [pen(BLUE, 2.5)])
    assert item.group_pen(0) is not kept and item.group_pen(0).color() == pen(BLUE).color()
    x, y = item.group_data(0)
    np.testing.assert_array_equal(x, [1.0, 1.0])
    with pytest.raises(ValueError, match="2 groups but 1 pens"):
        item.set_groups([np.zeros((2, 2)), np.zeros((2, 2))], [a])
    item.clear()
    assert item.n_groups == 0


def test_the_view_box_auto_range_sees_the_item(qtbot):
    w = pg.PlotWidget()
    qtbot.addWidget(w)
    item = ColourSegments()
    w.addItem(item)
    item.set_groups([np.array([[2.0, 3.0], [5.0, 7.0]])], [pen(RED)])
    w.getPlotItem().getViewBox().autoRange(padding=0)
    (x0, x1), (y0, y1) = w.getPlotItem().getViewBox().viewRange()
    assert x0 == pytest.approx(2.0, abs=0.05) and x1 == pytest.approx(5.0, abs=0.05)
    assert y0 == pytest.approx(3.0, abs=0.05) and y1 == pytest.approx(7.0, abs=0.05)


def test_an_auto_ranging_view_follows_new_data(qtbot):
    w = pg.PlotWidget()  # auto-ranging, as a new plot is
    qtbot.addWidget(w)
    w.resize(400, 400)
    w.show()
    item = ColourSegments()
    w.addItem(item)
    vb = w.getPlotItem().getViewBox()
    item.set_groups([np.array([[0.0, 0.0], [1.0, 1.0]])], [pen(RED)])
    qtbot.wait(30)
    w.grab()
    assert vb.viewRange()[0][1] < 2.0
    item.set_groups([np.array([[10.0, 10.0], [20.0, 30.0]])], [pen(RED)])  # nothing else
    qtbot.wait(30)
    w.grab()
    (x0, x1), (y0, y1) = vb.viewRange()
    assert x0 > 5.0 and y1 > 25.0
