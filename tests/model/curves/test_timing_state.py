"""The app's timing: project keys round-trip, playback follows the easing and the holds,
eased export frames are the geodesic at the schedule's times."""

import numpy as np
import pytest

import morph_app as ma
from morph_app.animation.timing import EasingCurve, Timing
from morph_app.model.curves import edits
from morph_app.model.curves.anchor import Anchor, anchor_frames
from morph_app.model.curves.document import Document
from morph_app.model.curves.timing_state import (
    MORPH_SECONDS,
    PLAYBACK_FPS,
    Loop,
    PlaybackClock,
    eased_frames,
    inverse_easing,
    timing_from_settings,
    timing_to_settings,
)

TIMINGS = [Timing(), Timing("ease-in", 3, 0), Timing("ease-in-out", 0, 7),
           Timing(EasingCurve("custom", [(0.3, 0.1), (0.7, 0.95)]), 2, 5)]


@pytest.mark.parametrize("timing", TIMINGS)
def test_settings_round_trip(timing):
    settings = timing_to_settings(timing)
    assert all(isinstance(v, str | int | float) for v in settings.values())
    assert timing_from_settings(settings) == timing


def test_bad_settings_name_the_project():
    with pytest.raises(ma.InputError, match="project settings"):
        timing_from_settings({"easing": "bouncy"})
    with pytest.raises(ma.InputError, match="x:y"):
        timing_from_settings({"easing": "custom", "easing_points": "0.5;0.2"})
    with pytest.raises(ma.InputError, match="project settings"):
        timing_from_settings({"hold_start": -1})


def _curves():
    t = np.linspace(0, 1, 40)
    return (ma.Curve(np.c_[t, np.sin(2 * np.pi * t)]),
            ma.Curve(np.c_[t, 0.5 * np.sin(2 * np.pi * t ** 2)]))


def test_project_round_trip_keeps_timing(tmp_path):
    doc = Document()
    a, b = _curves()
    doc.apply({"source": a, "target": b})
    timing = TIMINGS[-1]
    doc.apply(edits.set_timing(doc, timing).changes)
    path = tmp_path / "p.morph.json"
    ma.io.save_project(path, doc.to_project())
    other = Document()
    other.apply(other.project_changes(ma.io.load_project(path)))
    assert other.timing == timing
    # a default timing adds nothing to the file
    plain = Document()
    plain.apply({"source": a, "target": b})
    assert "easing" not in plain.to_project().settings


def test_timing_edit_does_not_touch_the_solve_fields():
    doc = Document()
    seen = []
    doc.events.changed.connect(seen.append)
    doc.apply(edits.set_timing(doc, Timing("ease-out")).changes)
    assert seen == [{"timing"}]
    with pytest.raises(ma.InputError):
        edits.set_timing(doc, "ease-out")


@pytest.mark.parametrize("name", ["linear", "ease-in", "ease-out", "ease-in-out"])
def test_inverse_easing(name):
    e = EasingCurve(name)
    for t in (0.0, 0.1, 0.5, 0.93, 1.0):
        assert abs(e(inverse_easing(e, t)) - t) < 1e-7


def test_playback_follows_easing_and_holds():
    timing = Timing("ease-in", hold_start=5, hold_end=10)
    clock = PlaybackClock(timing)
    hold0, hold1 = 5 / PLAYBACK_FPS, 10 / PLAYBACK_FPS
    assert clock.duration == pytest.approx(hold0 + MORPH_SECONDS + hold1)
    # during the start hold the source is shown
    assert clock.advance(hold0 * 0.9, Loop.ONCE).t == 0.0
    clock.position = 0.0
    step = clock.advance(hold0 + 0.5 * MORPH_SECONDS, Loop.ONCE)
    assert step.clock == pytest.approx(0.5)
    assert step.t == pytest.approx(0.25)          # e(u) = u² at u = 1/2
    step = clock.advance(MORPH_SECONDS * 0.5 + hold1 * 0.5, Loop.ONCE)
    assert step.t == 1.0 and not step.stopped     # in the end hold
    assert clock.advance(hold1, Loop.ONCE).stopped


def test_playback_pingpong_and_loop_stay_in_range():
    clock = PlaybackClock(Timing("ease-in-out", 2, 2))
    for mode in (Loop.LOOP, Loop.PINGPONG):
        clock.position = 0.0
        ts = [clock.advance(0.037, mode).t for _ in range(400)]
        assert min(ts) == 0.0 and max(ts) == 1.0
        assert all(0.0 <= t <= 1.0 for t in ts)


def test_seek_then_play_resumes_at_the_shown_time():
    clock = PlaybackClock(Timing("ease-out"))
    clock.seek(0.75)
    assert clock.time_at(clock.position) == pytest.approx(0.75, abs=1e-7)
    clock.set_timing(Timing("ease-in", 4, 0))
    assert clock.time_at(clock.position) == pytest.approx(0.75, abs=1e-7)


def test_eased_frames_are_the_geodesic_at_the_schedule():
    a, b = _curves()
    res = ma.match(a, b, n_samples=40)
    sched = Timing("ease-in", 2, 3).schedule(6, 25.0)
    frames = eased_frames(res, sched)
    assert frames.shape[0] == 2 + 6 + 3
    np.testing.assert_allclose(frames, res.path_at(sched.t))
    np.testing.assert_allclose(frames[0], frames[1])      # held source
    np.testing.assert_allclose(frames[-1], res.path(2)[-1])
    # linear and no holds: the uniform path, also when anchored
    lin = Timing().schedule(9, 25.0)
    np.testing.assert_allclose(eased_frames(res, lin, Anchor.FIRST),
                               anchor_frames(res.path(9), Anchor.FIRST, False), atol=1e-9)
