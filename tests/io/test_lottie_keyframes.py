"""The keyframe timeline of the web exports: order, length, holds, and easing per interval."""

import numpy as np
import pytest
from web_animation import bezier_y

from morph_app.animation.timing import EasingCurve, Timing
from morph_app.core.errors import InputError
from morph_app.io.keyframes import MAX_SPEED, keyframe_timeline

FPS = 25.0


def test_linear_timing_is_one_keyframe_per_frame_and_straight():
    tl = keyframe_timeline(np.linspace(0, 1, 10), fps=FPS)
    assert tl.frame.tolist() == list(range(10))
    assert tl.duration == 10 and tl.seconds == pytest.approx(10 / FPS)  # like the GIF
    assert tl.linear and not tl.held.any()
    np.testing.assert_allclose(tl.bezier_handles(), np.tile([1 / 3, 1 / 3, 2 / 3, 2 / 3],
                                                            (9, 1)))


def test_a_hold_is_one_held_interval():
    s = Timing("linear", hold_start=3, hold_end=2).schedule(6, FPS)
    tl = keyframe_timeline(s.t, fps=FPS)
    # frames 0-3 are the source (three held and the morph's first), 8-10 the target
    assert tl.frame.tolist() == [0, 3, 4, 5, 6, 7, 8, 10]
    assert tl.time.tolist() == [0, 3, 4, 5, 6, 7, 8, 10] and tl.duration == 11
    assert tl.held.tolist() == [True] + [False] * 5 + [True]
    assert tl.linear  # holds do not make a linear morph eased


@pytest.mark.parametrize("kind", ["ease-in", "ease-out", "ease-in-out"])
def test_each_interval_continues_the_easing(kind):
    """Between two frames the timing function follows the easing itself: exactly for
    ease-in, ease-out and smoothstep (checked against EasingCurve, not the code)."""
    n = 12
    s = Timing(kind, hold_start=2).schedule(n, FPS)
    tl = keyframe_timeline(s.t, fps=FPS)
    assert not tl.linear
    e = EasingCurve(kind)
    handles = tl.bezier_handles()
    worst = 0.0
    for j in range(len(handles)):
        if tl.held[j]:
            continue
        a = tl.frame[j] - 2  # morph frame index (after the two held)
        u0, u1 = a / (n - 1), (a + 1) / (n - 1)
        t0, t1 = e(u0), e(u1)
        for x in (0.2, 0.5, 0.8):
            want = (e(u0 + x * (u1 - u0)) - t0) / (t1 - t0)
            worst = max(worst, abs(bezier_y(*handles[j], x) - want))
    assert worst < 1e-9
    # and eased for real: the first moving interval of ease-in starts at rest
    if kind == "ease-in":
        first = np.flatnonzero(~tl.held)[0]
        assert tl.start_speed[first] == pytest.approx(0.0)
        assert tl.end_speed[first] == pytest.approx(2.0)


def test_pingpong_runs_back_and_holds_both_keys():
    t = np.linspace(0, 1, 5) ** 2
    tl = keyframe_timeline(t, fps=10.0, pingpong=True, hold_end_s=0.2)
    assert tl.frame.tolist() == [0, 1, 2, 3, 4, 4, 3, 2, 1, 0, 0]
    assert tl.time.tolist() == [0, 1, 2, 3, 4, 6, 7, 8, 9, 10, 12]
    assert tl.duration == 12  # ends on the source, where a loop starts again
    # played backwards an interval is the forward one mirrored: speeds swap ends
    fwd, back = 0, 8  # 0→1 and 1→0
    assert tl.start_speed[back] == pytest.approx(tl.end_speed[fwd])
    assert tl.end_speed[back] == pytest.approx(tl.start_speed[fwd])
    assert tl.held.tolist() == [False] * 4 + [True] + [False] * 4 + [True]


def test_steep_custom_easing_stays_monotone():
    curve = EasingCurve("custom", [(0.1, 0.0), (0.15, 0.9)])  # a near-jump of time
    s = Timing(curve).schedule(20, FPS)
    tl = keyframe_timeline(s.t, fps=FPS)
    assert np.all(tl.start_speed <= MAX_SPEED) and np.all(tl.end_speed >= 0)
    for row in tl.bezier_handles():
        ys = [bezier_y(*row, x) for x in np.linspace(0, 1, 41)]
        assert np.all(np.diff(ys) >= -1e-12) and 0 <= row[1] <= 1 and 0 <= row[3] <= 1


def test_bad_arguments():
    with pytest.raises(InputError):
        keyframe_timeline([0.0, np.nan], fps=FPS)
    with pytest.raises(InputError):
        keyframe_timeline([0.0, 1.0], fps=0)
    with pytest.raises(InputError):
        keyframe_timeline([0.0, 1.0], fps=FPS, hold_end_s=-1)
