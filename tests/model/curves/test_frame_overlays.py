"""Correspondence lines, self-crossing reports, stretch colouring: against plain references."""

import numpy as np
import pytest

import morph_app as ma
from morph_app.core.warp import Warp
from morph_app.model.curves.frame_overlays import (
    STRETCH_BINS,
    correspondence_segments,
    crossing_report,
    segment_stretch,
    stretch_bin_of,
    stretch_bins,
    stretch_colors,
)


def test_correspondence_segments_join_every_kth_point():
    rng = np.random.default_rng(1)
    shapes = rng.normal(size=(4, 11, 2))
    seg = correspondence_segments(shapes, 3)
    expect = []
    for f in range(3):
        for k in (0, 3, 6, 9):
            expect += [shapes[f, k], shapes[f + 1, k]]
    np.testing.assert_array_equal(seg, np.array(expect))
    assert correspondence_segments(shapes[:1], 3).shape == (0, 2)
    with pytest.raises(ma.InputError):
        correspondence_segments(shapes, 0)


def _circle(n=60, r=1.0):
    a = 2 * np.pi * np.arange(n) / n
    return np.c_[r * np.cos(a), r * np.sin(a)]


def _eight(n=60):
    a = 2 * np.pi * np.arange(n) / n
    return np.c_[np.sin(a), np.sin(a) * np.cos(a)]


def test_figure_eight_between_two_simple_keys_is_reported():
    frames = np.stack([_circle(), _eight(), _eight() * 1.1, _circle(r=2)])
    rep = crossing_report(frames, closed=True)
    assert sorted(rep.frames) == [1, 2]
    np.testing.assert_allclose(rep.times, [1 / 3, 2 / 3])
    pts = np.array([c.point for c in rep.frames[1]])
    assert np.min(np.linalg.norm(pts, axis=1)) < 1e-6       # the eight crosses at 0
    assert "t = 0.33 … 0.67" in rep.message()


def test_no_crossing_and_crossing_keys_report_nothing():
    frames = np.stack([_circle(), _circle(r=1.5), _circle(r=2)])
    assert not crossing_report(frames, closed=True)
    assert crossing_report(frames, closed=True).message() == ""
    frames = np.stack([_eight(), _eight(), _circle()])
    rep = crossing_report(frames, closed=True)
    assert rep.keys_cross and not rep


def test_segment_stretch_is_the_warp_slope():
    # φ with slope 2 on [0, 0.25], 2/3 on [0.25, 1]: nodes at the frame parameters
    warp = Warp(np.array([0.0, 0.25, 1.0]), np.array([0.0, 0.5, 1.0]))
    params = np.linspace(0, 1, 9)
    s = segment_stretch(warp, params, closed=False)
    np.testing.assert_allclose(s, [2, 2] + [2 / 3] * 6)


def test_stretch_bins_hold_each_segment_in_its_bin():
    rng = np.random.default_rng(3)
    knots = np.sort(rng.uniform(0, 1, 12))
    values = np.sort(rng.uniform(0, 1, 12))
    warp = Warp(np.r_[0, knots, 1], np.r_[0, values, 1])
    params = np.linspace(0, 1, 80)
    stretch = segment_stretch(warp, params, closed=False)
    # plain reference: log2 of the slope, 15 equal bins over [-2, 2]
    ref = np.clip(np.floor((np.clip(np.log2(stretch), -2, 2) + 2) / 4 * STRETCH_BINS),
                  0, STRETCH_BINS - 1).astype(int)
    np.testing.assert_array_equal(stretch_bin_of(stretch), ref)
    covered = np.concatenate([segs for _c, segs in stretch_bins(warp, params, False)])
    assert sorted(covered.tolist()) == list(range(len(params) - 1))
    for colour, segs in stretch_bins(warp, params, False):
        assert len(set(ref[segs])) == 1
        np.testing.assert_allclose(colour[:3], stretch_colors(
            [2 ** ((ref[segs[0]] + 0.5) / STRETCH_BINS * 4 - 2)])[0, :3], atol=1e-9)


def test_stretch_scale_is_centred_on_one():
    c = stretch_colors([0.25, 1.0, 4.0])
    assert c[1, 0] == c[1, 1] == c[1, 2]          # neutral grey at |φ′| = 1
    assert c[0, 2] > c[0, 0] and c[2, 0] > c[2, 2]  # blue below, red above
    assert stretch_bin_of([1.0])[0] == STRETCH_BINS // 2


def test_closed_stretch_includes_the_closing_segment():
    warp = Warp(np.array([0.0, 0.5, 1.0]), np.array([0.2, 0.5, 1.2]))
    params = np.arange(8) / 8
    s = segment_stretch(warp, params, closed=True)
    assert len(s) == 8
    np.testing.assert_allclose(s, [0.6] * 4 + [1.4] * 4)
