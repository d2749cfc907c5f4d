"""A cancel stops every DP path mid-fill (the event is set from another thread)."""

import threading

import numpy as np
import pytest

import morph_app as ma
from morph_app.core.dp import fill as dp_fill
from morph_app.core.dp.solve import solve_dp
from morph_app.core.errors import Cancelled
from morph_app.core.sampling import matching_grid, sample_for_matching

# Large enough that no path can finish before the cancel arrives (seconds of work).
N_BIG = 1500
NBHD_BIG = 20


def _curves(make_curve, n, hard=()):
    src = sample_for_matching(ma.Curve(make_curve(n=60)), matching_grid(n, False, hard))
    tgt = sample_for_matching(ma.Curve(make_curve(n=60)), matching_grid(n, False, hard))
    return src, tgt


def _cancel_soon(delay=0.05):
    event = threading.Event()
    timer = threading.Timer(delay, event.set)
    timer.start()
    return event, timer


def _no_dp_threads_left():
    return not [t for t in threading.enumerate() if t.name.startswith(("dp-cancel", "dp-block"))]


def test_a_set_event_stops_before_any_work(make_curve):
    src, tgt = _curves(make_curve, 50)
    event = threading.Event()
    event.set()
    with pytest.raises(Cancelled):
        solve_dp(src.params, tgt.params, src.q, tgt.q, cancel=event)


@pytest.mark.parametrize("mode", ["serial", "pipelined", "coarse-to-fine"])
def test_cancel_stops_a_uniform_fill(make_curve, monkeypatch, mode):
    src, tgt = _curves(make_curve, N_BIG)
    monkeypatch.setattr(dp_fill, "workers", lambda: 2)
    event, timer = _cancel_soon()
    with pytest.raises(Cancelled):
        solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=NBHD_BIG, cancel=event,
                 exact=mode != "coarse-to-fine", parallel=mode == "pipelined")
    timer.join()
    assert _no_dp_threads_left()


def test_cancel_stops_the_general_fill(make_curve):
    hard = np.array([0.4])
    src, tgt = _curves(make_curve, N_BIG // 2, hard)
    event, timer = _cancel_soon()
    with pytest.raises(Cancelled):
        solve_dp(src.params, tgt.params, src.q, tgt.q, neighborhood=NBHD_BIG, cancel=event,
                 hard_pairs=np.array([[0.4, 0.4]]))
    timer.join()
    assert _no_dp_threads_left()


def test_an_unset_event_changes_nothing(make_curve):
    src, tgt = _curves(make_curve, 120)
    plain = solve_dp(src.params, tgt.params, src.q, tgt.q)
    watched = solve_dp(src.params, tgt.params, src.q, tgt.q, cancel=threading.Event())
    assert watched.cost == plain.cost
    np.testing.assert_array_equal(watched.u, plain.u)
    assert _no_dp_threads_left()
