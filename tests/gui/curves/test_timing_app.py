"""Issue 21 (4) in the app: the Timing panel's easing and holds drive playback and every
export, are undoable, and round-trip through a saved project."""

import json

import numpy as np
import pytest

import morph_app as ma
from morph_app.animation.timing import EasingCurve, Timing
from morph_app.gui.curves.easing_editor import TimingPanel
from morph_app.gui.curves.export_dialog import ExportOptions, export_job
from morph_app.gui.curves.morph_view import MorphView
from morph_app.model.curves import edits
from morph_app.model.curves.document import Document
from morph_app.model.curves.solve import compute_output
from morph_app.model.curves.timing_state import MORPH_SECONDS, PLAYBACK_FPS

SOLVE_MS = 60000


def _doc():
    doc = Document()
    x = np.linspace(0, 1, 50)
    doc.apply({"source": ma.Curve(np.c_[x, 0.3 * np.sin(3 * np.pi * x)]),
               "target": ma.Curve(np.c_[x, 0.3 * np.sin(3 * np.pi * x ** 2)]),
               "settings": doc.settings.replace(n_samples=50)})
    return doc


def _push(doc):
    return lambda edit: doc.apply(edit.changes)


class _Clock:
    """Stands in for the view's QElapsedTimer: each restart() reports ``ms``."""

    def __init__(self, ms):
        self.ms = ms

    def restart(self):
        return self.ms

    def start(self):
        pass


def _play(view, seconds, step_ms=40):
    view._clock = _Clock(step_ms)
    ts = []
    for _ in range(round(seconds * 1000 / step_ms)):
        view._tick()
        ts.append(view.t)
    return np.array(ts)


def test_easing_and_holds_change_playback_times(qtbot):
    doc = _doc()
    view = MorphView(doc)
    qtbot.addWidget(view)
    panel = TimingPanel(doc, _push(doc))
    qtbot.addWidget(panel)
    doc.set_output(compute_output(1, doc.solve_request(with_baseline=False)))
    view.loop.setCurrentIndex(0)          # once
    view.speed.setValue(1.0)
    view.set_playing(True)
    linear = _play(view, MORPH_SECONDS / 2)
    assert linear[-1] == pytest.approx(0.5, abs=1e-9)
    view.set_playing(False)
    panel.set_kind("ease-in")
    panel.hold_start.setValue(10)         # 10 frames = 0.4 s of the source first
    assert doc.timing == Timing("ease-in", 10, 0)
    view.set_time(0.0)
    view.set_playing(True)
    held = _play(view, 10 / PLAYBACK_FPS - 0.04)
    assert np.all(held == 0.0)
    eased = _play(view, MORPH_SECONDS / 2 + 0.04)
    assert eased[-1] == pytest.approx(0.25, abs=1e-9)        # e(1/2) = 1/4
    rest = _play(view, MORPH_SECONDS)
    assert rest[-1] == 1.0 and not view.play_btn.isChecked()  # once: stopped at the end
    assert np.all(np.diff(np.r_[held, eased, rest]) >= 0)


def test_custom_curve_drag_is_monotone_and_one_undo_step(qtbot):
    doc = _doc()
    stack = []

    def push(edit):
        stack.append(edit)
        doc.apply(edit.changes)

    panel = TimingPanel(doc, push)
    qtbot.addWidget(panel)
    panel.set_kind("custom")
    assert doc.timing.easing.kind == "custom"
    # the switch keeps the curve chosen before (linear)
    np.testing.assert_allclose(doc.timing.easing([0.3, 0.6]), [0.3, 0.6], atol=1e-12)
    key = edits.new_merge_key()
    panel.move_point(1, 0.5, 0.9, key)       # y clamped below the next point's 0.75
    assert doc.timing.easing.points[2] == (0.5, 0.75)
    panel.move_point(1, 0.9, 0.1, key)       # x between the neighbours, y not below 0.25
    x, y = doc.timing.easing.points[2]
    assert 0.5 < x < 0.75 and y == 0.25
    u = np.linspace(0, 1, 501)
    assert np.all(np.diff(doc.timing.easing(u)) >= 0)
    assert {e.merge_key for e in stack[-2:]} == {key}
    panel.add_point()
    assert len(panel.inner_points()) == 4
    panel.remove_point()
    assert len(panel.inner_points()) == 3


def test_export_frames_follow_the_easing_and_holds(tmp_path):
    doc = _doc()
    out = compute_output(1, doc.solve_request(with_baseline=False))
    timing = Timing(EasingCurve("custom", [(0.5, 0.2)]), hold_start=2, hold_end=3)
    for fmt, name in (("png", "frames"), ("svg", "svg_frames")):
        opts = ExportOptions(out=str(tmp_path / name), fmt=fmt, n_frames=7, fps=10.0,
                             size=(120, 90), transparent=False, pingpong=False,
                             hold_end_s=0.0, timing=timing)

        class Ctx:
            cancel = None

            def check(self):
                pass

            def progress(self, _item):
                pass

        export_job(out, [], opts, overwrite=False)(Ctx())
        index = json.loads((tmp_path / name / "frames.json").read_text())
        sched = timing.schedule(7, 10.0)
        assert index["count"] == 2 + 7 + 3
        np.testing.assert_allclose([f["t"] for f in index["frames"]], sched.t)
        np.testing.assert_allclose([f["time_s"] for f in index["frames"]], sched.time_s)
    # the data export holds the geodesic at those times
    opts = ExportOptions(out=str(tmp_path / "path.npy"), fmt="npy", n_frames=7, fps=10.0,
                         size=(120, 90), transparent=False, pingpong=False, hold_end_s=0.0,
                         timing=timing)
    export_job(out, [], opts, overwrite=False)(Ctx())
    np.testing.assert_allclose(np.load(tmp_path / "path.npy"),
                               out.result.path_at(timing.schedule(7, 10.0).t))


def test_timing_round_trips_through_a_saved_project(window, qtbot, curves, tmp_path):
    a, b = curves
    window.push(edits.set_curve(window.doc, "source", a))
    window.push(edits.set_curve(window.doc, "target", b))
    panel = window.timing_panel
    panel.set_kind("ease-in-out")
    panel.hold_end.setValue(4)
    panel.set_kind("custom")
    panel.move_point(0, 0.2, 0.05)
    timing = window.doc.timing
    assert timing.easing.kind == "custom" and timing.hold_end == 4
    path = tmp_path / "t.morph.json"
    assert window.save_to(str(path))
    window.undo_stack.undo()               # the drag
    assert window.doc.timing != timing
    qtbot.waitUntil(lambda: window.scheduler.idle, timeout=SOLVE_MS)
    assert window.open_project(str(path))
    assert window.doc.timing == timing
    assert panel.kind.currentData() == "custom" and panel.hold_end.value() == 4
    assert window.morph_view.playback.timing == timing
    qtbot.waitUntil(lambda: window.scheduler.idle and window.audit.runner.idle,
                    timeout=SOLVE_MS)
