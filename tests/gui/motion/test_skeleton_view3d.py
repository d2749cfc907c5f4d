"""Skeleton views: the geometry handed to the items (checked against plain loops), the GL
items without a GL context, the 2-D side view offscreen, and the 3-D widget itself where a
GL context can be made (not offscreen: run ``xvfb-run -a python3 -m pytest
tests/gui/motion/test_skeleton_view3d.py`` with ``QT_QPA_PLATFORM=xcb`` to include it)."""

import numpy as np
import pytest
from PySide6.QtWidgets import QApplication

from morph_app import InputError
from morph_app.gui.motion.playhead import Playhead, TimeMap
from morph_app.gui.motion.skeleton_view3d import (
    FigureLayout,
    SkeletonSideView,
    bone_segments,
    contact_marks,
    floor_height,
    lateral_offsets,
    make_skeleton_view,
    opengl_available,
    share_gl_contexts,
    stacked_offsets,
    to_gl,
)
from morph_app.model.motion.views import ClipFigure

# before pytest-qt makes the QApplication (collection imports every test module first);
# every GL test gets its own view, and pyqtgraph caches shaders per process
if QApplication.instance() is None:
    share_gl_contexts()

FPS = 30.0
# root, left hip, left foot, right hip, right foot, head
PARENTS = np.array([-1, 0, 1, 0, 3, 0])
FEET = {"L": 2, "R": 4}


def walker(n=60, lateral=0.0, speed=1.0, rng=None):
    """(n, 6, 3) positions of a stick walker moving along +z (BVH axes, y up)."""
    t = np.arange(n) / FPS
    z = speed * t
    pos = np.zeros((n, 6, 3))
    pos[:, 0] = np.stack([np.full(n, lateral), np.full(n, 1.0), z], axis=1)
    for j, side, phase in ((1, -0.15, 0.0), (3, 0.15, np.pi)):
        pos[:, j] = pos[:, 0] + [side, -0.1, 0.0]
        swing = 0.3 * np.sin(2 * np.pi * t + phase)
        pos[:, j + 1] = pos[:, j] + np.stack([np.zeros(n), -0.9 + 0.1 * np.maximum(swing, 0),
                                              swing], axis=1)
    pos[:, 5] = pos[:, 0] + [0.0, 0.7, 0.0]
    if rng is not None:
        pos += rng.normal(scale=0.01, size=pos.shape)
    return pos


def clip(name="A", n=60, lateral=0.0, contacts=((0, 14, "L"), (30, 44, "L"), (15, 29, "R")),
         time_map=None, color=(0.2, 0.4, 0.8, 1.0)):
    return ClipFigure(name, walker(n, lateral), PARENTS, FPS, contacts, FEET, color, time_map)


# -- plain data and geometry (no Qt) --------------------------------------------------------
def test_clip_validation_messages():
    good = walker(10)
    cases = [
        (dict(positions=good[..., :2]), "frames, joints, 3"),
        (dict(parents=np.array([-1, 0, 1])), "parents must be 6 integers"),
        (dict(parents=np.array([-1, 0, 5, 0, 3, 0])), "earlier joint"),
        (dict(parents=PARENTS.astype(float)), "integers"),
        (dict(fps=0.0), "fps"),
        (dict(contacts=[(0, 3, "tail")]), "'tail' has no joint"),
        (dict(contacts=[(0, 10, "L")]), "within frames"),
        (dict(feet={"L": 9}), "joint 9"),
        (dict(positions=np.where(good > 0.5, np.nan, good)), "finite"),
        (dict(color=(0.1, 0.2)), "RGB or RGBA"),
        (dict(color=(0.1, 0.2, 255)), "RGB or RGBA"),
    ]
    for change, msg in cases:
        kw = dict(name="A", positions=good, parents=PARENTS, fps=FPS, contacts=[], feet=FEET)
        kw.update(change)
        with pytest.raises(InputError, match=msg):
            ClipFigure(**kw)


def test_clip_colour_gets_an_alpha():
    c = ClipFigure("A", walker(5), PARENTS, FPS, color=(0.1, 0.2, 0.3))
    assert c.color == (0.1, 0.2, 0.3, 1.0)


def test_bone_segments_against_a_loop(rng):
    pose = rng.normal(size=(6, 3))
    want = []
    for j, p in enumerate(PARENTS):
        if p >= 0:
            want += [pose[p], pose[j]]
    assert np.array_equal(bone_segments(pose, PARENTS), np.array(want))


def test_to_gl_is_a_rotation_that_puts_up_on_z():
    m = to_gl(np.eye(3))  # rows: images of x, y, z
    assert np.isclose(np.linalg.det(m), 1.0)
    assert np.array_equal(to_gl(np.array([0.0, 1.0, 0.0])), [0.0, 0.0, 1.0])  # up
    assert np.array_equal(to_gl(np.array([0.0, 0.0, 1.0])), [1.0, 0.0, 0.0])  # forward


def test_side_by_side_lanes_are_evenly_spaced_wherever_the_clips_were():
    clips = [clip("A", lateral=3.0), clip("B", lateral=-1.0), clip("blend", lateral=0.4)]
    off = lateral_offsets(clips, FigureLayout.SIDE_BY_SIDE)
    centres = np.array([(c.positions[:, 0, 0] + o[0]).mean()
                        for c, o in zip(clips, off, strict=True)])
    gaps = np.diff(centres)
    assert np.allclose(gaps, gaps[0]) and gaps[0] > 0
    # lanes wider than a figure: no two figures share lateral space
    width = max(np.ptp(c.positions[..., 0], axis=1).max() for c in clips)
    assert gaps[0] > width
    assert np.isclose(centres.mean(), np.mean([3.0, -1.0, 0.4]))
    assert np.all(off[:, 1:] == 0)
    assert np.all(lateral_offsets(clips, FigureLayout.OVERLAID) == 0)


def test_stacked_lanes_of_the_side_view():
    clips = [clip("A"), clip("B"), clip("blend")]
    off = stacked_offsets(clips, FigureLayout.SIDE_BY_SIDE)
    height = walker()[..., 1].max() - walker()[..., 1].min()
    assert np.all(off[:, [0, 2]] == 0) and off[-1, 1] == 0
    assert np.all(-np.diff(off[:, 1]) > height)  # clip 0 on top, lanes apart
    assert np.all(stacked_offsets(clips, FigureLayout.OVERLAID) == 0)


def test_contact_marks_sit_on_the_floor_under_the_foot():
    c = clip()
    floor = floor_height([c])
    assert floor == c.positions[..., 1].min()
    marks = contact_marks(c, floor)
    assert len(marks.positions) == 3
    for pt, contact in zip(marks.positions, c.contacts, strict=True):
        foot = c.positions[contact.start:contact.end + 1, FEET[contact.foot]]
        assert np.allclose(pt[[0, 2]], foot[:, [0, 2]].mean(axis=0))
        assert pt[1] == floor
    assert marks.active(20).tolist() == [False, False, True]
    assert marks.active(14).tolist() == [True, False, False]  # end frames are inclusive


def test_clip_frame_follows_its_time_map():
    c = clip(time_map=TimeMap(np.array([0.0, 4.0]), np.array([0.0, 2.0])))
    assert c.frame_at(2.0) == 30  # playhead 2 s = clip 1 s
    assert c.frame_at(100.0) == c.n_frames - 1
    assert clip().frame_at(1.0) == 30


# -- GL items without a context -----------------------------------------------------------------
@pytest.fixture
def gl_scene(qtbot):
    pytest.importorskip("OpenGL", reason="PyOpenGL is not installed (pip install PyOpenGL)")
    from morph_app.gui.motion.skeleton_view3d import SkeletonGLScene

    scene = SkeletonGLScene()
    removed, added = scene.set_clips([clip("A"), clip("B", lateral=0.5)])
    # everything but the grid, which the scene has from the start
    assert removed == [] and [i for i in scene.items if i not in added] == [scene.grid]
    return scene


def test_gl_items_get_the_laid_out_pose(gl_scene):
    frames = gl_scene.show_time(0.5)
    assert frames == [15, 15]
    for k, c in enumerate(gl_scene.clips):
        pose = c.positions[15] + gl_scene.offsets[k]
        assert np.allclose(gl_scene.bones[k].pos, to_gl(bone_segments(pose, PARENTS)))
        assert np.allclose(gl_scene.joints[k].pos, to_gl(pose))
        colors = gl_scene.footprints[k].color
        assert np.allclose(colors[:, 3], [0.3, 0.3, 1.0])  # only the right foot is down
        marks = contact_marks(c, gl_scene.floor).positions + gl_scene.offsets[k]
        assert np.allclose(gl_scene.footprints[k].pos, to_gl(marks))
    lo, hi = gl_scene.bounds()
    assert gl_scene.grid.size()[0] >= hi[0] - lo[0]


def test_playing_reuses_the_gl_items(gl_scene):
    items = [id(i) for i in gl_scene.items]
    ph = Playhead(duration=2.0)
    ph.sigTimeChanged.connect(gl_scene.show_time)
    ph.play()
    for _ in range(10):
        ph.tick(0.05)
    ph.pause()
    assert [id(i) for i in gl_scene.items] == items
    assert np.allclose(gl_scene.joints[0].pos, to_gl(gl_scene.clips[0].positions[15]
                                                     + gl_scene.offsets[0]))
    # the same number of clips again: nothing added or removed
    assert gl_scene.set_clips([clip("A"), clip("blend")]) == ([], [])
    removed, added = gl_scene.set_clips([clip("A")])
    assert len(added) == 0 and len(removed) == 4  # bones, joints, footprints, label


def test_overlay_moves_the_gl_figures_onto_their_data(gl_scene):
    gl_scene.set_layout(FigureLayout.OVERLAID)
    gl_scene.show_time(0.0)
    for k, c in enumerate(gl_scene.clips):
        assert np.allclose(gl_scene.joints[k].pos, to_gl(c.positions[0]))
    gl_scene.set_layout(FigureLayout.SIDE_BY_SIDE)
    lateral = [gl_scene.joints[k].pos[0, 1] for k in range(2)]  # GL y = BVH x
    assert lateral[1] - lateral[0] > 0.3


# -- the 2-D side view (works offscreen) ---------------------------------------------------
@pytest.fixture
def side_view(qtbot):
    view = SkeletonSideView()
    qtbot.addWidget(view)
    view.resize(600, 400)
    view.show()
    qtbot.waitExposed(view)
    view.set_clips([clip("A"), clip("B", n=40, contacts=[(0, 10, "R")])])
    return view


def test_side_view_plays_with_the_playhead(side_view):
    ph = Playhead(duration=2.0)
    side_view.attach_playhead(ph)
    ph.seek(1.0)
    for k, c in enumerate(side_view.clips):
        f = min(30, c.n_frames - 1)
        seg = bone_segments(c.positions[f] + side_view.offsets[k], PARENTS)
        x, y = side_view.bones[k].getData()
        assert np.allclose(x, seg[:, 2]) and np.allclose(y, seg[:, 1])
    items = list(side_view.bones)
    ph.play()
    ph.tick(0.3)
    assert side_view.bones == items  # the same items, new data
    x, _ = side_view.bones[0].getData()
    assert np.allclose(x, bone_segments(side_view.clips[0].positions[39], PARENTS)[:, 2])


def test_side_view_overlay_toggle(side_view, qtbot):
    assert side_view.offsets[0, 1] > 0  # side by side: A stacked above B
    with qtbot.waitSignal(side_view.sigLayoutChanged) as blocker:
        side_view.overlay_button.click()
    assert blocker.args == [FigureLayout.OVERLAID]
    assert np.all(side_view.offsets == 0)
    _, y = side_view.bones[0].getData()
    assert np.allclose(y, bone_segments(side_view.clips[0].positions[0], PARENTS)[:, 1])
    side_view.set_layout(FigureLayout.SIDE_BY_SIDE)
    assert not side_view.overlay_button.isChecked() and side_view.offsets[0, 1] > 0


def test_side_view_footprints_and_axes(side_view):
    marks = contact_marks(side_view.clips[0], side_view.floor).positions + side_view.offsets[0]
    x, y = side_view.footprints[0].getData()
    assert np.allclose(x, marks[:, 2]) and np.allclose(y, marks[:, 1])  # all, faint
    x, y = side_view.down[0].getData()
    assert np.allclose(x, marks[[0], 2]) and np.allclose(y, marks[[0], 1])  # frame 0: L
    side_view.show_time(20 / FPS)
    x, _ = side_view.down[0].getData()
    assert np.allclose(x, marks[[2], 2])  # the right foot's contact 15..29
    for name in ("left", "bottom"):
        assert side_view.plot.getPlotItem().getAxis(name).autoSIPrefix is False


def test_factory_falls_back_to_the_side_view(qtbot):
    view = make_skeleton_view(prefer_3d=False)
    qtbot.addWidget(view)
    assert isinstance(view, SkeletonSideView)
    if not opengl_available():
        view = make_skeleton_view()
        qtbot.addWidget(view)
        assert isinstance(view, SkeletonSideView)


# -- the 3-D widget (needs a GL context) ---------------------------------------------------
def _needs_gl(qtbot):
    if not opengl_available():
        pytest.skip("no OpenGL context on this Qt platform (QT_QPA_PLATFORM=offscreen has "
                    "none, or PyOpenGL is missing); the GL items are tested above without "
                    "one. For the widget: QT_QPA_PLATFORM=xcb xvfb-run -a pytest ...")


def test_3d_view_unavailable_is_a_clear_error(qtbot):
    if opengl_available():
        pytest.skip("OpenGL works here")
    from morph_app.gui.motion.skeleton_view3d import OpenGLUnavailable, SkeletonView3D

    with pytest.raises(OpenGLUnavailable, match="SkeletonSideView"):
        SkeletonView3D()


@pytest.fixture
def view3d(qtbot):
    _needs_gl(qtbot)
    from morph_app.gui.motion.skeleton_view3d import SkeletonView3D

    view = SkeletonView3D()
    qtbot.addWidget(view)
    view.resize(500, 360)
    view.show()
    qtbot.waitExposed(view)
    view.set_clips([clip("A"), clip("B", lateral=0.3, color=(0.9, 0.4, 0.1, 1.0))])
    return view


def test_3d_view_draws_and_updates_on_play(view3d, qtbot):
    ph = Playhead(duration=2.0)
    view3d.attach_playhead(ph)
    n_items = len(view3d.view.items)
    before = view3d.grab_frame()
    ph.play()
    ph.tick(0.5)
    ph.pause()  # no timer ticks from here on: the time stays 0.5
    qtbot.wait(50)
    after = view3d.grab_frame()
    assert len(view3d.view.items) == n_items
    assert view3d.scene3d.time == pytest.approx(0.5)
    assert before.size() == after.size() and before != after  # the figures moved
    # something other than the background was drawn
    img = after.convertToFormat(after.Format.Format_RGB888)
    arr = np.frombuffer(img.constBits(), np.uint8, img.sizeInBytes())
    assert len(np.unique(arr)) > 20


def test_3d_view_camera_follows_and_overlay_toggles(view3d, qtbot):
    view3d.show_time(1.5)
    centre = np.array(list(view3d.view.opts["center"]))
    assert np.allclose(centre[:2], view3d._follow_centre()[:2])
    assert centre[0] == pytest.approx(walker()[45, 0, 2], abs=1e-6)  # forward = GL x
    with qtbot.waitSignal(view3d.sigLayoutChanged):
        view3d.overlay_button.click()
    assert view3d.scene3d.layout is FigureLayout.OVERLAID
    view3d.follow_button.setChecked(False)
    view3d.show_time(0.0)
    assert view3d.view.opts["center"] != pg_vector(centre)


def pg_vector(values):
    import pyqtgraph as pg

    return pg.Vector(*values)


def test_one_playhead_drives_the_views_and_the_timelines(side_view, qtbot):
    from morph_app.gui.motion.timeline import MotionTimeline

    ta = np.linspace(0.0, 59 / FPS, 30)
    warp = TimeMap.from_warp(ta, 0.5 * ta)  # B plays at half speed in A's time
    side_view.set_clips([clip("A"), clip("B", time_map=warp)])
    timelines = [MotionTimeline("A", 60, FPS), MotionTimeline("B", 60, FPS)]
    ph = Playhead(duration=59 / FPS)
    side_view.attach_playhead(ph)
    for tl, m in zip(timelines, (None, warp), strict=True):
        qtbot.addWidget(tl)
        tl.attach_playhead(ph, m)
    ph.seek(1.0)
    assert [c.frame_at(ph.time) for c in side_view.clips] == [30, 15]
    x, _ = side_view.bones[1].getData()
    assert np.allclose(x, bone_segments(side_view.clips[1].positions[15], PARENTS)[:, 2])
    assert [tl.playhead_line.value() for tl in timelines] == pytest.approx([1.0, 0.5])


def test_new_clips_keep_the_view_when_asked(side_view):
    vb = side_view.plot.getPlotItem().getViewBox()
    vb.setRange(xRange=(10.0, 11.0), yRange=(0.0, 1.0), padding=0.0)
    before = vb.viewRange()
    side_view.set_clips([clip("A"), clip("B", lateral=0.2)], reset_camera=False)  # a blend
    assert np.allclose(vb.viewRange(), before)
    side_view.set_clips([clip("A"), clip("B", lateral=0.2)])  # new clips: framed again
    assert not np.allclose(vb.viewRange(), before)
