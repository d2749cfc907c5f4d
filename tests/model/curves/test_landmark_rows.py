"""What the landmark list's rows show, Qt-free (:mod:`morph_app.model.curves.landmark_rows`):
the words, colours and tooltips of each cell, and the rows an edit changes."""

import numpy as np

import morph_app as ma
from morph_app.model.curves import edits
from morph_app.model.curves.audit_state import AuditRow, AuditView
from morph_app.model.curves.document import Document, LandmarkPair
from morph_app.model.curves.landmark_rows import (
    COST,
    CROSSING_RGB,
    PAIR,
    PREDICTED_RGB,
    S0,
    S1,
    STALE_RGB,
    STALE_WORDS,
    STATE,
    LandmarkRows,
    removed_at,
)


def _doc(pairs):
    t = np.linspace(0, 1, 40)
    doc = Document()
    doc.apply({"source": ma.Curve(np.c_[t, np.sin(2 * t)]),
               "target": ma.Curve(np.c_[t, np.cos(2 * t)]), "landmarks": tuple(pairs)})
    return doc


def _audit(doc, flagged=None, contradictory=None):
    pairs = tuple((p.s0, p.s1) for p in doc.landmarks if p.matched)
    rows = {i: AuditRow(i, 0.1 * (i + 1), 0.0, 0.5, 0.0, 0.0, i == contradictory,
                        (i + 1) / len(doc.landmarks), i == flagged)
            for i, p in enumerate(doc.landmarks) if p.matched}
    return AuditView(1, pairs, rows, 2.0, 0.1)


def _rows(doc, audit=None, stale=False):
    return LandmarkRows.of(doc, doc.crossings(), audit, stale)


def test_the_cells_of_matched_unmatched_and_crossing_pairs():
    doc = _doc([LandmarkPair(0.2, 0.3), LandmarkPair(0.5), LandmarkPair(0.6, 0.5),
                LandmarkPair(0.7, 0.4)])  # pairs c and d cross
    rows = _rows(doc)
    assert len(rows) == 4
    assert [rows.text(i, PAIR) for i in range(4)] == ["a", "b", "c", "d"]
    assert rows.text(0, S0) == "0.2000" and rows.text(0, S1) == "0.3000"
    assert rows.text(1, S1) == f"{doc.pair_params(1)[1]:.4f}"  # the predicted partner
    assert [rows.text(i, STATE) for i in range(4)] == [
        "matched", "unmatched (predicted)", "crossing!", "crossing!"]
    assert rows.colour(0, S1) is None and rows.tooltip(0, S1) == ""
    assert rows.colour(1, S1) == PREDICTED_RGB and "Predicted" in rows.tooltip(1, S1)
    assert rows.colour(1, S0) is None
    for col in (PAIR, S0, S1, STATE):
        assert rows.colour(2, col) == CROSSING_RGB
        assert rows.tooltip(2, col).startswith(doc.crossings().message)
    assert rows.text(0, COST) == "" and "after the audit" in rows.tooltip(0, COST)
    assert rows.cost_bar(0) == (None, False, False)


def test_the_audit_in_the_state_and_cost_cells_and_greyed_when_stale():
    doc = _doc([LandmarkPair(0.2, 0.3), LandmarkPair(0.5, 0.55), LandmarkPair(0.8, 0.7),
                LandmarkPair(0.9)])
    audit = _audit(doc, flagged=1, contradictory=2)
    rows = _rows(doc, audit)
    assert [rows.text(i, STATE) for i in range(4)] == [
        "matched", "costs far more!", "contradictory?", "unmatched (predicted)"]
    assert [rows.text(i, COST) for i in range(4)] == ["0.1", "0.2", "0.3", ""]
    assert rows.cost_bar(1) == (0.5, True, False)
    assert rows.tooltip(1, COST) == audit.rows[1].tooltip(2.0)
    stale = _rows(doc, audit, stale=True)
    assert stale.colour(0, STATE) == STALE_RGB and stale.colour(0, COST) == STALE_RGB
    assert stale.colour(0, S0) is None
    assert stale.tooltip(0, STATE) == STALE_WORDS
    assert stale.tooltip(0, COST) == STALE_WORDS + "\n\n" + audit.rows[0].tooltip(2.0)
    assert stale.cost_bar(0)[2] is True and stale.cost_bar(3) == (None, False, False)
    # only the audited rows change when the audit greys
    np.testing.assert_array_equal(stale.changed_from(rows), [0, 1, 2])
    # an audit of other pairs is not shown
    moved = _doc([LandmarkPair(0.2, 0.35), *doc.landmarks[1:]])
    assert _rows(moved, audit).audited == [None] * 4


def test_changed_rows_and_a_deleted_or_restored_row():
    doc = _doc([LandmarkPair(0.1 * k, 0.1 * k + 0.02) for k in range(1, 9)])
    before = _rows(doc)
    pairs = doc.landmarks
    doc.apply(edits.remove_landmark(doc, 3).changes)
    assert removed_at(pairs, doc.landmarks) == 3
    assert removed_at(doc.landmarks, pairs) is None
    after = _rows(doc)
    # the rows past the deleted one moved up with their pairs: only their names differ,
    # and those are computed from the index
    assert not len(after.changed_from(before.without(3)))
    assert [after.text(i, PAIR) for i in range(3, 7)] == ["d", "e", "f", "g"]
    assert after.text(3, S0) == "0.5000"
    back = before.without(3).with_new_row(3)
    np.testing.assert_array_equal(before.changed_from(back), [3])  # the new row is built
    doc.apply(edits.move_landmark(doc, 5, 1, 0.75).changes)
    np.testing.assert_array_equal(_rows(doc).changed_from(after), [5])
