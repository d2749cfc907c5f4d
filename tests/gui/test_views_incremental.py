"""Issue 33 item 7: the views that show every landmark (the canvas's markers and labels,
the morph view's markers and labels, the warp plot's crosses, the landmark list) update
what an edit changed, and what they show is what they show when drawn from scratch.

Each edit kind (a target or a source marker dragged, a pair added, one deleted from the
middle, undo, redo) is pushed through the window; right after it, before its solve's
result arrives, each view's drawn state is read, then the view is drawn again from empty
items and a fresh label placement, and the two must be equal.
"""

import numpy as np
import pytest
from app_driver import load_pair_with_ramp, settle

from morph_app.gui.curves.landmark_audit import BAR_ROLE, FLAG_ROLE, STALE_ROLE
from morph_app.gui.curves.landmark_list import LandmarkList
from morph_app.model.curves import edits
from morph_app.model.curves.audit_state import AuditRow, AuditView

N_PAIRS = 150

FIELDS = ("x", "y", "size", "symbol", "pen", "visible", "data", "hovered")


def _records(item):
    """What a scatter item draws: its points' records (styles by object identity)."""
    d = item.data
    out = {name: d[name].tolist() for name in FIELDS if name != "pen"}
    out["pen"] = [None if p is None else id(p) for p in d["pen"].tolist()]
    out["brush"] = [None if b is None else id(b) for b in d["brush"].tolist()]
    out["sourceRect"] = d["sourceRect"].tolist()
    return out


def _labels(view):
    layer = view._label_layer
    return layer.texts(), layer.boxes(), layer.leaders().tolist()


def _canvas_state(window):
    canvas = window.canvas
    return ({key: _records(item) for key, item in canvas._marker_items.items()},
            _labels(canvas), _records_of_lines(canvas._lines))


def _records_of_lines(item):
    x, y = item.getData()
    return None if x is None else (np.asarray(x).tolist(), np.asarray(y).tolist())


def _canvas_from_scratch(window):
    canvas = window.canvas
    canvas._marker_drawn.clear()
    for item in canvas._marker_items.values():
        item.clear()
    canvas._label_layer._placer.reset()
    canvas._draw_landmarks()


def _morph_state(window):
    view = window.morph_view
    return _records(view._landmarks), _labels(view), view._s0s


def _morph_from_scratch(window):
    view = window.morph_view
    view._landmarks.clear()
    view._label_layer._placer.reset()
    view.redraw()


def _warp_state(window):
    plot = window.warp_plot
    return _records(plot.targets), _records(plot.predicted)


def _warp_from_scratch(window):
    plot = window.warp_plot
    plot.targets.clear()
    plot.predicted.clear()
    plot._refresh()


def _check_views(window):
    """Each view's incremental state against the same view drawn from scratch."""
    window.warp_plot._refresh()  # what its timer does a few ms after the edit
    for state, scratch in ((_canvas_state, _canvas_from_scratch),
                           (_morph_state, _morph_from_scratch),
                           (_warp_state, _warp_from_scratch)):
        incremental = state(window)
        scratch(window)
        assert state(window) == incremental, scratch.__name__


def _check_morph_colours(window):
    """The morph view's markers in their pairs' parameter colours, computed afresh (the
    view keeps each s0's brush from edit to edit)."""
    from morph_app.gui.common.style import qcolor
    from morph_app.model import palette

    view = window.morph_view
    s0s = [p.s0 for p in window.doc.landmarks]
    brushes = view._landmarks.data["brush"].tolist()
    if not brushes:
        return
    expected = [qcolor(c).name() for c in palette.parameter_colors(s0s, False)]
    assert len(brushes) % len(s0s) == 0
    assert [b.color().name() for b in brushes] == expected * (len(brushes) // len(s0s))


def _expected_warp_points(doc):
    params = np.array([doc.pair_params(i) for i in range(len(doc.landmarks))])
    matched = np.array([p.matched for p in doc.landmarks])
    return params[matched], params[~matched]


@pytest.fixture
def many(window, qtbot, curves):
    load_pair_with_ramp(qtbot, window, *curves, N_PAIRS)
    settle(qtbot, window)
    qtbot.waitUntil(lambda: window.doc.output is not None
                    and len(window.morph_view._s0s) == N_PAIRS, timeout=10000)
    window.warp_plot._refresh()
    return window


def test_each_edit_kind_draws_what_drawing_from_scratch_draws(many, qtbot):
    window = many
    doc = window.doc
    _check_views(window)
    steps = [
        lambda: window.push(edits.move_landmark(
            doc, 70, 1, 0.5 * (doc.landmarks[69].s1 + doc.landmarks[70].s1))),
        lambda: window.push(edits.move_landmark(doc, 30, 0, doc.landmarks[30].s0 + 0.002)),
        lambda: window.push(edits.add_landmark(doc, 0.333)),  # unmatched, at the end
        lambda: window.push(edits.remove_landmark(doc, 75)),
        window.undo_stack.undo,  # the pair comes back in the middle
        window.undo_stack.undo,
        window.undo_stack.redo,
        lambda: window.push(edits.remove_landmark(doc, 0)),
    ]
    for step in steps:
        step()  # no events processed: the views show the edit, not its result yet
        _check_views(window)
        # the crosses are the document's pairs (unmatched: their predicted partner)
        lo, hi = _expected_warp_points(doc)
        np.testing.assert_allclose(window.warp_plot.targets.data[["x", "y"]].tolist(), lo)
        np.testing.assert_allclose(window.warp_plot.predicted.data[["x", "y"]].tolist()
                                   or np.zeros((0, 2)), hi.reshape(-1, 2))
        assert window.morph_view._s0s == tuple(p.s0 for p in doc.landmarks)
        _check_morph_colours(window)
        settle(qtbot, window)
        qtbot.wait(20)
        _check_views(window)  # and after the result


def test_pair_param_array_is_kept_per_state(many):
    doc = many.doc
    a = doc.pair_param_array()
    assert doc.pair_param_array() is a  # the same state: the same arrays
    assert not a[0].flags.writeable and not a[1].flags.writeable
    many.push(edits.add_landmark(doc, 0.5))
    b = doc.pair_param_array()
    assert b is not a and len(b[0]) == len(a[0]) + 1
    np.testing.assert_array_equal(b[0][:-1], a[0])
    assert b[0][-1, 1] == doc.pair_params(len(doc.landmarks) - 1)[1]


def _rows(table):
    out = []
    for i in range(table.rowCount()):
        row = []
        for col in range(table.columnCount()):
            it = table.item(i, col)
            row.append((it.text(), it.toolTip(), it.foreground().color().name(),
                        int(it.flags().value),
                        [it.data(role) for role in (BAR_ROLE, FLAG_ROLE, STALE_ROLE)]))
        out.append(row)
    return out


def _audit(doc):
    pairs = tuple((p.s0, p.s1) for p in doc.landmarks if p.matched)
    rows = {i: AuditRow(i, 0.01 * i, 0.0, 0.001, 0.0, 0.0, False, i / len(doc.landmarks),
                        i == 3) for i, p in enumerate(doc.landmarks) if p.matched}
    return AuditView(1, pairs, rows, 1.0, 0.1)


def test_the_list_greys_and_clears_every_audited_row_at_once(many, qtbot):
    window = many
    lst = window.landmark_list
    changes = []
    lst.table.model().dataChanged.connect(
        lambda tl, br, _roles=(): changes.append((tl.row(), br.row(), br.column())))
    for audit, stale in ((_audit(window.doc), False), (None, False),
                         (_audit(window.doc), False), (lst.audit, True)):
        changes.clear()
        lst.set_audit(audit) if not stale else lst.set_audit_stale(True)
        fresh = LandmarkList(window.doc, lambda _edit: None)
        qtbot.addWidget(fresh)
        fresh.set_audit(lst.audit)
        fresh.set_audit_stale(lst.audit_stale)
        assert _rows(lst.table) == _rows(fresh.table)
        # the views were told once, of every row (every one is audited)
        assert changes == [(0, N_PAIRS - 1, lst.table.columnCount() - 1)]


def test_an_edit_that_drops_the_audit_removes_one_row_and_tells_the_views_once(many, qtbot):
    window = many
    lst, doc = window.landmark_list, window.doc
    window.audit._show(_audit(doc))  # what a finished audit does
    assert lst.audit is not None
    model = lst.table.model()
    removed, changes = [], []
    model.rowsRemoved.connect(lambda _parent, first, last: removed.append((first, last)))
    model.dataChanged.connect(
        lambda tl, br, _roles=(): changes.append((tl.row(), br.row(), tl.column(),
                                                  br.column())))
    window.push(edits.remove_landmark(doc, 40))  # the audited pairs change: bars go
    lst.flush()
    assert lst.audit is None
    fresh = LandmarkList(doc, lambda _edit: None)
    qtbot.addWidget(fresh)
    assert _rows(lst.table) == _rows(fresh.table)
    # the deleted pair's row goes (no other row is removed or rebuilt); the views hear of
    # the renamed rows' names and of the rows whose bars went, once each
    assert removed == [(40, 40)]
    assert changes == [(40, N_PAIRS - 2, 0, 0), (0, N_PAIRS - 2, 0, 4)]
