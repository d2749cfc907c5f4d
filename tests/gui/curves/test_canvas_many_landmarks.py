"""Many landmarks on the canvas and in the list: what is drawn follows every edit (the
canvas reuses labels, pens and positions; the list rebuilds changed rows only)."""

import numpy as np
from app_driver import load_pair, settle
from PySide6.QtCore import Qt

from morph_app.gui.common.label_layer import LEADER_FROM
from morph_app.model import palette
from morph_app.model.curves import edits
from morph_app.model.curves.document import LandmarkPair
from morph_app.model.labels import boxes_overlap


def _shown_labels(canvas):
    return canvas.shown_labels()


def _drawn_markers(canvas):
    return np.array([xy for _i, _side, xy, _symbol, _pen in canvas.drawn_markers()])


def _pen_widths(canvas):
    return [p.widthF() for _i, _side, _xy, _symbol, p in canvas.drawn_markers()]


def _expected_markers(doc):
    out = []
    for i in range(len(doc.landmarks)):
        s0, s1 = doc.pair_params(i)
        out += [doc.source.sample([s0])[0], doc.target.sample([s1])[0]]
    return np.array(out).reshape(-1, 2)


def _check_leaders(canvas):
    """A leader from each marker whose label box lies farther than LEADER_FROM from it, to
    the nearest point of that box; none for a label beside its marker."""
    px, boxes = canvas.marker_pixels(), np.array(canvas.label_boxes())
    nearest = np.clip(px, boxes[:, :2], boxes[:, :2] + boxes[:, 2:])
    far = np.hypot(*(nearest - px).T) > LEADER_FROM
    assert 0 < far.sum() < len(px)  # 240 labels crowd: some pushed away, most beside
    leaders = canvas.label_leaders()
    np.testing.assert_allclose(leaders, np.hstack([px[far], nearest[far]]), atol=1e-9)


def _drawn(qtbot, window):
    """Wait for the solve and for the canvas's deferred marker redraw (a drag-rate timer)."""
    settle(qtbot, window)
    qtbot.waitUntil(lambda: not window.canvas._marker_timer.isActive(), timeout=5000)
    qtbot.wait(20)


def _set_pairs(window, pairs):
    window.push(edits.Edit("add_landmark", "Set landmarks", {"landmarks": tuple(pairs)}))


def test_many_pairs_drawn_and_listed_through_edits(window, qtbot, curves):
    load_pair(qtbot, window, *curves)
    doc, canvas, table = window.doc, window.canvas, window.landmark_list.table
    s = np.linspace(0.05, 0.95, 120)
    _set_pairs(window, [LandmarkPair(float(a), float(a) ** 1.1) for a in s])
    _drawn(qtbot, window)
    assert _shown_labels(canvas) == [palette.label_for(i) for i in range(120)
                                     for _side in (0, 1)]
    np.testing.assert_allclose(_drawn_markers(canvas), _expected_markers(doc), atol=1e-9)
    assert table.rowCount() == 120 and not doc.crossing()
    _check_leaders(canvas)

    # pair 40's target past pair 41's: both flagged on the canvas and in the list
    target = doc.landmarks[41].s1 + 0.002
    window.push(edits.move_landmark(doc, 40, 1, target))
    _drawn(qtbot, window)
    assert doc.crossing() == {40, 41}
    labels = _shown_labels(canvas)
    a, b = palette.label_for(40), palette.label_for(41)
    assert labels[80:84] == [a + "!", a + "!", b + "!", b + "!"]
    assert labels[78] == palette.label_for(39)
    np.testing.assert_allclose(_drawn_markers(canvas), _expected_markers(doc), atol=1e-9)
    assert table.item(40, 2).text() == f"{target:.4f}"
    states = [table.item(i, 3).text() for i in range(120)]
    assert states[40] == states[41] == "crossing!"
    assert all(st != "crossing!" for i, st in enumerate(states) if i not in (40, 41))
    assert canvas.hit_marker(_expected_markers(doc)[81]) == (40, 1)
    widths = _pen_widths(canvas)
    assert widths[80:84] == [2.5] * 4 and set(widths[:80] + widths[84:]) == {1.5}

    # undo: the flags go, the labels come back, the marker is where it was
    window.undo_stack.undo()
    _drawn(qtbot, window)
    assert not doc.crossing() and _shown_labels(canvas)[80:84] == [a, a, b, b]
    assert table.item(40, 3).text() != "crossing!"
    assert set(_pen_widths(canvas)) == {1.5}
    np.testing.assert_allclose(_drawn_markers(canvas), _expected_markers(doc), atol=1e-9)

    # fewer pairs, one unmatched: labels hidden beyond them, "?" on the predicted partner
    _set_pairs(window, [LandmarkPair(0.2, 0.25), LandmarkPair(0.6)])
    _drawn(qtbot, window)
    assert _shown_labels(canvas) == ["a", "a", "b", "b?"]
    assert table.rowCount() == 2 and table.item(1, 3).text() == "unmatched (predicted)"
    dashed = [p.style() == Qt.PenStyle.DashLine for *_rest, p in canvas.drawn_markers()]
    assert dashed == [False, False, False, True]  # only the predicted partner
    np.testing.assert_allclose(_drawn_markers(canvas), _expected_markers(doc), atol=1e-9)
    boxes = canvas.label_boxes()
    for i, b in enumerate(boxes):
        for c in boxes[i + 1:]:
            assert not boxes_overlap(b, c)
