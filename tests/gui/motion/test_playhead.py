"""The shared playhead: its rules without Qt (PlayheadState, TimeMap, frame_at), then the
QObject that drives them from a timer."""

import numpy as np
import pytest

from morph_app import InputError
from morph_app.gui.motion.playhead import (
    MAX_SPEED,
    MIN_SPEED,
    SPEEDS,
    Playhead,
    PlayheadBar,
    PlayheadState,
    TimeMap,
)
from morph_app.model.motion.views import frame_at


# -- PlayheadState (no Qt) ---------------------------------------------------------------
def test_paused_state_does_not_move():
    s = PlayheadState(duration=3.0, time=1.0)
    assert s.advance(10.0) == s


def test_advance_scales_by_speed():
    s = PlayheadState(duration=10.0, time=1.0, speed=2.5).play()
    assert s.advance(0.4).time == pytest.approx(2.0, abs=1e-12)


def test_loop_wraps_to_where_real_playback_would_be():
    s = PlayheadState(duration=2.0, time=1.5, loop=True).play()
    after = s.advance(2.7)  # 1.5 + 2.7 = 4.2 -> 4.2 - 2 * 2.0
    assert after.time == pytest.approx(0.2, abs=1e-12)
    assert after.playing


def test_without_loop_stops_at_the_end_and_play_restarts():
    s = PlayheadState(duration=2.0, time=1.5, loop=False).play()
    end = s.advance(1.0)
    assert end.time == 2.0 and not end.playing and end.at_end
    again = end.play()
    assert again.time == 0.0 and again.playing
    # play from the middle keeps the time
    assert PlayheadState(duration=2.0, time=0.7).play().time == 0.7


def test_many_small_ticks_equal_one_long_one():
    s = PlayheadState(duration=1.3, loop=True, speed=1.7).play()
    small = s
    for _ in range(1000):
        small = small.advance(0.003)
    assert small.time == pytest.approx(s.advance(3.0).time, abs=1e-9)
    assert small.time == pytest.approx((1.7 * 3.0) % 1.3, abs=1e-9)  # and both are right


def test_seek_and_duration_clamp_the_time():
    s = PlayheadState(duration=2.0)
    assert s.seek(5.0).time == 2.0
    assert s.seek(-1.0).time == 0.0
    assert s.seek(1.5).with_duration(1.0).time == 1.0


def test_empty_duration_stops_playing():
    s = PlayheadState(duration=0.0).play()
    assert not s.advance(0.1).playing


@pytest.mark.parametrize("speed", [0.0, -1.0, MIN_SPEED / 2, MAX_SPEED * 2, float("nan")])
def test_bad_speed_is_an_input_error(speed):
    with pytest.raises(InputError, match="speed"):
        PlayheadState(duration=1.0).with_speed(speed)


def test_bad_values_are_input_errors():
    with pytest.raises(InputError, match="duration"):
        PlayheadState(duration=-1.0)
    with pytest.raises(InputError, match="finite"):
        PlayheadState(duration=1.0, time=float("nan"))
    with pytest.raises(InputError, match="negative"):
        PlayheadState(duration=1.0).play().advance(-0.1)


# -- frame_at and TimeMap (no Qt) ----------------------------------------------------------
def test_frame_at_every_frame_start_is_its_own_frame():
    fps, n = 30.0, 47
    ks = [frame_at(k / fps, fps, n) for k in range(n)]
    assert ks == list(range(n))
    assert frame_at((n + 5) / fps, fps, n) == n - 1
    assert frame_at(0.5 / fps, fps, n) == 0


def test_frame_at_rejects_bad_clips():
    with pytest.raises(InputError):
        frame_at(0.0, 0.0, 10)
    with pytest.raises(InputError):
        frame_at(0.0, 30.0, 0)


def test_time_map_follows_a_known_warp_and_inverts_it():
    ta = np.linspace(0.0, 2.0, 41)
    tb = 1.5 * (ta / 2.0) ** 2  # a known increasing warp, B is 1.5 s long
    m = TimeMap.from_warp(ta, tb)
    probe = np.array([0.0, 0.3, 1.0, 1.77, 2.0])
    want = np.interp(probe, ta, tb)
    assert np.max(np.abs(m(probe) - want)) < 1e-12
    back = np.array([m.inverse(v) for v in want])
    assert np.max(np.abs(back - probe)) < 1e-12
    assert m(5.0) == pytest.approx(1.5) and m(-1.0) == 0.0


def test_time_map_inverse_of_a_pause_is_its_first_time():
    m = TimeMap(np.array([0.0, 1.0, 2.0, 3.0]), np.array([0.0, 1.0, 1.0, 2.0]))
    assert m.inverse(1.0) == pytest.approx(1.0)  # B holds still from 1 s to 2 s
    assert m.inverse(1.5) == pytest.approx(2.5)


def test_identity_time_map():
    m = TimeMap.identity(4.0)
    assert m(1.25) == 1.25 and m.inverse(3.0) == 3.0


def test_time_map_rejects_a_warp_that_runs_back():
    with pytest.raises(InputError, match="increasing"):
        TimeMap(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 0.5]))
    with pytest.raises(InputError, match="length"):
        TimeMap(np.array([0.0, 1.0]), np.array([0.0, 1.0, 2.0]))


# -- Playhead (Qt) ---------------------------------------------------------------------------
def test_playhead_emits_a_signal_per_changed_field(qtbot):
    ph = Playhead(duration=2.0)
    seen = []
    ph.sigTimeChanged.connect(lambda t: seen.append(("time", t)))
    ph.sigSpeedChanged.connect(lambda v: seen.append(("speed", v)))
    ph.sigLoopChanged.connect(lambda v: seen.append(("loop", v)))
    ph.sigPlayingChanged.connect(lambda v: seen.append(("playing", v)))
    ph.seek(0.5)
    ph.set_speed(2.0)
    ph.set_loop(False)
    ph.set_loop(False)  # no change, no signal
    ph.play()
    ph.tick(1.0)  # 0.5 + 2 * 1.0 > 2.0: stops at the end
    assert seen == [("time", 0.5), ("speed", 2.0), ("loop", False), ("playing", True),
                    ("time", 2.0), ("playing", False)]
    assert not ph.timer.isActive()


def test_playhead_timer_plays_and_loops(qtbot):
    ph = Playhead(duration=0.2)
    ph.set_loop(True)
    times = []
    ph.sigTimeChanged.connect(times.append)
    ph.play()
    assert ph.timer.isActive()
    qtbot.waitUntil(lambda: len(times) > 3 and min(np.diff(times)) < 0, timeout=5000)
    assert all(0.0 <= t < 0.2 for t in times)
    ph.toggle()
    assert not ph.playing and not ph.timer.isActive()


def test_playhead_bad_speed_leaves_it_unchanged(qtbot):
    ph = Playhead(duration=1.0)
    with pytest.raises(InputError):
        ph.set_speed(100.0)
    assert ph.speed == 1.0


# -- PlayheadBar (Qt) --------------------------------------------------------------------------
def test_bar_follows_the_playhead_and_drives_it(qtbot):
    ph = Playhead(duration=4.0)
    bar = PlayheadBar(ph)
    qtbot.addWidget(bar)
    ph.seek(1.0)
    assert bar.slider.value() == 250 and bar.time_label.text() == "1.00 / 4.00 s"
    bar.slider.setValue(500)
    assert ph.time == pytest.approx(2.0)
    bar.play_button.click()
    assert ph.playing and bar.play_button.text() == "Pause"
    ph.pause()
    assert not bar.play_button.isChecked() and bar.play_button.text() == "Play"
    bar.loop_box.setChecked(False)
    assert ph.loop is False
    ph.set_loop(True)
    assert bar.loop_box.isChecked()
    bar.speed_box.setCurrentIndex(SPEEDS.index(2.0))
    assert ph.speed == 2.0
    ph.set_speed(3.0)  # not in the menu: listed and selected
    assert bar.speed_box.currentData() == 3.0 and ph.speed == 3.0


def test_bar_seeking_while_playing_keeps_playing(qtbot):
    ph = Playhead(duration=4.0)
    bar = PlayheadBar(ph)
    qtbot.addWidget(bar)
    ph.play()
    bar.slider.setValue(750)
    assert ph.playing and ph.time == pytest.approx(3.0)
    ph.pause()


def test_time_map_of_a_loop_wraps_and_inverts_on_the_first_lap():
    # a loop of 1.5 s, entered at 0.5 s, played for two seconds at real speed
    m = TimeMap(np.array([0.0, 2.0]), np.array([0.5, 2.5]), period=1.5)
    assert m(0.0) == pytest.approx(0.5)
    assert m(1.5) == pytest.approx(0.5)  # 2.0 s unwrapped: one lap on
    np.testing.assert_allclose(m(np.array([0.25, 1.75])), [0.75, 0.75])
    assert m.inverse(0.2) == pytest.approx(1.2)  # 0.2 s comes after the wrap
    assert m.inverse(0.75) == pytest.approx(0.25)
    for bad in (0.0, -1.0, np.nan):
        with pytest.raises(InputError, match="period"):
            TimeMap(np.array([0.0, 1.0]), np.array([0.0, 1.0]), period=bad)
