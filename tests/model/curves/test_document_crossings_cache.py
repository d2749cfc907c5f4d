"""Document.crossings is computed once per document state and follows every edit."""

import numpy as np

from morph_app.core.curve import Curve
from morph_app.model.curves import document as document_module
from morph_app.model.curves import edits
from morph_app.model.curves.document import Document, LandmarkPair


def _circle(closed: bool) -> Curve:
    t = np.linspace(0, 1, 40, endpoint=not closed)
    return Curve(np.c_[np.cos(2 * np.pi * t), np.sin(2 * np.pi * t)], closed=closed)


def _counting(monkeypatch):
    calls = []
    real = document_module.find_crossings

    def counted(pairs, closed):
        calls.append(closed)
        return real(pairs, closed)

    monkeypatch.setattr(document_module, "find_crossings", counted)
    return calls


def test_one_computation_per_state(monkeypatch):
    calls = _counting(monkeypatch)
    doc = Document()
    c = _circle(False)
    doc.apply({"source": c, "target": c,
               "landmarks": (LandmarkPair(0.2, 0.5), LandmarkPair(0.4, 0.3))})
    first = doc.crossings()
    assert doc.crossings() is first and doc.crossing() == {0, 1}
    assert len(calls) == 1
    doc.apply(edits.change_settings(doc, lam=2.0).changes)  # landmarks untouched
    assert doc.crossings() is first and len(calls) == 1


def test_follows_landmark_edits_and_undo(monkeypatch):
    calls = _counting(monkeypatch)
    doc = Document()
    c = _circle(False)
    doc.apply({"source": c, "target": c,
               "landmarks": (LandmarkPair(0.2, 0.5), LandmarkPair(0.4, 0.3))})
    assert doc.crossing() == {0, 1}
    old = doc.apply(edits.move_landmark(doc, 1, 1, 0.7).changes)
    assert doc.crossing() == set() and not doc.crossings()
    doc.apply(old)  # undo: an earlier tuple comes back
    assert doc.crossing() == {0, 1}
    assert len(calls) == 3


def test_follows_the_curves_closedness():
    """The same landmarks cross on open curves and not on closed ones (a cyclic shift)."""
    doc = Document()
    pairs = (LandmarkPair(0.1, 0.6), LandmarkPair(0.4, 0.9), LandmarkPair(0.7, 0.2))
    doc.apply({"source": _circle(False), "target": _circle(False), "landmarks": pairs})
    assert doc.crossing() == {2}  # the last target belongs before the first two
    doc.apply({"source": _circle(True), "target": _circle(True)})
    assert doc.landmarks is pairs and doc.crossing() == set()
    doc.apply({"source": _circle(False), "target": _circle(False)})
    assert doc.crossing() == {2}
