"""The landmark audit of shapes of several parts: counts and costs per pair of parts."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import morph_app as ma
from morph_app.core.parts_audit import audit_shape_landmarks

sys.path.insert(0, str(Path(__file__).resolve().parent))
from letter_shapes import digit_8, letter_b  # noqa: E402

N = 32
SETTINGS = dict(n_samples=N, lam=5.0)


@pytest.fixture(scope="module")
def shapes():
    return ([ma.Curve(p, closed=True) for p in letter_b()],
            [ma.Curve(p, closed=True) for p in digit_8(scale=1.2)])


# two landmarks on the outlines, one on the upper holes, one far off on the lower holes
ROWS = [((0, 0.0), (0, 0.05)), ((1, 0.25), (1, 0.3)), ((0, 0.5), (0, 0.45)),
        ((2, 0.1), (2, 0.6))]


@pytest.fixture(scope="module")
def audit(shapes):
    return audit_shape_landmarks(*shapes, ROWS, **SETTINGS)


def test_counts_are_per_pair_of_parts(audit):
    assert audit.counts() == {(0, 0): 2, (1, 1): 1, (2, 2): 1}
    assert [p.pair for p in audit] == [(0, 0), (1, 1), (2, 2)]
    assert audit.for_pair((0, 0)).rows == (0, 2) and audit.for_pair((1, 2)) is None
    assert audit.n_landmarks == 4 and len(audit.costs) == 4


def test_each_pairs_costs_are_its_own_match_audited_alone(shapes, audit):
    src, tgt = shapes
    for part in audit:
        rows = np.array([[ROWS[k][0][1], ROWS[k][1][1]] for k in part.rows])
        alone = ma.audit_landmarks(src[part.source_part], tgt[part.target_part], rows,
                                   rotation=False, **SETTINGS)
        np.testing.assert_allclose(part.costs, alone.costs, rtol=1e-9, atol=1e-12)
        assert part.audit.energy == pytest.approx(alone.energy, rel=1e-9)
        assert part.total_cost == pytest.approx(float(alone.costs.sum()), rel=1e-9)
    # the costs in the order given gather every pair's
    np.testing.assert_allclose(audit.costs[[0, 2]], audit.for_pair((0, 0)).costs)


def test_a_landmark_where_the_parts_already_go_costs_less_than_one_far_off(shapes):
    src, tgt = shapes
    free = ma.match(src[1], tgt[1], rotation=False, n_samples=N).warp(0.25)
    near = ((1, 0.25), (1, float(free)))
    far = ((1, 0.25), (1, float((free + 0.45) % 1.0)))
    audit = audit_shape_landmarks(*shapes, [near], **SETTINGS)
    dear = audit_shape_landmarks(*shapes, [far], **SETTINGS)
    assert audit.costs[0] < 0.1 * dear.costs[0]


def test_the_order_of_the_landmarks_does_not_change_a_pairs_audit(shapes, audit):
    order = [3, 2, 1, 0]
    again = audit_shape_landmarks(*shapes, [ROWS[k] for k in order], **SETTINGS)
    np.testing.assert_allclose(again.costs, audit.costs[order], rtol=1e-9, atol=1e-12)
    assert again.counts() == audit.counts()


def test_contradictory_landmarks_are_named_by_their_place_in_the_list(shapes):
    """Landmarks where each pair's free match goes, and two that send a point half way
    round (a hole) and a quarter of the way round (the outline): those two are flagged."""
    src, tgt = shapes

    def free(i, s):
        return float(ma.match(src[i], tgt[i], rotation=False, n_samples=N).warp(s))

    rows = [((0, 0.0), (0, free(0, 0.0))), ((1, 0.0), (1, (free(1, 0.0) + 0.5) % 1.0)),
            ((2, 0.3), (2, free(2, 0.3))), ((0, 0.25), (0, (free(0, 0.0) + 0.75) % 1.0))]
    audit = audit_shape_landmarks(*shapes, rows, **SETTINGS)
    assert audit.contradictory == [1, 3]
    assert audit.for_pair((1, 1)).audit.contradictory == [0]   # its own first row
    assert audit.for_pair((0, 0)).audit.contradictory == [1]
    assert audit.for_pair((2, 2)).audit.contradictory == []


def test_table_and_dict(audit):
    text = audit.table()
    assert "source part 0 -> target part 0: 2 landmarks" in text
    assert "source part 2 -> target part 2: 1 landmark," in text
    doc = audit.as_dict()
    assert [d["pair"] for d in doc["pairs"]] == [[0, 0], [1, 1], [2, 2]]
    assert doc["pairs"][0]["landmarks"] == [0, 2] and doc["pairs"][0]["count"] == 2


@pytest.mark.parametrize("rows, words", [
    ([((5, 0.0), (0, 0.0))], "source part 5 is not one of 0..2"),
    ([((0, 0.0), (0, 0.0)), ((0, 0.2), (1, 0.2))], "source part 0 is pinned twice"),
    ([((0, 1.5), (0, 0.0))], "source part 0 -> target part 0"),
    ("nonsense", "part landmarks must be rows"),
])
def test_bad_landmarks_are_refused_before_any_solve(shapes, rows, words):
    with pytest.raises(ma.InputError, match=words):
        audit_shape_landmarks(*shapes, rows, n_samples=N)


def test_no_landmarks_no_pairs(shapes):
    audit = audit_shape_landmarks(*shapes, [], n_samples=N)
    assert len(audit) == 0 and audit.table() == "no part landmarks"
    assert ma.audit_shape_landmarks is audit_shape_landmarks
