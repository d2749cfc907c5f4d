"""match_shapes: parts paired by elastic distance and placement, morphs of whole shapes."""

from __future__ import annotations

import numpy as np
import pytest
from letter_shapes import digit_8, letter_b, letter_i, letter_o

import morph_app as ma
from morph_app.core.parts import pairing_costs, part_placements, placement_cost

N = 48  # grid of every match here: small, the pairing is decided by far larger gaps


def curves(parts):
    return [ma.Curve(p, closed=True) for p in parts]


@pytest.fixture(scope="module")
def b_to_8():
    return ma.match_shapes(curves(letter_b()), curves(digit_8(x=3.0)), n_samples=N)


def test_b_to_8_pairs_outline_and_holes_by_place(b_to_8):
    assert b_to_8.pairs == [(0, 0), (1, 1), (2, 2)]
    assert set(b_to_8.matches) == {(0, 0), (1, 1), (2, 2)}
    assert b_to_8.energy == pytest.approx(sum(m.energy for m in b_to_8.matches.values()))


@pytest.mark.parametrize("order", [(2, 1, 0), (1, 0, 2), (2, 0, 1)])
def test_pairing_follows_the_parts_under_reordered_lists(order):
    # the target file lists its parts in another order, the source in yet another: the
    # holes look alike (two circles), only their place tells upper from lower
    src_order = (1, 2, 0)
    src = [curves(letter_b())[k] for k in src_order]
    tgt = [curves(digit_8(x=-4.0, scale=1.3))[k] for k in order]
    res = ma.match_shapes(src, tgt, n_samples=N)
    named = {(src_order[i], order[j]) for i, j in res.pairs}
    assert named == {(0, 0), (1, 1), (2, 2)}


def test_costs_are_elastic_distance_plus_placement(b_to_8):
    src, tgt = b_to_8.source_parts, b_to_8.target_parts
    ws, wt = part_placements(src), part_placements(tgt)
    screen = ma.SolveOptions(method="dp", n_samples=N, rotation=False)  # parts: no rotation
    for i, j in [(0, 0), (1, 2), (2, 1)]:
        expect = ma.match(src[i], tgt[j], options=screen).distance + placement_cost(ws[i], wt[j])
        assert b_to_8.costs[i, j] == pytest.approx(expect, rel=1e-12)
    # the assignment's optimum is the cost of its pairs
    assert b_to_8.pairing_cost == pytest.approx(sum(b_to_8.costs[p] for p in b_to_8.pairs))


def test_placements_are_relative_to_the_shape():
    a = part_placements(curves(letter_b()))
    b = part_placements(curves(letter_b(x=10.0, y=-3.0, scale=7.0)))
    for p, q in zip(a, b, strict=True):
        np.testing.assert_allclose(p.centre, q.centre, atol=1e-12)
        assert p.size == pytest.approx(q.size, rel=1e-12)
    assert a[1].centre[1] > 0 > a[2].centre[1]  # upper hole above, lower below the centre


def test_frames_hold_every_part_and_end_on_the_shapes(b_to_8):
    frames = b_to_8.path(5)
    assert len(frames) == 5 and all(len(f) == 3 for f in frames)
    for k, (i, j) in enumerate(b_to_8.pairs):
        m = b_to_8.matches[(i, j)]
        np.testing.assert_allclose(frames[0][k], b_to_8.source_parts[i].sample(m.frame_params),
                                   atol=1e-9)
        # the last frame is the target as the solver sampled it: on the target's outline
        target = b_to_8.target_parts[j]
        np.testing.assert_allclose(frames[-1][k], m.path_at([1.0])[0])
        size = np.ptp(target.points, axis=0).max()
        assert max(np.linalg.norm(target.sample(target.project(p)) - p)
                   for p in frames[-1][k]) < 0.01 * size
    mid = b_to_8.path_at([0.5])[0]
    for k, frame in enumerate(mid):
        np.testing.assert_allclose(frame, b_to_8.matches[b_to_8.pairs[k]].path_at([0.5])[0])


def test_a_vanishing_hole_shrinks_to_where_it_was():
    # B -> O: the outlines pair, the lower hole of B is nearer in place to O's one hole
    # than ... either hole may win; exactly one vanishes
    res = ma.match_shapes(curves(letter_b()), curves(letter_o()), n_samples=N)
    vanish = [p for p in res.pairs if p[1] is None]
    assert (0, 0) in res.pairs and len(vanish) == 1 and len(res.pairs) == 3
    k = res.pairs.index(vanish[0])
    part = res.source_parts[vanish[0][0]]
    frames = res.path_at([0.0, 0.5, 1.0])
    centre = part.resampled(N).centroid()
    np.testing.assert_allclose(frames[0][k], part.resampled(N).points, atol=1e-12)
    np.testing.assert_allclose(frames[2][k], np.broadcast_to(centre, (N, 2)), atol=1e-12)
    np.testing.assert_allclose(frames[1][k] - centre, 0.5 * (frames[0][k] - centre), atol=1e-12)
    assert frames[1][k].shape == (N, 2)


def test_an_appearing_part_grows_from_where_it_will_be():
    res = ma.match_shapes(curves(letter_o()), curves(letter_b()), n_samples=N)
    appear = [p for p in res.pairs if p[0] is None]
    assert len(appear) == 1 and res.pairs[-1] == appear[0]
    part = res.target_parts[appear[0][1]].resampled(N)
    first, last = res.path_at([0.0, 1.0])
    np.testing.assert_allclose(first[-1], np.broadcast_to(part.centroid(), (N, 2)), atol=1e-12)
    np.testing.assert_allclose(last[-1], part.points, atol=1e-12)


def test_i_dot_and_stem_pair_by_place_even_when_listed_backwards():
    src = curves(letter_i())
    tgt = curves(letter_i(x=2.0, scale=1.5))[::-1]   # dot first in the target
    res = ma.match_shapes(src, tgt, n_samples=N)
    assert res.pairs == [(0, 1), (1, 0)]


def test_landmarks_naming_parts_pin_the_pairing():
    src, tgt = curves(letter_b()), curves(digit_8())
    # upper hole of B to the lower hole of 8, against their places
    res = ma.match_shapes(src, tgt, [((1, 0.0), (2, 0.25))], n_samples=N, lam=1.0)
    assert res.pairs == [(0, 0), (1, 2), (2, 1)]
    np.testing.assert_allclose(res.matches[(1, 2)].landmarks, [[0.0, 0.25]])
    assert len(res.matches[(0, 0)].landmarks) == 0


def test_pin_forces_a_vanish_and_appear():
    src, tgt = curves(letter_b()), curves(digit_8())
    res = ma.match_shapes(src, tgt, pin=[(2, None)], n_samples=N)
    assert (2, None) in res.pairs and (None, 2) in res.pairs
    assert res.pairs[:2] == [(0, 0), (1, 1)]
    assert res.pairing_cost == pytest.approx(
        res.costs[0, 0] + res.costs[1, 1] + 2 * res.unmatched_cost)


def test_cheap_unmatched_cost_lets_every_part_vanish_and_appear():
    src, tgt = curves(letter_b()), curves(digit_8())
    res = ma.match_shapes(src, tgt, n_samples=N, unmatched_cost=1e-3)
    assert res.matches == {}
    assert res.pairs == [(0, None), (1, None), (2, None), (None, 0), (None, 1), (None, 2)]
    frames = res.path(3)
    assert [len(f) for f in frames] == [6, 6, 6]


def test_open_strokes_pair_with_open_strokes_only():
    t = np.linspace(0, 1, 40)
    stroke = np.c_[t, 0.2 * np.sin(3 * t)]
    ring = np.c_[np.cos(2 * np.pi * t[:-1]), np.sin(2 * np.pi * t[:-1])]
    src = [ma.Curve(ring, closed=True), ma.Curve(stroke + [0, 2])]
    tgt = [ma.Curve(stroke * 1.2 + [0, 2.1]), ma.Curve(ring * 1.1, closed=True)]
    res = ma.match_shapes(src, tgt, n_samples=N)
    assert res.pairs == [(0, 1), (1, 0)]
    assert np.isinf(res.costs[0, 0]) and np.isinf(res.costs[1, 1])


def test_shape_icons_of_real_outlines_pair_by_shape():
    # real MPEG-7 outlines: an icon of two shapes side by side, the target swaps them;
    # with placement off only the shapes decide
    from mpeg7_sets import outlines

    data = outlines()
    a, b = data[0, 0], data[10, 0]
    a2, b2 = data[0, 3], data[10, 3]
    src = [ma.Curve(a, closed=True), ma.Curve(b + [400, 0], closed=True)]
    tgt = [ma.Curve(b2, closed=True), ma.Curve(a2 + [400, 0], closed=True)]
    by_shape = ma.match_shapes(src, tgt, n_samples=32, placement_weight=0.0)
    assert by_shape.pairs == [(0, 1), (1, 0)]
    costs = pairing_costs(src, tgt, placement_weight=0.0,
                          options=ma.SolveOptions(method="dp", n_samples=32, rotation=False))
    np.testing.assert_allclose(costs, by_shape.costs)


@pytest.mark.parametrize("kwargs, words", [
    (dict(pin=[(0, 0), (0, 1)]), "pinned twice"),
    (dict(pin=[(5, 0)]), "source part 5"),
    (dict(pin=[(None, None)]), "names no part"),
    (dict(landmarks=[((0, 0.1), (9, 0.2))]), "target part 9"),
    (dict(landmarks=[[0.1, 0.2]]), "shape (L, 2, 2)"),
    (dict(landmarks=[((0, 0.1), (0, 0.2)), ((0, 0.3), (1, 0.2))]), "pinned twice"),
    (dict(unmatched_cost=-1), "unmatched_cost"),
    (dict(bogus=1), "bogus"),
])
def test_mistakes_are_input_errors(kwargs, words):
    src, tgt = curves(letter_i()), curves(letter_i())
    with pytest.raises(ma.InputError, match=words.replace("(", r"\(").replace(")", r"\)")):
        ma.match_shapes(src, tgt, n_samples=16, **kwargs)


def test_empty_or_mixed_shapes_are_input_errors():
    with pytest.raises(ma.InputError, match="empty"):
        ma.match_shapes([], curves(letter_i()))
    with pytest.raises(ma.InputError, match="dimensions"):
        ma.match_shapes([np.zeros((3, 2)) + np.eye(3, 2), np.eye(3)], curves(letter_i()))
