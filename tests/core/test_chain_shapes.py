"""match_shape_chain: keyframe chains of shapes with several parts, followed as tracks."""

from __future__ import annotations

import numpy as np
import pytest
from letter_shapes import digit_8, letter_b, letter_o

import morph_app as ma
from morph_app.core.chain import _KeyStep
from morph_app.io.shape_frames import render_shape_images

N = 40


def curves(parts):
    return [ma.Curve(p, closed=True) for p in parts]


@pytest.fixture(scope="module")
def b_8_o():
    keys = [curves(letter_b()), curves(digit_8(x=3.0)), curves(letter_o(x=6.0))]
    return ma.match_shape_chain(keys, n_samples=N)


def test_tracks_follow_the_pairings(b_8_o):
    assert b_8_o.tracks[0] == [0, 0, 0]                        # outline throughout
    for k, shape_match in enumerate(b_8_o.matches):
        for i, j in shape_match.pairs:
            if i is not None and j is not None:
                assert sum(t[k] == i and t[k + 1] == j for t in b_8_o.tracks) == 1
            elif j is None:
                assert sum(t[k] == i and t[k + 1] is None for t in b_8_o.tracks) == 1
            else:
                assert sum(t[k] is None and t[k + 1] == j for t in b_8_o.tracks) == 1
    # B, 8 and O: 3, 3 and 2 parts, one hole closes between 8 and O
    assert [sum(t[k] is not None for t in b_8_o.tracks) for k in range(3)] == [3, 3, 2]
    assert b_8_o.energy == pytest.approx(sum(m.energy for m in b_8_o.matches))


def test_frames_at_key_times_are_the_keys(b_8_o):
    frames = b_8_o.path_at(b_8_o.key_times)
    for k, frame in enumerate(frames):
        drawn = [p for p in frame if p is not None]
        assert len(drawn) == len(b_8_o.keys[k])
        for r, track in enumerate(b_8_o.tracks):
            if track[k] is None:
                assert frame[r] is None
                continue
            part = b_8_o.keys[k][track[k]]
            np.testing.assert_array_equal(frame[r], part.sample(b_8_o.key_params[r][k]))
            assert max(np.linalg.norm(part.sample(part.project(p)) - p)
                       for p in frame[r][::7]) < 1e-9


def test_correspondence_composes_along_each_track(b_8_o):
    for r, track in enumerate(b_8_o.tracks):
        for k in range(2):
            if track[k] is None or track[k + 1] is None:
                continue
            m = b_8_o.matches[k].matches[(track[k], track[k + 1])]
            step = _KeyStep(m.warp, m.reversed, m.closed)
            np.testing.assert_allclose(b_8_o.key_params[r][k + 1],
                                       step(b_8_o.key_params[r][k]), atol=1e-15)


def test_frames_close_up_on_the_middle_key_and_the_hole_shrinks(b_8_o):
    near = b_8_o.path_at([0.5 - 1e-7, 0.5 + 1e-7])
    key = b_8_o.key_frame(1)
    for frame in near:
        for a, b in zip(frame, key, strict=True):
            np.testing.assert_allclose(a, b, atol=1e-4)
    gone = next(r for r, t in enumerate(b_8_o.tracks) if t[1] is not None and t[2] is None)
    part = b_8_o.keys[1][b_8_o.tracks[gone][1]]
    late = b_8_o.path_at([0.75, 0.999999])
    centre = part.centroid()
    np.testing.assert_allclose(late[0][gone] - centre, 0.5 * (key[gone] - centre), atol=1e-12)
    assert np.ptp(late[1][gone], axis=0).max() < 1e-5
    assert b_8_o.path_at([1.0])[0][gone] is None


def test_chain_frames_render_with_absent_parts(b_8_o):
    frames = b_8_o.path(5)
    images = render_shape_images(frames, closed=b_8_o.track_closed, size=(90, 60))
    assert len(images) == 5 and images[0].shape == (60, 90, 4)


def test_a_part_born_midway_grows_from_its_place():
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)

    def ring(r, x, y):
        return ma.Curve(np.c_[x + r * np.cos(t), y + r * np.sin(t)], closed=True)

    keys = [[ring(2, 0, 0)], [ring(2, 0, 0)], [ring(2, 0, 0), ring(0.5, 0.5, 0.5)]]
    chain = ma.match_shape_chain(keys, n_samples=N, key_times=[0, 0.2, 1])
    assert chain.tracks == [[0, 0, 0], [None, None, 1]]
    early, born = chain.path_at([0.1, 0.6])
    assert early[1] is None
    dot = keys[2][1]
    np.testing.assert_allclose(born[1] - dot.centroid(),
                               0.5 * (chain.key_frame(2)[1] - dot.centroid()), atol=1e-12)


def test_mistakes_are_input_errors():
    key = curves(letter_o())
    with pytest.raises(ma.InputError, match="at least 2 keys"):
        ma.match_shape_chain([key])
    with pytest.raises(ma.InputError, match="one entry per consecutive pair"):
        ma.match_shape_chain([key, key, key], pin=[None], n_samples=16)
    with pytest.raises(ma.InputError, match="empty"):
        ma.match_shape_chain([key, []], n_samples=16)
