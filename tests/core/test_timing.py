"""Easing and holds of a morph's time (issue 21, item 4)."""

import json

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from morph_app.animation.timing import (
    MAX_HOLD,
    MIN_SPACING,
    Easing,
    EasingCurve,
    Timing,
    frame_schedule,
)
from morph_app.core.errors import InputError

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

U = np.linspace(0.0, 1.0, 2001)
STANDARD = [e.value for e in Easing if e is not Easing.CUSTOM]


@pytest.mark.parametrize("kind", STANDARD)
def test_standard_easings_are_monotone_and_fix_the_ends(kind):
    e = EasingCurve(kind)
    v = e(U)
    assert v[0] == 0.0 and v[-1] == 1.0
    assert np.all(np.diff(v) >= 0.0)
    assert e(0.0) == 0.0 and e(1.0) == 1.0


def test_standard_easings_have_their_shapes():
    lin, ein, eout, both = (EasingCurve(k) for k in STANDARD)
    assert np.max(np.abs(lin(U) - U)) == 0.0
    inner = U[1:-1]
    assert np.all(ein(inner) < inner) and np.all(eout(inner) > inner)  # slow start / end
    # slopes at the ends: ease-in starts at rest, ease-out ends at rest, in-out both
    h = 1e-6
    assert ein(h) / h < 1e-5 and (1 - eout(1 - h)) / h < 1e-5
    assert both(h) / h < 1e-5 and (1 - both(1 - h)) / h < 1e-5
    assert both(0.5) == pytest.approx(0.5)
    # ease-in and ease-out mirror each other: e_out(u) = 1 − e_in(1 − u)
    assert np.max(np.abs(eout(U) - (1.0 - ein(1.0 - U)))) < 1e-15


def test_custom_curve_passes_through_its_points_without_overshoot():
    pts = [(0.2, 0.0), (0.4, 0.5), (0.6, 0.5), (0.9, 0.98)]  # a hold at 0.5 in the middle
    e = EasingCurve("custom", pts)
    assert e.points[0] == (0.0, 0.0) and e.points[-1] == (1.0, 1.0)
    for x, y in e.points:
        assert e(x) == pytest.approx(y, abs=1e-15)
    v = e(U)
    assert np.all(np.diff(v) >= 0.0)
    # flat between equal values (a monotone cubic does not bulge there), and before 0.2
    mid = (U >= 0.4) & (U <= 0.6)
    assert np.max(np.abs(v[mid] - 0.5)) < 1e-12
    assert np.max(np.abs(v[U <= 0.2])) < 1e-12


def test_custom_curve_is_the_fritsch_carlson_cubic_of_scipy():
    pytest.importorskip("scipy")
    from scipy.interpolate import PchipInterpolator

    rng = np.random.default_rng(7)
    for size in (1, 2, 5, 11):
        xs = np.sort(rng.uniform(0.01, 0.99, size))
        ys = np.sort(rng.uniform(0.0, 1.0, size))
        e = EasingCurve("custom", list(zip(xs, ys, strict=True)))
        nodes = np.array(e.points)
        ref = PchipInterpolator(nodes[:, 0], nodes[:, 1])(U)
        assert np.max(np.abs(e(U) - ref)) < 1e-12


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.001, 0.999), st.floats(0.0, 1.0)), min_size=1,
                max_size=12))
def test_any_monotone_control_points_give_a_monotone_easing(raw):
    xs = sorted(p[0] for p in raw)
    ys = sorted(p[1] for p in raw)
    assume(np.all(np.diff(xs) >= MIN_SPACING))
    e = EasingCurve("custom", list(zip(xs, ys, strict=True)))
    v = e(U)
    assert v[0] == 0.0 and v[-1] == 1.0
    assert np.all(np.diff(v) >= -1e-15)
    assert np.all((v >= 0.0) & (v <= 1.0))
    for x, y in zip(xs, ys, strict=True):
        assert e(x) == pytest.approx(y, abs=1e-12)


@pytest.mark.parametrize("points, words", [
    ([(0.5, 0.6), (0.7, 0.4)], "nondecreasing"),
    ([(0.5, 0.2), (0.5, 0.3)], "increasing x"),
    ([(0.5, 0.2), (0.5 + 1e-9, 0.3)], "apart"),
    ([(0.0, 0.3)], "starts at 0"),
    ([(1.0, 0.9)], "ends at 1"),
    ([(0.5, 1.2)], r"\[0, 1\]"),
    ([(0.5, np.nan)], "finite"),
    ([0.5, 0.2], "pairs"),
    ([(k / 100, k / 100) for k in range(1, 99)], "at most"),
])
def test_bad_control_points(points, words):
    with pytest.raises(InputError, match=words):
        EasingCurve("custom", points)


def test_bad_easing_names_and_misplaced_points():
    with pytest.raises(InputError, match="ease-in-out"):
        EasingCurve("bounce")
    with pytest.raises(InputError, match="custom"):
        EasingCurve("linear", [(0.5, 0.5)])
    with pytest.raises(InputError, match=r"\[0, 1\]"):
        EasingCurve("ease-in")(1.5)


@pytest.mark.parametrize("easing", [*STANDARD, EasingCurve("custom", [(0.3, 0.6)])])
def test_schedule_follows_the_easing_and_the_holds(easing):
    timing = Timing(easing, hold_start=3, hold_end=5)
    s = timing.schedule(11, fps=24.0)
    curve = timing.easing
    assert len(s) == 3 + 11 + 5
    assert np.all(s.t[:3] == 0.0) and np.all(s.t[-5:] == 1.0)
    assert np.all(s.held[:3]) and np.all(s.held[-5:]) and not np.any(s.held[3:-5])
    u = np.linspace(0.0, 1.0, 11)
    assert np.max(np.abs(s.t[3:-5] - curve(u))) == 0.0
    assert np.max(np.abs(s.clock[3:-5] - u)) == 0.0
    assert np.max(np.abs(s.time_s - np.arange(19) / 24.0)) < 1e-15
    assert s.duration_s == pytest.approx(19 / 24.0)
    assert np.all(np.diff(s.t) >= 0.0)
    rec = s.records()
    assert [r["index"] for r in rec] == list(range(19))
    assert rec[4]["t"] == float(curve(0.1)) and rec[4]["time_s"] == pytest.approx(4 / 24)
    json.dumps(rec)


def test_linear_schedule_without_holds_is_the_uniform_path():
    s = frame_schedule(30, 25.0)
    assert np.max(np.abs(s.t - np.linspace(0, 1, 30))) == 0.0
    assert not s.held.any()


def test_timing_round_trips_through_json():
    for timing in (Timing(), Timing("ease-out", hold_start=2),
                   Timing(EasingCurve("custom", [(0.25, 0.1), (0.75, 0.9)]), 1, 4)):
        doc = json.loads(json.dumps(timing.as_dict()))
        back = Timing.from_dict(doc)
        assert back == timing
        assert np.array_equal(back.schedule(9, 12.0).t, timing.schedule(9, 12.0).t)
    assert Timing.from_dict({}) == Timing()
    assert Timing.from_dict({"easing": "ease-in"}).easing.kind is Easing.EASE_IN


@pytest.mark.parametrize("doc, words", [
    ({"easing": "linear", "hold": 2}, "unknown timing"),
    ({"easing": {"kind": "custom", "pts": []}}, "unknown easing"),
    ({"easing": 3}, "easing"),
    ([], "timing must be"),
    ({"hold_start": -1}, "hold_start"),
    ({"hold_end": MAX_HOLD + 1}, "hold_end"),
    ({"hold_start": 1.5}, "hold_start"),
])
def test_bad_timing_documents(doc, words):
    with pytest.raises(InputError, match=words):
        Timing.from_dict(doc)


@pytest.mark.parametrize("n, fps, words", [(1, 25.0, "n_frames"), (10, 0.0, "fps"),
                                           (10, -1.0, "fps"), (10, np.inf, "fps"),
                                           (2.5, 25.0, "n_frames")])
def test_bad_schedule_arguments(n, fps, words):
    with pytest.raises(InputError, match=words):
        frame_schedule(n, fps)
