"""Feature times paired by time, not by index: a step one clip missed pairs with nothing,
and with free ends the steps pair across the overlap found (real capture)."""

import warnings

import numpy as np
import pytest
from bandai_clips import BN_WALK, bandai, needs_bandai
from real_clips import time_warped

from morph_app.motion.alignment import align_motions, pair_by_alignment, pair_in_order
from morph_app.motion.features import FeatureTimes, detect_knee_crossings


def _ft(times, duration):
    t = np.asarray(times, float)
    return FeatureTimes(t, t / duration)


def test_a_missed_step_pairs_with_nothing_and_shifts_nothing():
    fa = _ft([1.0, 2.1, 3.2, 4.3, 5.4], 6.0)
    fb = _ft([0.9, 2.0, 4.2, 5.3], 6.0)  # the third step was not detected
    pa, pb = pair_in_order(fa, fb)
    np.testing.assert_allclose(pa.times, [1.0, 2.1, 4.3, 5.4])
    np.testing.assert_allclose(pb.times, [0.9, 2.0, 4.2, 5.3])
    # ... also when the clip that missed it has too few steps to know its own stride
    pa, pb = pair_in_order(_ft([1.0, 2.1, 3.2], 4.0), _ft([0.9, 3.1], 4.0))
    np.testing.assert_allclose(pa.times, [1.0, 3.2])
    np.testing.assert_allclose(pb.times, [0.9, 3.1])
    # extra steps at the end drop out; equal lists pair one to one
    pa, pb = pair_in_order(fa, _ft([0.9, 2.0, 3.1], 6.0))
    np.testing.assert_allclose(pa.times, [1.0, 2.1, 3.2])


def test_pairing_across_an_overlap():
    """B is A from frame 30 on: A's second step is B's first."""
    fa = FeatureTimes(np.array([1.0, 2.0, 3.0]), np.array([1.0, 2.0, 3.0]) / 3.3)
    fb = FeatureTimes(np.array([1.0, 2.0]), np.array([1.0, 2.0]) / 2.3)
    pa, pb = pair_by_alignment(fa, fb, np.array([30.0, 99.0]), np.array([0.0, 69.0]),
                               (100, 70))
    np.testing.assert_allclose(pa.times, [2.0, 3.0])
    np.testing.assert_allclose(pb.times, [1.0, 2.0])


@needs_bandai
@pytest.mark.parametrize("offset", [20, 35, 40])
def test_free_ends_on_a_cropped_take_pair_the_same_steps(offset):
    """A crop of a real take starting inside a stride: the overlap and every step are
    found where they are (indexing paired A's first step with B's, a stride off)."""
    a = bandai(BN_WALK)
    b = a.with_channels(a.channels[offset:])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing dropped that was in the overlap
        al = align_motions(a, b, "features", free_ends=True)
    fa, fb = al.features
    assert len(fa) >= 2
    np.testing.assert_allclose(fa.times - fb.times, offset * a.frame_time, atol=1e-9)
    err = np.abs(al.frames_b() - (al.frames_a() - offset))
    assert np.median(err) <= 0.5 and err.max() <= 2.0


@needs_bandai
def test_given_times_with_a_missing_step_pair_by_time_in_the_app_fallback():
    a = bandai(BN_WALK)
    warp = lambda u: u + 0.08 * np.sin(np.pi * u)  # noqa: E731 - the known warp
    b = time_warped(a, warp, 110)
    ta = detect_knee_crossings(a, None).times
    tb = detect_knee_crossings(b, None).times
    assert len(ta) == len(tb) == 3
    given = (list(ta), [tb[0], tb[2]])
    with pytest.raises(Exception, match="feature times"):
        align_motions(a, b, "features", given)  # the library refuses unequal lists ...
    with pytest.warns(UserWarning, match="clip A has 3 given feature times, clip B 2"):
        al = align_motions(a, b, "features", given, pair_by_time=True)  # ... or pairs them
    np.testing.assert_allclose(al.features[0].times, ta[[0, 2]])
    np.testing.assert_allclose(al.features[1].times, tb[[0, 2]])
    # and the alignment is the known warp (to a frame)
    s = np.linspace(0, 1, 200)
    inv = np.interp(s, warp(s), s)  # b's param u shows a at warp(u): φ = warp⁻¹
    got = np.interp(s, al.grid, al.warp)
    assert np.median(np.abs(got - inv)) * (b.n_frames - 1) <= 1.0
