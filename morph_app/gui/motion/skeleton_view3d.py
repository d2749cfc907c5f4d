"""Skeleton views of Motion mode: a 3-D view (pyqtgraph OpenGL) and a 2-D side-view fallback.

Both show several clips (A, B and the blend) at the shared playhead's time, side by side or
overlaid (toggle), over the ground with each foot's contact marks: one footprint per
contact interval, drawn bright while the foot is down. They take plain arrays
(:class:`~morph_app.model.motion.views.ClipFigure`), never a ``Motion``, so they serve any
source of poses.

* :class:`SkeletonView3D` orbits (left drag), pans (middle drag or Ctrl + left drag) and
  zooms (wheel) around a ground grid. Its GL items live in a :class:`SkeletonGLScene`,
  built once per set of clips; playing only hands new arrays to their ``setData``. The
  view is pyqtgraph's GL view in a native OpenGL window (:func:`make_gl_view_window`, embedded
  with ``QWidget.createWindowContainer``), not a ``QOpenGLWidget``: one ``QOpenGLWidget``
  anywhere in a window, shown or not, makes Qt compose the whole window through OpenGL at
  every repaint (about 8 ms per repaint of any widget under X with software GL, which
  halved the Curves mode's drag rate).
* :class:`SkeletonSideView` draws the same in a side projection (forward to the right, up)
  where OpenGL is unavailable (``QT_QPA_PLATFORM=offscreen``, remote sessions, no
  PyOpenGL); side by side there means stacked lanes.
* :func:`make_skeleton_view` picks the 3-D view when :func:`opengl_available`.
* :func:`share_gl_contexts` must run before the ``QApplication`` is made, or only the first
  3-D view of a process draws (a pyqtgraph limitation).

Coordinates are BVH's (x lateral, y up, z forward); the 3-D view maps them to pyqtgraph's
z-up world by :func:`to_gl`, a rotation (no mirror).

Signals (both views)
--------------------
sigLayoutChanged(object)
    The :class:`FigureLayout` was toggled.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QCoreApplication, QRect, Qt, Signal
from PySide6.QtGui import QColor, QOffscreenSurface, QOpenGLContext
from PySide6.QtWidgets import QHBoxLayout, QLabel, QToolButton, QVBoxLayout, QWidget

from ...core.errors import InternalError
from ...model.motion.views import ClipFigure, Contact
from ..common.style import configure_pyqtgraph, pen, qcolor
from .playhead import Playhead

__all__ = [
    "FigureLayout", "ContactMarks", "bone_segments", "to_gl", "floor_height",
    "lateral_offsets", "stacked_offsets", "contact_marks", "opengl_available",
    "OpenGLUnavailable", "share_gl_contexts", "SkeletonGLScene", "make_gl_view_window",
    "SkeletonView3D",
    "SkeletonSideView", "make_skeleton_view",
]

_BACKGROUND = (0.96, 0.96, 0.96, 1.0)
_GRID_COLOR = (0, 0, 0, 45)  # 0..255, as GLGridItem takes it
_FOOTPRINT_IDLE_ALPHA = 0.3
_FOOTPRINT_IDLE_PX = 7.0
_FOOTPRINT_DOWN_PX = 13.0
_LATERAL_GAP = 1.3  # side by side: lanes this many figure widths apart ...
_MIN_LANE = 0.45    # ... but at least this many figure heights (arms at the sides are thin)
_STACK_GAP = 1.25   # side view, side by side: lanes this many figure heights apart
_FOLLOW_DISTANCE = 3.0  # camera distance, in figure sizes (following) ...
_FRAME_DISTANCE = 1.3   # ... or in sizes of the whole scene (framing all)
_CAMERA_ELEVATION = 15.0  # degrees
_CAMERA_AZIMUTH = -35.0   # degrees from the forward axis: three-quarter front, lanes apart
_LABEL_LIFT = 0.07  # a name sits this many figure heights above its figure (per clip,
                    # overlaid, so the names do not cover each other)


class FigureLayout(Enum):
    """How several clips share the view."""

    SIDE_BY_SIDE = "side by side"
    OVERLAID = "overlaid"


class OpenGLUnavailable(RuntimeError):
    """The 3-D view was asked for where no OpenGL context can be made (use the side view)."""


@dataclass(frozen=True, eq=False)
class ContactMarks:
    """Footprints of one clip: one per contact interval.

    Attributes
    ----------
    positions : (M, 3) array
        Mean position of the foot's joint over the interval, dropped to the floor (BVH
        axes).
    contacts : tuple of Contact
        The interval of each mark.
    """

    positions: np.ndarray
    contacts: tuple[Contact, ...]

    def active(self, frame: int) -> np.ndarray:
        """(M,) bool: which feet are down at ``frame``."""
        return np.array([c.start <= frame <= c.end for c in self.contacts], dtype=bool)


def bone_segments(pose: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """(2B, 3) end points of the B bones, parent then child, for ``mode="lines"``.

    Parameters
    ----------
    pose : (J, 3) array
    parents : (J,) int array
    """
    child = np.flatnonzero(parents >= 0)
    out = np.empty((2 * len(child), 3))
    out[0::2] = pose[parents[child]]
    out[1::2] = pose[child]
    return out


def to_gl(points: np.ndarray) -> np.ndarray:
    """BVH (x lateral, y up, z forward) to the GL world (forward, lateral, up): a cyclic
    permutation of the axes, so a rotation, never a mirror. (..., 3) -> (..., 3)."""
    return np.asarray(points)[..., [2, 0, 1]]


def floor_height(clips: Sequence[ClipFigure]) -> float:
    """The ground: the lowest joint height over all clips and frames."""
    return float(min(c.positions[..., 1].min() for c in clips)) if clips else 0.0


def _height(clips: Sequence[ClipFigure]) -> float:
    floor = floor_height(clips)
    return max(float(max(c.positions[..., 1].max() for c in clips)) - floor, 1e-9)


def lateral_offsets(clips: Sequence[ClipFigure], layout: FigureLayout) -> np.ndarray:
    """(n, 3) shifts (BVH axes) that place the clips in parallel lanes.

    Side by side, clip ``k``'s mean root lateral position lands at
    ``(k - (n - 1) / 2) * lane`` from the clips' common mean, ``lane`` a figure's width times
    ``_LATERAL_GAP`` (at least ``_MIN_LANE`` figure heights). Overlaid, nothing moves.
    """
    out = np.zeros((len(clips), 3))
    if layout is FigureLayout.OVERLAID or not clips:
        return out
    width = max(float(np.ptp(c.positions[..., 0], axis=1).max()) for c in clips)
    lane = max(_LATERAL_GAP * width, _MIN_LANE * _height(clips))
    centres = np.array([c.positions[:, 0, 0].mean() for c in clips])
    slots = (np.arange(len(clips)) - (len(clips) - 1) / 2) * lane
    out[:, 0] = slots + centres.mean() - centres
    return out


def stacked_offsets(clips: Sequence[ClipFigure], layout: FigureLayout) -> np.ndarray:
    """(n, 3) upward shifts for the side view: side by side, clip 0 on top and each next
    clip ``_STACK_GAP`` figure heights lower, the last at its own height; overlaid, none."""
    out = np.zeros((len(clips), 3))
    if layout is FigureLayout.SIDE_BY_SIDE and clips:
        out[:, 1] = (len(clips) - 1 - np.arange(len(clips))) * _STACK_GAP * _height(clips)
    return out


def contact_marks(clip: ClipFigure, floor: float) -> ContactMarks:
    """One footprint per contact of ``clip``, at the foot's mean position, on ``floor``."""
    pts = np.zeros((len(clip.contacts), 3))
    for m, c in enumerate(clip.contacts):
        pts[m] = clip.positions[c.start:c.end + 1, clip.feet[c.foot]].mean(axis=0)
    pts[:, 1] = floor
    return ContactMarks(pts, tuple(clip.contacts))


def _footprint_colors(clip: ClipFigure, marks: ContactMarks, active: np.ndarray
                      ) -> np.ndarray:
    """(M, 4): the clip's colour, the right foot lightened; faint unless the foot is down."""
    base = np.array(clip.color, dtype=float)
    light = 0.55 * base + 0.45 * np.array([1.0, 1.0, 1.0, 1.0])
    cols = np.array([light if c.foot[:1].upper() == "R" else base for c in marks.contacts])
    cols = cols.reshape(-1, 4)
    cols[:, 3] = np.where(active, 1.0, _FOOTPRINT_IDLE_ALPHA)
    return cols


def _label_anchor(pose: np.ndarray, k: int, layout: FigureLayout, height: float
                  ) -> np.ndarray:
    """(3,) where clip ``k``'s name goes: above its highest joint; overlaid, one line
    higher per clip."""
    rows = 1 + (k if layout is FigureLayout.OVERLAID else 0)
    return pose[np.argmax(pose[:, 1])] + [0.0, rows * _LABEL_LIFT * height, 0.0]


def _nice_step(extent: float) -> float:
    """A 1-2-5 step that cuts ``extent`` into about 10 (for the grid)."""
    raw = max(extent, 1e-9) / 10.0
    mag = 10.0 ** np.floor(np.log10(raw))
    return float(mag * min((s for s in (1, 2, 5, 10) if s * mag >= raw), default=10))


def share_gl_contexts() -> None:
    """Let every GL view share one context group; call before the ``QApplication`` exists.

    pyqtgraph (0.14) caches each item type's shader program for the whole process, so a
    second ``GLViewWidget`` (another window, or a view made again after one was closed) in
    an unshared context draws nothing and logs ``GLError ... glUseProgram``
    (pyqtgraph issues #1822, #3455). Harmless when the app never makes a GL view.
    """
    attr = Qt.ApplicationAttribute.AA_ShareOpenGLContexts
    if QCoreApplication.instance() is not None:
        if not QCoreApplication.testAttribute(attr):
            raise InternalError("share_gl_contexts() must run before the QApplication "
                                "is created")
        return
    QCoreApplication.setAttribute(attr)


@functools.cache
def opengl_available() -> bool:
    """Whether the 3-D view can run here: PyOpenGL imports and a GL context can be made
    current (the offscreen Qt platform has none). Needs a ``QApplication``; asked once."""
    if QCoreApplication.instance() is None:
        raise InternalError("opengl_available() needs a QApplication first")
    try:
        import pyqtgraph.opengl  # noqa: F401
    except ImportError:  # PyOpenGL missing
        return False
    context = QOpenGLContext()
    if not context.create():
        return False
    surface = QOffscreenSurface()
    surface.create()
    ok = surface.isValid() and context.makeCurrent(surface)
    if ok:
        context.doneCurrent()
    return bool(ok)


class SkeletonGLScene:
    """The GL items of the 3-D view; needs no GL context until a view draws them.

    ``set_clips`` builds the items (one bone set, joint dots, footprints and a name label
    per clip, and the ground grid); ``show_time`` only calls their ``setData``.

    Attributes
    ----------
    items : list of GLGraphicsItem
        Everything to add to a ``GLViewWidget``.
    bones, joints, footprints, labels : list
        Per clip, in clip order.
    grid : GLGridItem
    """

    def __init__(self):
        import pyqtgraph.opengl as gl

        self._gl = gl
        self.clips: list[ClipFigure] = []
        self.layout = FigureLayout.SIDE_BY_SIDE
        self.offsets = np.zeros((0, 3))
        self.marks: list[ContactMarks] = []
        self.floor = 0.0
        self.height = 1.0
        self.grid = gl.GLGridItem(color=_GRID_COLOR)
        self.bones: list = []
        self.joints: list = []
        self.footprints: list = []
        self.labels: list = []
        self.time = 0.0

    @property
    def items(self) -> list:
        return [self.grid, *self.footprints, *self.bones, *self.joints, *self.labels]

    def set_clips(self, clips: Sequence[ClipFigure]) -> tuple[list, list]:
        """New clips; returns ``(removed, added)`` items for the view to take out and in
        (the same items are reused when the clip count stays)."""
        gl = self._gl
        old = self.items
        while len(self.bones) > len(clips):
            for group in (self.bones, self.joints, self.footprints, self.labels):
                group.pop()
        while len(self.bones) < len(clips):
            self.bones.append(gl.GLLinePlotItem(mode="lines", width=3.0, antialias=True,
                                                glOptions="opaque"))
            self.joints.append(gl.GLScatterPlotItem(size=6.0, pxMode=True,
                                                    glOptions="opaque"))
            self.footprints.append(gl.GLScatterPlotItem(pxMode=True,
                                                        glOptions="translucent"))
            self.labels.append(gl.GLTextItem(color=QColor(40, 40, 40)))
        self.clips = list(clips)
        self.floor = floor_height(self.clips)
        self.height = _height(self.clips) if self.clips else 1.0
        self.marks = [contact_marks(c, self.floor) for c in self.clips]
        for k, clip in enumerate(self.clips):
            self.bones[k].setData(color=clip.color)
            self.joints[k].setData(color=clip.color)
            self.labels[k].setData(text=clip.name)
        self._place()
        new = self.items
        return ([i for i in old if i not in new], [i for i in new if i not in old])

    def set_layout(self, layout: FigureLayout) -> None:
        self.layout = FigureLayout(layout)
        self._place()

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(3,) lowest and highest GL coordinates of all clips, as laid out."""
        if not self.clips:
            return np.zeros(3), np.ones(3)
        lo = np.min([to_gl(c.positions + o).min(axis=(0, 1))
                     for c, o in zip(self.clips, self.offsets, strict=True)], axis=0)
        hi = np.max([to_gl(c.positions + o).max(axis=(0, 1))
                     for c, o in zip(self.clips, self.offsets, strict=True)], axis=0)
        return lo, hi

    def show_time(self, time: float) -> list[int]:
        """Pose every clip at playhead ``time``; returns the frame shown per clip."""
        self.time = float(time)
        frames = []
        for k, (clip, off) in enumerate(zip(self.clips, self.offsets, strict=True)):
            f = clip.frame_at(time)
            frames.append(f)
            pose = clip.positions[f] + off
            self.bones[k].setData(pos=to_gl(bone_segments(pose, clip.parents)))
            self.joints[k].setData(pos=to_gl(pose))
            marks = self.marks[k]
            active = marks.active(f)
            size = np.where(active, _FOOTPRINT_DOWN_PX, _FOOTPRINT_IDLE_PX)
            self.footprints[k].setData(color=_footprint_colors(clip, marks, active), size=size)
            self.labels[k].setData(pos=to_gl(_label_anchor(pose, k, self.layout,
                                                           self.height)))
        return frames

    def _place(self) -> None:
        """Lay the clips out (offsets, footprints, grid) and redraw the current time."""
        self.offsets = lateral_offsets(self.clips, self.layout)
        for k, off in enumerate(self.offsets):
            pts = self.marks[k].positions + off
            self.footprints[k].setData(pos=to_gl(pts) if len(pts) else np.zeros((0, 3)))
        lo, hi = self.bounds()
        extent = float(max(hi[0] - lo[0], hi[1] - lo[1]))
        step = _nice_step(extent)
        self.grid.setSpacing(step, step, step)
        self.grid.setSize(np.ceil((hi[0] - lo[0]) / step + 2) * step,
                          np.ceil((hi[1] - lo[1]) / step + 2) * step, 1)
        self.grid.resetTransform()
        centre = (lo + hi) / 2
        self.grid.translate(centre[0], centre[1], self.floor)
        if self.clips:
            self.show_time(self.time)


class _SkeletonViewBase(QWidget):
    """Toolbar (overlay toggle, reset view), clips, layout and playhead for both views."""

    sigLayoutChanged = Signal(object)

    def __init__(self, parent=None):
        super().__init__(parent)
        self.clips: list[ClipFigure] = []
        self.layout_mode = FigureLayout.SIDE_BY_SIDE
        self.time = 0.0
        self._playhead: Playhead | None = None
        self.overlay_button = QToolButton()
        self.overlay_button.setText("Overlay")
        self.overlay_button.setCheckable(True)
        self.overlay_button.setToolTip("draw the clips on top of each other instead of side "
                                       "by side")
        self.overlay_button.toggled.connect(self._on_overlay_toggled)
        self.reset_button = QToolButton()
        self.reset_button.setText("Reset view")
        self.reset_button.clicked.connect(self.reset_camera)
        self._bar = QHBoxLayout()
        self._bar.setContentsMargins(2, 2, 2, 2)
        self._bar.addWidget(self.overlay_button)
        self._bar.addWidget(self.reset_button)
        self._bar.addStretch(1)
        self._layout = QVBoxLayout(self)
        self._layout.setContentsMargins(0, 0, 0, 0)
        self._layout.addLayout(self._bar)

    def set_clips(self, clips: Sequence[ClipFigure], reset_camera: bool = True) -> None:
        """Show these clips (A, B, the blend, …) at the current time; the camera is reset
        unless ``reset_camera`` is false (a new blend of the same clips keeps the view)."""
        self.clips = list(clips)
        self._rebuild()
        self.show_time(self.time)
        if reset_camera:
            self.reset_camera()

    def set_layout(self, layout: FigureLayout) -> None:
        """Side by side or overlaid (also what the *Overlay* button toggles)."""
        layout = FigureLayout(layout)
        self.overlay_button.setChecked(layout is FigureLayout.OVERLAID)  # -> _apply_layout

    def attach_playhead(self, playhead: Playhead | None) -> None:
        """Follow ``playhead``'s time (each clip through its own ``time_map``)."""
        if self._playhead is not None:
            self._playhead.sigTimeChanged.disconnect(self.show_time)
        self._playhead = playhead
        if playhead is not None:
            playhead.sigTimeChanged.connect(self.show_time)
            self.show_time(playhead.time)

    def show_time(self, time: float) -> None:
        self.time = float(time)
        if self.clips:
            self._draw(self.time)

    def reset_camera(self) -> None:
        """Frame all clips."""

    def _on_overlay_toggled(self, on: bool) -> None:
        layout = FigureLayout.OVERLAID if on else FigureLayout.SIDE_BY_SIDE
        if layout is self.layout_mode:
            return
        self.layout_mode = layout
        self._apply_layout()
        self.reset_camera()
        self.sigLayoutChanged.emit(layout)

    def _rebuild(self) -> None:
        raise NotImplementedError

    def _apply_layout(self) -> None:
        raise NotImplementedError

    def _draw(self, time: float) -> None:
        raise NotImplementedError


def _delete_deferred() -> None:
    # a GL window whose container was deleteLater()'d (closed) but never deleted crashes the
    # interpreter's exit (pytest-qt closes widgets so): delete them while Qt still runs
    from PySide6.QtCore import QEvent

    if QCoreApplication.instance() is not None:
        QCoreApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete)


@functools.cache
def _gl_view_window_class():
    """The GL window class, made at first use (pyqtgraph.opengl needs PyOpenGL)."""
    import atexit

    from pyqtgraph.opengl.GLViewWidget import GLViewMixin
    from PySide6.QtOpenGL import QOpenGLWindow

    atexit.register(_delete_deferred)

    class GLViewWindow(GLViewMixin, QOpenGLWindow):
        """pyqtgraph's GL view (orbit, pan, zoom, items) as a native ``QOpenGLWindow``;
        pyqtgraph's ``GLViewMixin`` is meant for this use."""

        # QWidget methods that the mixin and its items (GLTextItem) call
        def devicePixelRatioF(self) -> float:
            return float(self.devicePixelRatio())

        def rect(self) -> QRect:
            return QRect(0, 0, self.width(), self.height())

    return GLViewWindow


def make_gl_view_window():
    """pyqtgraph's GL view as a ``QOpenGLWindow``, to embed with
    ``QWidget.createWindowContainer`` (a ``QOpenGLWidget`` would make the whole main window
    compose through OpenGL: see the module docstring)."""
    return _gl_view_window_class()()


class SkeletonView3D(_SkeletonViewBase):
    """The 3-D skeleton view (see module doc). Raises :class:`OpenGLUnavailable` where
    :func:`opengl_available` is false."""

    def __init__(self, parent=None):
        if not opengl_available():
            raise OpenGLUnavailable("OpenGL is unavailable here (no PyOpenGL, or a Qt "
                                    "platform without GL such as 'offscreen'); use "
                                    "SkeletonSideView")
        super().__init__(parent)
        self.scene3d = SkeletonGLScene()
        self.view = make_gl_view_window()
        self.view.setBackgroundColor(qcolor(_BACKGROUND))
        self.view.addItem(self.scene3d.grid)
        # the widget that holds the GL window in the layout
        self.view_widget = QWidget.createWindowContainer(self.view, self)
        self.view_widget.setFocusPolicy(Qt.FocusPolicy.ClickFocus)
        self.view_widget.setMinimumSize(160, 120)
        # a native GL window shows no tooltip: the mouse's uses are said in the bar
        self.hint = QLabel("left drag: orbit · middle or Ctrl + left drag: pan · wheel: zoom")
        self.hint.setStyleSheet("color: #666")
        self.follow_button = QToolButton()
        self.follow_button.setText("Follow")
        self.follow_button.setCheckable(True)
        self.follow_button.setChecked(True)
        self.follow_button.setToolTip("keep the camera on the walkers as they move")
        self.follow_button.toggled.connect(lambda _on: self.reset_camera())
        self._bar.insertWidget(2, self.follow_button)
        self._bar.addWidget(self.hint)
        self._layout.addWidget(self.view_widget, 1)

    @property
    def follow(self) -> bool:
        return self.follow_button.isChecked()

    def reset_camera(self) -> None:
        """Frame all clips, or (following) the figures at the current time."""
        lo, hi = self.scene3d.bounds()
        if self.follow:  # the figures' size (names included), not the whole path
            distance = _FOLLOW_DISTANCE * float(max(hi[1] - lo[1], self._figure_extent()))
            centre = self._follow_centre()
        else:
            distance = _FRAME_DISTANCE * float(np.max(hi - lo))
            centre = (lo + hi) / 2
        self.view.setCameraPosition(pos=pg.Vector(*centre), distance=distance,
                                    elevation=_CAMERA_ELEVATION, azimuth=_CAMERA_AZIMUTH)

    def _follow_centre(self) -> np.ndarray:
        """(3,) GL point between the clips' roots at the current time, at mid height."""
        sc = self.scene3d
        if not sc.clips:
            return np.zeros(3)
        roots = [to_gl(c.positions[c.frame_at(sc.time), 0] + o)
                 for c, o in zip(sc.clips, sc.offsets, strict=True)]
        centre = np.mean(roots, axis=0)
        centre[2] = sc.floor + self._figure_extent() / 2
        return centre

    def _figure_extent(self) -> float:
        """Height of the figures with their names above them (overlaid: one line each)."""
        sc = self.scene3d
        rows = len(sc.clips) + 1 if sc.layout is FigureLayout.OVERLAID else 2
        return sc.height * (1.0 + rows * _LABEL_LIFT)

    def grab_frame(self):
        """The picture as the view stands now (a QImage), drawn for the grab: a GL window's
        framebuffer holds its last frame only until the next swap."""
        view = self.view
        if not view.isValid():  # never shown: nothing to draw into
            return view.grabFramebuffer()
        from OpenGL import GL

        view.makeCurrent()
        GL.glViewport(0, 0, view.deviceWidth(), view.deviceHeight())
        view.paintGL()
        image = view.grabFramebuffer()
        view.doneCurrent()
        return image

    def _rebuild(self) -> None:
        removed, added = self.scene3d.set_clips(self.clips)
        for item in removed:
            self.view.removeItem(item)
        for item in added:
            self.view.addItem(item)

    def _apply_layout(self) -> None:
        self.scene3d.set_layout(self.layout_mode)

    def _draw(self, time: float) -> None:
        self.scene3d.show_time(time)
        if self.follow:
            self.view.opts["center"] = pg.Vector(*self._follow_centre())
            self.view.update()


class SkeletonSideView(_SkeletonViewBase):
    """The 2-D fallback: a side projection (forward z to the right, height y up), aspect
    locked, pan and zoom with the mouse; side by side stacks the clips in lanes."""

    def __init__(self, parent=None):
        super().__init__(parent)
        configure_pyqtgraph()
        self.plot = pg.PlotWidget()
        self.plot.setBackground("w")
        item = self.plot.getPlotItem()
        item.setAspectLocked(True)
        item.setMenuEnabled(False)
        item.hideButtons()
        item.showGrid(x=True, y=True, alpha=0.12)
        item.setLabel("bottom", "forward")
        item.setLabel("left", "height")
        for name in ("left", "bottom"):
            item.getAxis(name).enableAutoSIPrefix(False)
        self.offsets = np.zeros((0, 3))
        self.marks: list[ContactMarks] = []
        self.floor = 0.0
        self.figure_height = 1.0  # the clips' height (not QWidget.height, the pixels)
        self.bones: list[pg.PlotDataItem] = []
        self.grounds: list[pg.PlotDataItem] = []
        self.footprints: list[pg.ScatterPlotItem] = []  # every footprint, faint, static
        self.down: list[pg.ScatterPlotItem] = []  # the feet down now, bright, on top
        self._down_brushes: list[list] = []  # per clip and mark: made once, not per frame
        self.labels: list[pg.TextItem] = []
        self._layout.addWidget(self.plot, 1)

    def reset_camera(self) -> None:
        if not self.clips:
            return
        pts = np.concatenate([(c.positions + o).reshape(-1, 3)
                              for c, o in zip(self.clips, self.offsets, strict=True)])
        top = pts[:, 1].max() + _LABEL_LIFT * (len(self.clips) + 1) * self.figure_height
        # one call: with the aspect locked, a second range call would undo the first
        self.plot.getPlotItem().getViewBox().setRange(
            xRange=(pts[:, 2].min(), pts[:, 2].max()),
            yRange=(min(pts[:, 1].min(), self.floor), top), padding=0.04)

    def _rebuild(self) -> None:
        item = self.plot.getPlotItem()
        while len(self.bones) > len(self.clips):
            for group in (self.bones, self.grounds, self.footprints, self.down, self.labels):
                item.removeItem(group.pop())
        while len(self.bones) < len(self.clips):
            self.grounds.append(item.plot([], [], pen=pen((0.6, 0.6, 0.6, 1.0), 1.0)))
            self.footprints.append(pg.ScatterPlotItem(symbol="s", pen=None,
                                                      size=_FOOTPRINT_IDLE_PX))
            self.down.append(pg.ScatterPlotItem(symbol="s", pen=None,
                                                size=_FOOTPRINT_DOWN_PX))
            item.addItem(self.footprints[-1])
            item.addItem(self.down[-1])
            self.bones.append(item.plot([], [], connect="pairs"))
            self.labels.append(pg.TextItem(anchor=(0.5, 1.0), color=(40, 40, 40)))
            item.addItem(self.labels[-1])
        for k, clip in enumerate(self.clips):
            self.bones[k].setPen(pen(clip.color, 3.0))
            self.labels[k].setText(clip.name)
        self.floor = floor_height(self.clips)
        self.figure_height = _height(self.clips) if self.clips else 1.0
        self.marks = [contact_marks(c, self.floor) for c in self.clips]
        self._down_brushes = [
            [pg.mkBrush(qcolor(c)) for c in _footprint_colors(clip, marks,
                                                              np.ones(len(marks.contacts)))]
            for clip, marks in zip(self.clips, self.marks, strict=True)]
        self._apply_layout()

    def _apply_layout(self) -> None:
        self.offsets = stacked_offsets(self.clips, self.layout_mode)
        stacked = self.layout_mode is FigureLayout.SIDE_BY_SIDE and len(self.clips) > 1
        self.plot.getPlotItem().setLabel("left", "height (lanes stacked)" if stacked
                                         else "height")
        for k, (clip, off) in enumerate(zip(self.clips, self.offsets, strict=True)):
            z = clip.positions[..., 2]
            self.grounds[k].setData([z.min(), z.max()], [self.floor + off[1]] * 2)
            pts = self.marks[k].positions + off
            idle = _footprint_colors(clip, self.marks[k], np.zeros(len(pts), dtype=bool))
            self.footprints[k].setData(x=pts[:, 2], y=pts[:, 1],
                                       brush=[pg.mkBrush(qcolor(c)) for c in idle])
        self.show_time(self.time)

    def _draw(self, time: float) -> None:
        for k, (clip, off) in enumerate(zip(self.clips, self.offsets, strict=True)):
            f = clip.frame_at(time)
            pose = clip.positions[f] + off
            seg = bone_segments(pose, clip.parents)
            self.bones[k].setData(seg[:, 2], seg[:, 1])
            active = np.flatnonzero(self.marks[k].active(f))
            pts = self.marks[k].positions[active] + off
            self.down[k].setData(x=pts[:, 2], y=pts[:, 1],
                                 brush=[self._down_brushes[k][m] for m in active])
            anchor = _label_anchor(pose, k, self.layout_mode, self.figure_height)
            self.labels[k].setPos(anchor[2], anchor[1])


def make_skeleton_view(prefer_3d: bool = True, parent=None) -> _SkeletonViewBase:
    """The 3-D view where OpenGL works (and ``prefer_3d``), else the 2-D side view."""
    if prefer_3d and opengl_available():
        return SkeletonView3D(parent)
    return SkeletonSideView(parent)
