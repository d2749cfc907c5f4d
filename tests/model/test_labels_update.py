"""Issue 33 item 7: an edit updates the label placement instead of redoing it, and the
update is exactly the placement from scratch (the greedy rule of ``place_labels``).

A :class:`LabelPlacer` is driven through sequences of edits (one marker moved, a text that
grows, a marker dragged into a crowd and out again, the markers without labels moved, a
pan) and compared after each with :func:`place_labels` and with the plain-Python reference
of ``test_labels_kernel``.
"""

from __future__ import annotations

import numpy as np
import pytest
from reference.labels import reference_labels

from morph_app.core.errors import InputError
from morph_app.model.labels import (
    _CANDIDATES,
    KERNEL_FROM,
    UPDATE_UP_TO,
    LabelPlacer,
    _place_core,
    boxes_overlap,
    place_labels,
)


def _crowd(m, seed, closed=False):
    """Markers along a curve, denser than their labels fit (most go beyond everything)."""
    t = np.linspace(0, 1, m, endpoint=False)
    if closed:
        pts = np.c_[250 + 150 * np.cos(2 * np.pi * t), 250 + 120 * np.sin(2 * np.pi * t)]
    else:
        pts = np.c_[60 + 380 * t, 250 + 100 * np.sin(3 * np.pi * t)]
    rng = np.random.default_rng(seed)
    pts += rng.normal(0, 1.5, pts.shape)
    sizes = np.c_[rng.choice([9.0, 16.0, 23.0], m), np.full(m, 17.0)]
    return pts, sizes


def _no_overlap(corners, sizes, pts, r):
    boxes = [(x, y, w, h) for (x, y), (w, h) in zip(corners, sizes, strict=True)]
    order = np.argsort(corners[:, 0])
    for a, i in enumerate(order):
        for j in order[a + 1:]:
            if corners[j, 0] >= boxes[i][0] + boxes[i][2]:
                break
            assert not boxes_overlap(boxes[i], boxes[j])
    for b in boxes:
        near = np.abs(pts[:, 0] - b[0]) < 80
        for p in pts[near]:
            assert not boxes_overlap(b, (p[0] - r, p[1] - r, 2 * r, 2 * r))


@pytest.mark.parametrize("closed", [False, True])
def test_every_edit_gives_the_placement_from_scratch(closed):
    pts, sizes = _crowd(400, seed=3, closed=closed)
    others = pts[[0, -1]] + [[-9.0, 4.0], [7.0, -5.0]]
    placer = LabelPlacer()
    r = 6.5
    np.testing.assert_array_equal(placer.place(pts, sizes, r, other_markers=others),
                                  place_labels(pts, sizes, r, other_markers=others))
    rng = np.random.default_rng(7)
    for step in range(60):
        pts = pts.copy()
        k = int(rng.integers(len(pts)))
        if step % 7 == 3:  # a pair's label grows ("a" to "a?!")
            sizes = sizes.copy()
            sizes[k, 0] += 11.0
        elif step % 11 == 5:  # a curve's start square moves
            others = others + rng.normal(0, 6, others.shape)
        elif step % 13 == 8:  # two markers at once (a pair whose partner follows)
            pts[k] += rng.normal(0, 10, 2)
            pts[(k + 1) % len(pts)] += rng.normal(0, 10, 2)
        else:
            pts[k] += rng.normal(0, 12, 2)
        got = placer.place(pts, sizes, r, other_markers=others)
        np.testing.assert_array_equal(got, place_labels(pts, sizes, r, other_markers=others))
    _no_overlap(got, sizes, np.vstack([pts, others]), r)


def test_the_update_is_the_plain_greedy_rule():
    """Against the naive reference too (not only against the kernel it shares code with)."""
    pts, sizes = _crowd(120, seed=5)
    placer = LabelPlacer()
    placer.place(pts, sizes, 4.0)
    rng = np.random.default_rng(2)
    for _ in range(12):
        pts = pts.copy()
        k = int(rng.integers(len(pts)))
        pts[k] = pts[int(rng.integers(len(pts)))] + rng.normal(0, 3, 2)  # into a crowd
        np.testing.assert_array_equal(placer.place(pts, sizes, 4.0),
                                      reference_labels(pts, sizes, 4.0))


def test_a_marker_dragged_into_a_crowd_and_back_restores_the_labels():
    pts, sizes = _crowd(300, seed=11)
    placer = LabelPlacer()
    before = placer.place(pts, sizes, 6.5)
    moved = pts.copy()
    for target in np.linspace(pts[10], pts[150], 9):  # a drag across the curve
        moved[10] = target
        np.testing.assert_array_equal(placer.place(moved, sizes, 6.5),
                                      place_labels(moved, sizes, 6.5))
    np.testing.assert_array_equal(placer.place(pts, sizes, 6.5), before)


def test_an_update_reuses_the_spots_it_can():
    """One marker moved a little far from the rest: the labels elsewhere keep their
    spots, and the spots the kernel reports are the ones the corners show."""
    pts, sizes = _crowd(200, seed=1)
    pts[50] = [2000.0, 2000.0]  # a lone marker
    mk = np.ascontiguousarray(pts)
    none = np.zeros((0, 2))
    c0, ch0 = _place_core(mk, sizes, mk, 6.5, 2.0, _CANDIDATES, none, none, none,
                          np.zeros(0, dtype=np.int64), True)
    assert ch0[50] == 0  # right of its marker, nothing near
    moved = mk.copy()
    moved[50] += [3.0, 1.0]
    c1, ch1 = _place_core(moved, sizes, moved, 6.5, 2.0, _CANDIDATES, mk, sizes, c0, ch0,
                          False)
    np.testing.assert_array_equal(c1, place_labels(moved, sizes, 6.5))
    np.testing.assert_array_equal(ch1, ch0)
    np.testing.assert_array_equal(c1[50] - c0[50], [3.0, 1.0])
    same = np.ones(len(pts), bool)
    same[50] = False
    np.testing.assert_array_equal(c1[same], c0[same])


def test_a_pan_and_a_new_count_place_from_scratch():
    pts, sizes = _crowd(200, seed=4)
    placer = LabelPlacer()
    placer.place(pts, sizes, 6.5)
    panned = pts * 1.5 + [30.0, -12.0]  # every marker moved (> UPDATE_UP_TO)
    assert len(pts) > UPDATE_UP_TO
    np.testing.assert_array_equal(placer.place(panned, sizes, 6.5),
                                  place_labels(panned, sizes, 6.5))
    fewer, fewer_sizes = panned[:150], sizes[:150]
    np.testing.assert_array_equal(placer.place(fewer, fewer_sizes, 6.5),
                                  place_labels(fewer, fewer_sizes, 6.5))
    np.testing.assert_array_equal(placer.place(fewer, fewer_sizes, 5.0),
                                  place_labels(fewer, fewer_sizes, 5.0))
    few = fewer[:KERNEL_FROM - 1]
    np.testing.assert_array_equal(placer.place(few, fewer_sizes[:len(few)], 5.0),
                                  place_labels(few, fewer_sizes[:len(few)], 5.0))


def test_bad_input_is_refused():
    placer = LabelPlacer()
    with pytest.raises(InputError):
        placer.place([[0.0, 0.0]], [[1.0, 1.0], [1.0, 1.0]], 2.0)
    with pytest.raises(InputError):
        placer.place([[np.nan, 0.0]], [[1.0, 1.0]], 2.0)
    with pytest.raises(InputError):
        place_labels([[0.0, 0.0]], [[1.0, 1.0]], 2.0, other_markers=[[np.inf, 0.0]])


@pytest.mark.parametrize("closed", [False, True])
def test_pairs_deleted_and_added_give_the_placement_from_scratch(closed):
    """A pair deleted from the middle (its two labels go, the later ones are renamed and
    change width) or added at the end: matched by marker position, still exact."""
    from morph_app.model.labels import _update_of

    pts, sizes = _crowd(400, seed=8, closed=closed)
    others = pts[[0, -1]] + [[-9.0, 4.0], [7.0, -5.0]]
    placer = LabelPlacer()
    placer.place(pts, sizes, 6.5, other_markers=others)
    rng = np.random.default_rng(5)
    for step in range(16):
        if step % 2 == 0:  # delete the pair of labels 2k, 2k + 1
            k = 2 * int(rng.integers(len(pts) // 2))
            pts = np.delete(pts, [k, k + 1], axis=0)
            sizes = np.delete(sizes, [k, k + 1], axis=0)
            sizes[k::3, 0] += 5.0  # renamed: some later labels are wider now,
            sizes[k + 1::3, 0] = np.maximum(sizes[k + 1::3, 0] - 4.0, 6.0)  # some narrower
        else:  # add a pair at the end, its two markers somewhere on the curve
            j = int(rng.integers(len(pts)))
            pts = np.vstack([pts, pts[j] + rng.normal(0, 4, (2, 2))])
            sizes = np.vstack([sizes, [[16.0, 17.0], [23.0, 17.0]]])
        markers = np.vstack([pts, others])
        assert _update_of(placer._last, pts, sizes, markers, 6.5, 2.0) is not None
        got = placer.place(pts, sizes, 6.5, other_markers=others)
        np.testing.assert_array_equal(got, place_labels(pts, sizes, 6.5, other_markers=others))
    _no_overlap(got, sizes, np.vstack([pts, others]), 6.5)


def test_markers_matched_in_order():
    from morph_app.model.labels import _match_in_order

    old = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0], [2.0, 2.0]])
    new = np.array([[1.0, 1.0], [1.0, 1.0], [5.0, 5.0], [2.0, 2.0], [0.0, 0.0]])
    np.testing.assert_array_equal(_match_in_order(old, new), [1, 2, -1, 3, -1])


def test_the_witnesses_are_hints_a_wrong_one_changes_nothing():
    """Each spot a label tried and found taken names a box that overlaps it; an update
    asks those boxes first, and witnesses that name the wrong boxes (or none) give the
    same placement, the one from scratch."""
    pts, sizes = _crowd(600, seed=11)
    placer = LabelPlacer()
    corners = placer.place(pts, sizes, 6.5)
    *_rest, choice, witness = placer._last
    markers = placer._last[2]
    n_markers = len(markers)
    r, half = 6.5, 1.0
    box = np.r_[markers[:, 0] - r - half, markers[:, 1] - r - half]
    assert (choice < 0).sum() > len(pts) // 4  # many go beyond everything
    from morph_app.model.labels import _spot

    tried = 0
    for i in range(0, len(pts), 7):
        for j in np.flatnonzero(witness[i] >= 0).tolist():
            b = int(witness[i, j])
            assert b < n_markers + i  # a box before the label
            qx, qy = _spot(pts[i, 0], pts[i, 1], sizes[i, 0], sizes[i, 1], r, 2.0,
                           _CANDIDATES, j)
            if b < n_markers:
                other = (box[b], box[n_markers + b], 2 * r + 2.0, 2 * r + 2.0)
            else:
                k = b - n_markers
                other = (corners[k, 0] - half, corners[k, 1] - half, sizes[k, 0] + 2.0,
                         sizes[k, 1] + 2.0)
            assert boxes_overlap((qx, qy, sizes[i, 0], sizes[i, 1]), other)
            tried += 1
    assert tried > 1000
    rng = np.random.default_rng(2)
    for wrong in (np.full_like(witness, -1),
                  rng.integers(-1, n_markers + len(pts), witness.shape).astype(witness.dtype)):
        placer._last = placer._last[:-1] + (wrong,)
        moved = np.delete(pts, [300, 301], axis=0)
        renamed = np.delete(sizes, [300, 301], axis=0)
        renamed[300::2, 0] = np.maximum(renamed[300::2, 0] - 4.0, 6.0)  # narrower names
        got = placer.place(moved, renamed, 6.5)
        np.testing.assert_array_equal(got, place_labels(moved, renamed, 6.5))
        placer.place(pts, sizes, 6.5)  # back (an undo)
