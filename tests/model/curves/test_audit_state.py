"""The app's audit rows: the core's numbers per document pair, the costliest-pair flag."""

import numpy as np
import pytest

import morph_app as ma
from morph_app.model.curves.audit_state import audit_request, costliest_outlier, run_audit
from morph_app.model.curves.document import Document, LandmarkPair
from morph_app.model.curves.solve import compute_output
from morph_app.model.curves.suggestion_state import Pending


def test_outlier_rule():
    assert costliest_outlier([0.01, 0.012, 0.2], energy=1.0) == 2
    assert costliest_outlier([0.01, 0.012, 0.03], energy=1.0) is None   # not 3× the median
    assert costliest_outlier([0.001, 0.0, 0.05], energy=1.0) is None    # under 10 % of E
    assert costliest_outlier([0.9], energy=1.0) is None                 # nothing to compare


def _doc():
    t = np.linspace(0, 1, 60)
    a = ma.Curve(np.c_[t, np.sin(2 * np.pi * t)])
    b = ma.Curve(np.c_[t, np.sin(2 * np.pi * t ** 1.5)])
    doc = Document()
    # b(φ(s)) = a(s) with φ(s) = s^(2/3); the last pair is misplaced
    pairs = [LandmarkPair(0.25, float(0.25 ** (2 / 3))), LandmarkPair(0.5),  # unmatched
             LandmarkPair(0.75, float(0.75 ** (2 / 3))), LandmarkPair(0.4, 0.9)]  # wrong
    doc.apply({"source": a, "target": b, "landmarks": tuple(pairs),
               "settings": doc.settings.replace(lam=20.0, n_samples=60)})
    return doc


def test_rows_are_the_core_audit_keyed_by_document_index():
    doc = _doc()
    out = compute_output(1, doc.solve_request(with_baseline=False))
    req = audit_request(out, doc.landmarks)
    assert req.indices == (0, 2, 3)
    view = run_audit(req)
    core = ma.audit_landmarks(doc.source, doc.target, [(0.25, doc.landmarks[0].s1),
                              (0.75, doc.landmarks[2].s1), (0.4, 0.9)], lam=20.0,
                              n_samples=60)
    assert set(view.rows) == {0, 2, 3}
    for k, i in enumerate((0, 2, 3)):
        assert view.rows[i].cost == pytest.approx(core.rows[k].cost, rel=1e-9, abs=1e-12)
    assert view.flagged() == 3
    assert view.rows[3].fraction == 1.0
    assert "flagged" in view.rows[3].tooltip(view.energy)


def test_stale_and_preview_outputs_are_not_audited():
    doc = _doc()
    out = compute_output(1, doc.solve_request(with_baseline=False))
    moved = doc.landmarks[:1] + (LandmarkPair(0.3, 0.3),) + doc.landmarks[2:]
    assert audit_request(out, moved) is None


def test_pending_accept_is_an_add_landmark_edit():
    class S:
        def __init__(self, s0, s1):
            self.s0, self.s1, self.confidence = s0, s1, 0.9

    doc = _doc()
    pend = Pending((S(0.1, 0.2), S(0.6, 0.7)), doc.source, doc.target)
    ghosts = pend.ghosts(doc)
    assert [g.letter for g in ghosts] == ["e", "f"]
    edit, rest = pend.accept(doc, 1)
    assert edit.kind == "add_landmark"
    assert edit.changes["landmarks"][-1] == LandmarkPair(0.6, 0.7)
    assert len(rest) == 1 and rest.items[0].s0 == 0.1
    assert len(pend.reject(0)) == 1
    with pytest.raises(ma.InputError):
        pend.accept(doc, 5)
