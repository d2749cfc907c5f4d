"""The label layer draws its leaders cut to the view box (a pixel beyond it): the picture
is that of the whole lines (up to the rasterizer's step along a cut line: in the app a few
pixels of a leader that enters the view step one pixel aside)."""

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QLineF, QRectF
from PySide6.QtGui import QColor, QImage, QPainter, QPen

from morph_app.gui.common.label_layer import LabelLayer, _cut_lines


def test_cut_lines_keep_the_part_inside_the_box():
    rng = np.random.default_rng(7)
    lines = rng.uniform(-300.0, 1300.0, size=(400, 4))
    lines[:20, 1] = lines[:20, 3]  # horizontal
    lines[20:40, 0] = lines[20:40, 2]  # vertical
    lines[40:45] = [[-10.0, 50.0, -20.0, 60.0]] * 5  # wholly outside
    box = (0.0, 0.0, 1000.0, 600.0)
    cut = _cut_lines(lines, *box)
    # each line's points inside the box, sampled along it, are on its cut part: the cut
    # parts are the lines' parts inside, in order (lines wholly outside dropped)
    t = np.linspace(0.0, 1.0, 2001)
    k = 0
    for a in lines:
        pts = a[:2] + t[:, None] * (a[2:] - a[:2])
        inside = ((pts[:, 0] >= box[0]) & (pts[:, 0] <= box[2]) & (pts[:, 1] >= box[1])
                  & (pts[:, 1] <= box[3]))
        if not inside.any():
            continue
        c = cut[k]
        k += 1
        p = pts[inside]
        d = c[2:] - c[:2]
        u = (p - c[:2]) @ d / max(np.dot(d, d), 1e-300)
        off_ends = (u < -1e-9) | (u > 1 + 1e-9)
        np.testing.assert_allclose(p[off_ends], np.broadcast_to(c[:2], p[off_ends].shape),
                                   atol=1e-6)
        np.testing.assert_allclose(c[:2] + np.clip(u, 0, 1)[:, None] * d, p, atol=1e-6)
        assert np.all(c[[0, 2]] >= box[0] - 1e-9) and np.all(c[[0, 2]] <= box[2] + 1e-9)
        assert np.all(c[[1, 3]] >= box[1] - 1e-9) and np.all(c[[1, 3]] <= box[3] + 1e-9)
    assert k == len(cut)


def _image(width, height):
    img = QImage(width, height, QImage.Format.Format_ARGB32_Premultiplied)
    img.fill(QColor(255, 255, 255))
    return img


def test_the_layer_paints_far_leaders_as_the_whole_lines_would(qtbot):
    plot = pg.PlotWidget()
    qtbot.addWidget(plot)
    plot.resize(500, 400)
    plot.show()
    qtbot.waitExposed(plot)
    vb = plot.getPlotItem().getViewBox()
    layer = LabelLayer(vb)
    clip = vb.sceneBoundingRect()
    rng = np.random.default_rng(3)
    m = 300
    anchors = np.c_[rng.uniform(clip.left(), clip.right(), m),
                    rng.uniform(clip.top(), clip.bottom(), m)]
    # labels beyond everything, thousands of pixels to the right (crowded ones go there)
    corners = np.c_[clip.right() + 50.0 + 40.0 * np.arange(m), anchors[:, 1] - 6.0]
    layer.set_labels([f"x{i}" for i in range(m)], corners, anchors=anchors)
    assert len(layer.leaders()) == m
    shown = _image(1000, 800)
    painter = QPainter(shown)
    layer.paint(painter, None)
    painter.end()
    # the same leaders as whole lines, drawn as before the cut (no text in view)
    whole = _image(1000, 800)
    painter = QPainter(whole)
    painter.setClipRect(QRectF(clip))
    painter.setRenderHint(QPainter.RenderHint.Antialiasing, False)
    painter.setPen(QPen(QColor(120, 120, 120, 110), 0))
    painter.drawLines([QLineF(*line) for line in layer.leaders().tolist()])
    painter.end()
    a = np.frombuffer(shown.constBits(), np.uint8).reshape(800, 1000, 4)
    b = np.frombuffer(whole.constBits(), np.uint8).reshape(800, 1000, 4)
    drawn = np.any(b != 255, axis=2)
    assert drawn.sum() > 10_000  # the leaders cross the view
    # the cut lines light the pixels the whole lines light in the view (here exactly; a
    # cut line's start may round to a step one pixel aside, so allow a handful)
    differ = np.any(a != b, axis=2)
    assert differ.sum() <= 0.002 * drawn.sum()
