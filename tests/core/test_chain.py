"""match_chain: one correspondence through three or more keys, exact at the key times."""

from __future__ import annotations

import numpy as np
import pytest

import morph_app as ma

N = 80


def smooth(t):
    return np.c_[t, 0.3 * np.sin(2 * np.pi * t) + 0.1 * np.cos(5 * t)]


def gamma(a):
    """A warp of [0, 1] (a ≠ 0 bends it)."""
    return lambda u: (np.exp(a * u) - 1.0) / (np.exp(a) - 1.0)


@pytest.fixture(scope="module")
def known_chain():
    # one drawing at three keys: the same points re-spaced (key 1), then re-spaced again,
    # doubled and moved (key 2); the material point s of key 0 must be found on each
    u = np.linspace(0.0, 1.0, 400)
    k0 = ma.Curve(smooth(u))
    k1 = ma.Curve(k0.sample(gamma(1.5)(u)))
    k2 = ma.Curve(2.0 * k0.sample(gamma(-1.2)(u)) + [3.0, -1.0])
    return ma.match_chain([k0, k1, k2], n_samples=N)


def test_frames_at_key_times_are_the_keys(known_chain):
    frames = known_chain.path_at(known_chain.key_times)
    np.testing.assert_allclose(known_chain.key_times, [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(frames[0], known_chain.keys[0].sample(known_chain.frame_params))
    for k, key in enumerate(known_chain.keys):
        np.testing.assert_array_equal(frames[k], key.sample(known_chain.key_params[k]))
        # on the key's polyline: its own projection finds each point again
        pts = frames[k][:: max(1, N // 10)]
        assert max(np.linalg.norm(key.sample(key.project(p)) - p) for p in pts) < 1e-9


def test_correspondence_composes_the_pair_warps(known_chain):
    phi0, phi1 = (m.warp for m in known_chain.matches)
    s = known_chain.frame_params
    np.testing.assert_allclose(known_chain.key_params[1], phi0(s), atol=1e-15)
    np.testing.assert_allclose(known_chain.key_params[2], phi1(phi0(s)), atol=1e-15)


def test_material_points_travel_through_every_key(known_chain):
    # the keys are one drawing: point i of every key frame is key 0's point i (key 2 doubled
    # and moved), to within the grid's resolution
    s = known_chain.frame_params
    p0 = known_chain.keys[0].sample(s)
    key1 = known_chain.key_frame(1)
    key2 = known_chain.key_frame(2)
    length = known_chain.keys[0].length()
    assert np.max(np.linalg.norm(key1 - p0, axis=1)) < 0.02 * length
    assert np.max(np.linalg.norm((key2 - [3.0, -1.0]) / 2.0 - p0, axis=1)) < 0.02 * length


def test_frames_between_keys_follow_each_pairs_geodesic_continuously(known_chain):
    eps = 1e-7
    before, after = known_chain.path_at([0.5 - eps, 0.5 + eps])
    key1 = known_chain.key_frame(1)
    np.testing.assert_allclose(before, key1, atol=1e-5)
    np.testing.assert_allclose(after, key1, atol=1e-5)
    frames = known_chain.path(9)
    assert frames.shape == (9, N, 2)
    np.testing.assert_allclose(frames[-1], known_chain.key_frame(2))
    # the middle of segment 0 is that pair's geodesic midpoint: same shape size as the
    # pair's own path (its sampling differs, not its geometry)
    own = known_chain.matches[0].path_at([0.5])[0]
    mid = known_chain.path_at([0.25])[0]
    np.testing.assert_allclose(np.ptp(mid, axis=0), np.ptp(own, axis=0), rtol=0.02)


def test_key_times_and_landmarks_per_pair():
    t = np.linspace(0, 1, 60)
    keys = [np.c_[t, a * np.sin(np.pi * t)] for a in (0.2, 0.6, 0.1, 0.4)]
    chain = ma.match_chain(keys, [None, [[0.5, 0.3]], None], key_times=[0, 0.2, 0.3, 1],
                           n_samples=40, lam=5.0)
    np.testing.assert_allclose(chain.matches[1].landmarks, [[0.5, 0.3]])
    assert len(chain.matches[0].landmarks) == 0
    frames = chain.path_at([0.3, 0.2, 0.0, 1.0])
    for frame, k in zip(frames, [2, 1, 0, 3], strict=True):
        np.testing.assert_array_equal(frame, chain.key_frame(k))
    assert chain.energy == pytest.approx(sum(m.energy for m in chain.matches))


def test_closed_chain_of_real_outlines():
    from mpeg7_sets import outlines

    data = outlines()
    keys = [ma.Curve(data[3, k], closed=True) for k in (0, 1, 2)]
    chain = ma.match_chain(keys, n_samples=48)
    s = chain.frame_params
    phi0, phi1 = (m.warp for m in chain.matches)
    np.testing.assert_allclose(np.mod(chain.key_params[2], 1.0),
                               np.mod(phi1(np.mod(phi0(s), 1.0)), 1.0), atol=1e-12)
    frames = chain.path_at([0.0, 0.5, 1.0])
    for k in range(3):
        np.testing.assert_array_equal(frames[k], keys[k].sample(chain.key_params[k]))
    # the frames around key 1 close up on it (path straightened on each side)
    near = chain.path_at([0.5 - 1e-6, 0.5 + 1e-6])
    scale = np.ptp(frames[1], axis=0).max()
    assert np.max(np.abs(near - frames[1])) < 1e-3 * scale


def test_reversed_key_maps_back_to_its_own_parameter():
    t = np.linspace(0, 1, 60)
    a = np.c_[t, 0.3 * np.sin(np.pi * t)]
    keys = [ma.Curve(a), ma.Curve(a[::-1] + [0, 0.1]), ma.Curve(a * 1.5)]
    chain = ma.match_chain(keys, n_samples=40, allow_reversal=True)
    assert chain.matches[0].reversed
    # key 1 runs backwards: material point s sits near parameter 1 - s on it
    np.testing.assert_allclose(chain.key_params[1], 1.0 - chain.frame_params, atol=0.05)
    np.testing.assert_allclose(chain.key_frame(1), keys[1].sample(chain.key_params[1]))


@pytest.mark.parametrize("kwargs, words", [
    (dict(key_times=[0, 0.7, 0.5]), "increase strictly"),
    (dict(key_times=[0, 1]), "2 key times given for 3 keys"),
    (dict(landmarks=[None]), "one entry per consecutive pair"),
    (dict(bogus=2), "bogus"),
])
def test_mistakes_are_input_errors(kwargs, words):
    t = np.linspace(0, 1, 20)
    keys = [np.c_[t, a * t * t] for a in (0.1, 0.5, 0.9)]
    with pytest.raises(ma.InputError, match=words):
        ma.match_chain(keys, n_samples=16, **kwargs)


def test_a_chain_needs_two_keys():
    with pytest.raises(ma.InputError, match="at least 2 keys"):
        ma.match_chain([np.eye(2)])
