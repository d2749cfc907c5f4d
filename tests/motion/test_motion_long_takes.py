"""Long takes: the default solver grid follows the motion (samples per step), so a
6 000-frame take at 120 fps aligns to its known warp within a frame; a grid too coarse for
the motion is a warning, never a silent wrong answer."""

import numpy as np
import pytest
from bandai_clips import BN_RUN, BN_WALK, BN_WALK_HAPPY, bandai, needs_bandai
from real_clips import time_warped

from morph_app.motion.alignment import SHORT_TAKE, align_motions, solver_samples
from morph_app.motion.skeleton import Motion

pytestmark = needs_bandai


def long_take(n_frames: int, upsample: int = 4) -> Motion:
    """Real capture as one long 120 fps take: the three Bandai-Namco clips, each resampled
    from 30 to 120 fps (rotations slerped), played one after the other until ``n_frames``."""
    clips = [bandai(p) for p in (BN_WALK, BN_WALK_HAPPY, BN_RUN)]
    parts, total, k = [], 0, 0
    while total < n_frames:
        m = clips[k % len(clips)]
        k += 1
        up = time_warped(m, lambda u: u, (m.n_frames - 1) * upsample + 1,
                         m.frame_time / upsample)
        parts.append(up.channels)
        total += up.n_frames
    return Motion(clips[0].skeleton, np.concatenate(parts)[:n_frames],
                  clips[0].frame_time / upsample)


def _warp_error_frames(al, gamma, n_frames):
    u = np.linspace(0.0, 1.0, 20001)
    truth = np.interp(al.grid, gamma(u), u)  # B at u shows A at gamma(u): φ = gamma⁻¹
    return np.abs(al.warp - truth) * (n_frames - 1)


@pytest.fixture(scope="module")
def take():
    n = 6000
    a = long_take(n)
    gamma = lambda u: u + 0.02 * np.sin(2 * np.pi * u)  # noqa: E731 - ±120 frames
    return a, time_warped(a, gamma, n), gamma


def test_a_6000_frame_take_aligns_to_its_warp_within_a_frame(take):
    a, b, gamma = take
    assert 1 / a.frame_time == pytest.approx(120.0, rel=1e-5)  # Frame Time 0.0333333 / 4
    n = solver_samples(a, b, (a.n_frames, b.n_frames), None)
    assert SHORT_TAKE < n < a.n_frames  # more than the old cap of 240, less than a frame each
    al = align_motions(a, b, "reparam")
    assert len(al.grid) == n
    err = _warp_error_frames(al, gamma, a.n_frames)
    assert np.median(err) <= 1.0
    assert np.percentile(err, 95) <= 3.0


def test_a_grid_too_coarse_for_the_motion_is_a_warning(take):
    a, b, _ = take
    with pytest.warns(UserWarning, match="coarse for this motion"):
        align_motions(a, b, "reparam", n_samples=240)


def test_short_clips_keep_one_sample_per_frame():
    m = bandai(BN_WALK)
    assert solver_samples(m, m, (m.n_frames, 72), None) == m.n_frames
    assert solver_samples(m, m, (m.n_frames, m.n_frames), 50) == 50


def test_free_ends_find_a_crop_of_a_long_take_at_frame_resolution():
    """The overlap search tries every lag (its coarse pass reads each on a subset of the
    frames, then refines the best few): a crop starting off the coarse grid is found to
    the frame."""
    a = long_take(1200)
    b = a.with_channels(a.channels[301:1001])
    al = align_motions(a, b, "reparam", free_ends=True)
    assert al.frames_a()[0] == pytest.approx(301.0, abs=0.5)
    assert al.frames_a()[-1] == pytest.approx(1000.0, abs=0.5)
    err = np.abs(al.frames_b() - (al.frames_a() - 301))
    assert np.median(err) <= 0.5
