"""The per-clip timeline: contact bars, feature markers (drag, bounds, undo), the warp
curve and the shared playhead. Offscreen; mouse drags are real Qt events."""

import numpy as np
import pytest
from PySide6.QtCore import QEvent, QPointF, Qt
from PySide6.QtGui import QMouseEvent, QUndoStack
from PySide6.QtWidgets import QApplication

from morph_app import InputError
from morph_app.gui.motion.playhead import Playhead, TimeMap
from morph_app.gui.motion.timeline import (
    FeatureTimesCommand,
    FeatureTimesEdit,
    MotionTimeline,
    foot_color,
)
from morph_app.model.motion.views import Contact, contact_intervals

FPS = 30.0
N = 91  # 3 s


@pytest.fixture
def timeline(qtbot):
    tl = MotionTimeline("A", N, FPS)
    qtbot.addWidget(tl)
    tl.resize(800, 260)
    tl.show()
    qtbot.waitExposed(tl)
    tl.set_contacts([(0, 20, "L"), (15, 40, "R"), (45, 70, "L")])
    tl.set_feature_times([0.5, 1.5, 2.5])
    QApplication.processEvents()
    return tl


# -- plain data -------------------------------------------------------------------------
def test_contact_intervals_validate():
    got = contact_intervals([(0, 3, "L"), (np.int64(4), 9, "R")], 10)
    assert got == [Contact(0, 3, "L"), Contact(4, 9, "R")]
    assert contact_intervals(got, 10) == got  # Contacts pass through, still checked
    with pytest.raises(InputError, match="within frames"):
        contact_intervals(got, 9)
    for bad in [(0, 10, "L"), (5, 4, "L"), (-1, 3, "L"), (0.5, 3, "L")]:
        with pytest.raises(InputError, match="contact"):
            contact_intervals([bad], 10)
    with pytest.raises(InputError, match="start_frame, end_frame, foot"):
        contact_intervals([(0, 3)], 10)


def test_foot_colors_tell_left_from_right():
    assert foot_color("L") == foot_color("LeftFoot") != foot_color("R")
    assert foot_color("R") == foot_color("right")
    assert foot_color("tail") not in (foot_color("L"), foot_color("R"))


def test_edit_value_names_what_moved_and_inverts():
    e = FeatureTimesEdit("B", np.array([0.1, 0.5, 0.9]), np.array([0.1, 0.6, 0.9]))
    assert e.text == "move feature 2 of clip B"
    inv = e.inverse()
    assert inv.clip == "B" and np.array_equal(inv.new, e.old) and np.array_equal(inv.old, e.new)
    assert FeatureTimesEdit("A", [0.1], [0.1, 0.2]).text == "change the features of clip A"
    with pytest.raises(InputError, match="finite"):
        FeatureTimesEdit("A", [0.1], [np.nan])


# -- the widget ----------------------------------------------------------------------------
def test_contact_bars_cover_their_frames(timeline):
    assert sorted(timeline.bars) == ["L", "R"]
    left = timeline.bars["L"].opts
    # frames 0..20 and 45..70 inclusive, each frame a bar 1/fps wide centred on its time
    assert np.allclose(left["x0"], [-0.5 / FPS, 44.5 / FPS])
    assert np.allclose(left["width"], [21 / FPS, 26 / FPS])
    right = timeline.bars["R"].opts
    assert np.allclose(right["x0"], [14.5 / FPS]) and np.allclose(right["width"], [26 / FPS])
    ticks = timeline.track.getAxis("left")._tickLevels[0]
    assert [label for _pos, label in ticks] == ["L", "R"]


def test_contacts_outside_the_clip_are_input_errors(timeline):
    with pytest.raises(InputError, match="0..90"):
        timeline.set_contacts([(80, 95, "L")])


def test_axes_use_plain_numbers(timeline):
    for plot in (timeline.track, timeline.warp_plot):
        for name in ("left", "bottom"):
            assert plot.getAxis(name).autoSIPrefix is False


def test_feature_markers_are_reused_and_sorted(timeline):
    first = list(timeline.markers)
    timeline.set_feature_times([2.0, 0.2, 1.0])
    assert timeline.markers == first  # same items, new values
    assert np.allclose(timeline.feature_times, [0.2, 1.0, 2.0])
    assert np.allclose([m.value() for m in timeline.markers], [0.2, 1.0, 2.0])
    timeline.set_feature_times([1.0])
    assert len(timeline.markers) == 1
    with pytest.raises(InputError, match="in the clip"):
        timeline.set_feature_times([3.5])


def test_move_feature_emits_old_and_new(timeline, qtbot):
    with qtbot.waitSignal(timeline.sigFeatureTimesEdited) as blocker:
        timeline.move_feature(1, 1.2)
    clip, old, new = blocker.args
    assert clip == "A"
    assert np.allclose(old, [0.5, 1.5, 2.5]) and np.allclose(new, [0.5, 1.2, 2.5])


def test_a_marker_cannot_pass_its_neighbours_or_leave_the_clip(timeline):
    edits = []
    timeline.sigFeatureTimesEdited.connect(lambda *a: edits.append(a))
    timeline.move_feature(1, 2.9)  # past feature 3: stops one frame before it
    assert timeline.feature_times[1] == pytest.approx(2.5 - 1 / FPS)
    timeline.move_feature(0, -4.0)
    assert timeline.feature_times[0] == 0.0
    timeline.move_feature(2, 9.0)
    assert timeline.feature_times[2] == pytest.approx(3.0)
    assert np.all(np.diff(timeline.feature_times) > 0)
    assert len(edits) == 3
    timeline.move_feature(2, 9.0)  # no change, no edit
    assert len(edits) == 3
    with pytest.raises(InputError, match="no feature 5"):
        timeline.move_feature(5, 1.0)


def _send(widget, kind, pos, buttons):
    button = Qt.MouseButton.LeftButton if kind != QEvent.Type.MouseMove else \
        Qt.MouseButton.NoButton
    ev = QMouseEvent(kind, QPointF(pos), widget.mapToGlobal(QPointF(pos)), button, buttons,
                     Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(widget, ev)


def _widget_point(timeline, time, frac_y=0.5):
    """Viewport pixel of ``time`` on the track, ``frac_y`` down its height."""
    vb = timeline.track.getViewBox()
    rect = vb.sceneBoundingRect()
    scene_x = vb.mapViewToScene(QPointF(time, 0.0)).x()
    scene = QPointF(scene_x, rect.top() + frac_y * rect.height())
    return timeline.graphics.mapFromScene(scene)


def test_dragging_a_marker_with_the_mouse(timeline, qtbot):
    viewport = timeline.graphics.viewport()
    start, end = _widget_point(timeline, 1.5), _widget_point(timeline, 1.0)
    held = Qt.MouseButton.LeftButton
    with qtbot.waitSignal(timeline.sigFeatureTimesEdited, timeout=3000) as blocker:
        _send(viewport, QEvent.Type.MouseButtonPress, start, held)
        for f in np.linspace(0.0, 1.0, 8)[1:]:
            p = start + (end - start) * f
            _send(viewport, QEvent.Type.MouseMove, p, held)
        _send(viewport, QEvent.Type.MouseButtonRelease, end, Qt.MouseButton.NoButton)
    _clip, old, new = blocker.args
    assert np.allclose(old, [0.5, 1.5, 2.5])
    px = timeline.track.getViewBox().viewPixelSize()[0]  # one pixel, in seconds
    assert abs(new[1] - 1.0) < 3 * px
    assert new[0] == 0.5 and new[2] == 2.5


def test_feature_edits_undo_through_the_command(timeline):
    stack = QUndoStack()
    timeline.sigFeatureTimesEdited.connect(
        lambda clip, old, new: stack.push(FeatureTimesCommand(
            FeatureTimesEdit(clip, old, new), lambda _c, t: timeline.set_feature_times(t))))
    timeline.move_feature(0, 0.8)
    timeline.move_feature(2, 2.0)
    assert np.allclose(timeline.feature_times, [0.8, 1.5, 2.0])
    assert stack.undoText() == "move feature 3 of clip A"
    stack.undo()
    assert np.allclose(timeline.feature_times, [0.8, 1.5, 2.5])
    stack.undo()
    assert np.allclose(timeline.feature_times, [0.5, 1.5, 2.5])
    stack.redo()
    assert np.allclose(timeline.feature_times, [0.8, 1.5, 2.5])
    assert np.allclose([m.value() for m in timeline.markers], [0.8, 1.5, 2.5])


def test_warp_curve_gets_the_warp(timeline):
    ta = np.linspace(0.0, 3.0, 31)
    tb = 2.0 * (ta / 3.0) ** 1.5
    timeline.set_warp(ta, tb, "B")
    x, y = timeline.warp_curve.getData()
    assert np.array_equal(x, ta) and np.array_equal(y, tb)
    assert timeline.warp_plot.getAxis("left").labelText == "clip B (s)"
    with pytest.raises(InputError, match="as many"):
        timeline.set_warp(ta, tb[:-1])
    timeline.set_warp([], [])
    x, _y = timeline.warp_curve.getData()
    assert x is None or len(x) == 0


def test_cursor_follows_the_playhead_through_the_time_map(timeline):
    ph = Playhead(duration=3.0)
    ta = np.linspace(0.0, 3.0, 4)
    tb = np.array([0.0, 0.5, 1.0, 3.0])
    timeline.attach_playhead(ph, TimeMap.from_warp(ta, tb))
    ph.seek(1.5)
    assert timeline.playhead_line.value() == pytest.approx(0.75)
    assert timeline.warp_cursor.value() == pytest.approx(0.75)
    timeline.attach_playhead(None)
    ph.seek(2.0)
    assert timeline.playhead_line.value() == pytest.approx(0.75)  # detached


def test_clicking_the_track_seeks_the_playhead(timeline, qtbot):
    ph = Playhead(duration=6.0)
    timeline.attach_playhead(ph, TimeMap(np.array([0.0, 6.0]), np.array([0.0, 3.0])))
    viewport = timeline.graphics.viewport()
    p = _widget_point(timeline, 2.0, frac_y=0.98)  # below the bars, between markers
    with qtbot.waitSignal(timeline.sigSeekRequested, timeout=3000) as blocker:
        _send(viewport, QEvent.Type.MouseButtonPress, p, Qt.MouseButton.LeftButton)
        _send(viewport, QEvent.Type.MouseButtonRelease, p, Qt.MouseButton.NoButton)
    px = timeline.track.getViewBox().viewPixelSize()[0]
    assert abs(blocker.args[0] - 2.0) < 2 * px
    assert ph.time == pytest.approx(2 * blocker.args[0])  # clip time 2 s = playhead 4 s


def test_clicking_the_warp_row_seeks_too(timeline, qtbot):
    ph = Playhead(duration=3.0)
    timeline.attach_playhead(ph)
    vb = timeline.warp_plot.getViewBox()
    rect = vb.sceneBoundingRect()
    scene = QPointF(vb.mapViewToScene(QPointF(0.7, 0.0)).x(), rect.center().y())
    p = timeline.graphics.mapFromScene(scene)
    viewport = timeline.graphics.viewport()
    _send(viewport, QEvent.Type.MouseButtonPress, p, Qt.MouseButton.LeftButton)
    _send(viewport, QEvent.Type.MouseButtonRelease, p, Qt.MouseButton.NoButton)
    assert ph.time == pytest.approx(0.7, abs=3 * vb.viewPixelSize()[0])


def test_a_new_clip_clears_the_old_data(timeline):
    timeline.set_warp([0.0, 3.0], [0.0, 2.0])
    timeline.set_clip(31, 10.0)
    assert timeline.duration == pytest.approx(3.0)
    assert timeline.contacts == [] and len(timeline.feature_times) == 0
    with pytest.raises(InputError, match="fps"):
        timeline.set_clip(10, 0.0)
