"""Issue 33 item 7: with hundreds of pairs an edit updates the canvas and the landmark list
instead of redrawing them, and what they show is what a full redraw shows.

Each edit kind a user makes (a target or a source marker dragged, a pair added with the
landmark tool, a pair deleted from the middle, undo) is driven through the window; after
each, the canvas's labels are compared with a placement from scratch, its markers with the
document, and the list's rows with those of a list built afresh on the same document.
"""

import numpy as np
import pytest
from app_driver import load_pair_with_ramp, settle
from PySide6.QtCore import Qt

from morph_app.gui.common.label_layer import ViewToScene
from morph_app.gui.curves.canvas import MARKER_SIZE
from morph_app.gui.curves.landmark_list import LandmarkList
from morph_app.model import palette
from morph_app.model.curves import edits
from morph_app.model.labels import KERNEL_FROM, place_labels

N_PAIRS = 150  # 300 labels: the kernel's (and its update's) side of place_labels


def _drawn(qtbot, window):
    settle(qtbot, window)
    qtbot.waitUntil(lambda: not window.canvas._marker_timer.isActive(), timeout=5000)
    window.landmark_list.flush()
    qtbot.wait(20)


def _scratch_labels(canvas):
    """The label corners a placement from scratch gives for what the canvas shows."""
    doc = canvas.doc
    starts = [c.points[0][:2] for c in (doc.source, doc.target) if c is not None]
    others = ViewToScene(canvas.view_box)(np.array(starts))
    texts = canvas.shown_labels()
    sizes = canvas._label_layer.sizes(texts)
    return place_labels(canvas.marker_pixels(), sizes, MARKER_SIZE / 2,
                        other_markers=others)


def _expected_texts(doc):
    crossing = doc.crossing()
    out = []
    for i, p in enumerate(doc.landmarks):
        for side in (0, 1):
            matched = p.matched or side == 0
            out.append(palette.label_for(i) + ("" if matched else "?")
                       + ("!" if i in crossing else ""))
    return out


def _check_canvas(canvas):
    doc = canvas.doc
    assert canvas.shown_labels() == _expected_texts(doc)
    boxes = np.array(canvas.label_boxes())
    np.testing.assert_array_equal(boxes[:, :2], _scratch_labels(canvas))
    drawn = canvas.drawn_markers()
    assert [(i, side) for i, side, *_rest in drawn] == [
        (i, side) for i in range(len(doc.landmarks)) for side in (0, 1)]
    expected = []
    for i in range(len(doc.landmarks)):
        s0, s1 = doc.pair_params(i)
        expected += [doc.source.sample([s0])[0], doc.target.sample([s1])[0]]
    np.testing.assert_allclose([xy for _i, _s, xy, _sym, _p in drawn], expected, atol=1e-12)
    crossing = doc.crossing()
    for i, side, _xy, symbol, marker_pen in drawn:
        matched = doc.landmarks[i].matched
        assert symbol == ("o" if side == 0 else ("t" if matched else "t1"))
        assert marker_pen.widthF() == (2.5 if i in crossing else 1.5)
        dashed = marker_pen.style() == Qt.PenStyle.DashLine
        assert dashed == (side == 1 and not matched)


def _rows(table):
    out = []
    for i in range(table.rowCount()):
        row = []
        for col in range(table.columnCount()):
            it = table.item(i, col)
            row.append((it.text(), it.toolTip(), it.foreground().color().name(),
                        int(it.flags().value)))
        out.append(row)
    return out


def _check_list(window, qtbot):
    fresh = LandmarkList(window.doc, lambda _edit: None)
    qtbot.addWidget(fresh)
    fresh.set_audit(window.landmark_list.audit)
    fresh.set_audit_stale(window.landmark_list.audit_stale)
    assert _rows(window.landmark_list.table) == _rows(fresh.table)
    assert window.landmark_list.table.rowCount() == len(window.doc.landmarks)


@pytest.fixture
def many(window, qtbot, curves):
    load_pair_with_ramp(qtbot, window, *curves, N_PAIRS)
    _drawn(qtbot, window)
    assert 2 * N_PAIRS >= KERNEL_FROM
    return window


def test_every_edit_kind_shows_what_a_full_redraw_shows(many, qtbot):
    window = many
    doc, canvas = window.doc, window.canvas
    _check_canvas(canvas)
    _check_list(window, qtbot)
    steps = [
        lambda: edits.move_landmark(doc, 70, 1, 0.5 * (doc.landmarks[69].s1
                                                       + doc.landmarks[70].s1)),
        lambda: edits.move_landmark(doc, 30, 0, doc.landmarks[30].s0 + 0.002),
        lambda: edits.move_landmark(doc, 40, 1, doc.landmarks[41].s1 + 0.002),  # crossing
        lambda: edits.add_landmark(doc, 0.333),  # the landmark tool: unmatched, at the end
        lambda: edits.remove_landmark(doc, 75),
        lambda: edits.move_landmark(doc, len(doc.landmarks) - 1, 1, 0.4),  # matches it
        lambda: edits.remove_landmark(doc, 0),
    ]
    for step in steps:
        window.push(step())
        _drawn(qtbot, window)
        _check_canvas(canvas)
        _check_list(window, qtbot)
    assert doc.crossing()  # the crossing pair was flagged through the later edits
    for _ in range(3):
        window.undo_stack.undo()
        _drawn(qtbot, window)
        _check_canvas(canvas)
        _check_list(window, qtbot)


def test_a_refused_number_puts_the_cell_back(many, qtbot):
    window = many
    table = window.landmark_list.table
    before = table.item(12, 2).text()
    messages = []
    window.landmark_list.sigMessage.connect(messages.append)
    table.item(12, 2).setText("not a number")
    assert messages and "is not a number" in messages[-1]
    assert table.item(12, 2).text() == before
    table.item(12, 1).setText("1.5")
    assert "lie in [0, 1]" in messages[-1]
    assert table.item(12, 1).text() == f"{window.doc.landmarks[12].s0:.4f}"


def test_the_selected_row_moves_with_its_pair_and_the_list_follows_every_edit(many, qtbot):
    """The selection stays on its pair when a row above it goes or comes back (a removed
    or inserted model row, as QTableWidget's removeRow and insertRow did), and the rows
    equal a fresh list's through a delete-all, its undo, an edit typed in a cell and a
    pair added to an empty list."""
    window = many
    doc, lst = window.doc, window.landmark_list
    lst.table.selectRow(50)
    assert lst.selected_rows() == [50] and window.canvas.selected_landmark == 50
    window.push(edits.remove_landmark(doc, 10))
    _drawn(qtbot, window)
    assert lst.selected_rows() == [49] and window.canvas.selected_landmark == 49
    window.undo_stack.undo()
    _drawn(qtbot, window)
    assert lst.selected_rows() == [50]
    _check_list(window, qtbot)
    lst.table.item(7, 1).setText("0.0")  # s0 of pair h typed: it moves before pair a
    _drawn(qtbot, window)
    assert doc.landmarks[7].s0 == 0.0
    _check_list(window, qtbot)
    assert lst.table.item(7, 3).text() == "crossing!"
    lst._clear()
    _drawn(qtbot, window)
    assert lst.table.rowCount() == 0 and lst.selected_rows() == []
    _check_list(window, qtbot)
    window.undo_stack.undo()
    _drawn(qtbot, window)
    assert lst.table.rowCount() == N_PAIRS
    _check_list(window, qtbot)
    lst._clear()
    window.push(edits.add_landmark(doc, 0.4))
    _drawn(qtbot, window)
    assert lst.table.rowCount() == 1
    assert lst.table.item(0, 3).text() == "unmatched (predicted)"
    _check_list(window, qtbot)
