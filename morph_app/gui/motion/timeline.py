"""A timeline for one motion clip: foot contacts, feature times, the time warp, the playhead.

Two rows over the clip's time axis (seconds), x-linked:

* the *track*: one lane per foot with its contact intervals as bars, and the feature times
  (paper §4.2: the landmarks of a motion are times) as draggable markers, numbered;
* the *warp*: the time warp from this clip to the other (the matched time of the other
  clip against this clip's time), with the identity dashed.

A marker cannot pass its neighbours (features keep their order, or the landmark pairs
would cross) nor leave the clip. When a drag ends the widget emits
``sigFeatureTimesEdited(clip, old_times, new_times)``; the owner makes it undoable, e.g. by
pushing a :class:`FeatureTimesCommand` built from the :class:`FeatureTimesEdit` value.
Clicking either row seeks the attached :class:`~morph_app.gui.motion.playhead.Playhead`.

Signals
-------
sigFeatureTimesEdited(str, object, object)
    Clip name, the (K,) feature times before and after a drag, seconds.
sigSeekRequested(float)
    A row was clicked at this time of the clip, seconds.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QSize, Qt, Signal
from PySide6.QtGui import QUndoCommand
from PySide6.QtWidgets import QVBoxLayout, QWidget

from ...core.errors import InputError
from ...model.motion.views import Contact, contact_intervals
from ..common.style import configure_pyqtgraph, pen, qcolor
from .playhead import Playhead, TimeMap

__all__ = [
    "foot_color", "FeatureTimesEdit", "FeatureTimesCommand",
    "MotionTimeline",
]

_FOOT_COLORS = {"L": (0.12, 0.47, 0.71, 1.0), "R": (1.0, 0.50, 0.05, 1.0)}
_OTHER_FOOT = (0.45, 0.45, 0.45, 1.0)
_FEATURE_COLOR = (0.80, 0.12, 0.12, 1.0)
_PLAYHEAD_COLOR = (0.0, 0.60, 0.0, 1.0)
_WARP_COLOR = (0.16, 0.44, 0.80, 1.0)
_AXIS_WIDTH = 48  # px
_LANE_HEIGHT = 0.7  # of a lane's unit height: a gap keeps the feet apart


def foot_color(foot: str) -> tuple[float, float, float, float]:
    """RGBA of a foot: left blue, right orange (as in the paper's figures), else grey."""
    key = foot[:1].upper() if foot else ""
    return _FOOT_COLORS.get(key, _OTHER_FOOT)


def _times(values, name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float).reshape(-1)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite numbers")
    return arr


@dataclass(frozen=True, eq=False)
class FeatureTimesEdit:
    """Feature times of one clip moved: the value an undo command stores.

    Attributes
    ----------
    clip : str
    old, new : (K,) arrays
        Feature times before and after, seconds.
    """

    clip: str
    old: np.ndarray
    new: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "old", _times(self.old, "feature times"))
        object.__setattr__(self, "new", _times(self.new, "feature times"))

    @property
    def text(self) -> str:
        """Undo-menu text naming the feature(s) that moved (numbered from 1)."""
        if len(self.old) != len(self.new):
            return f"change the features of clip {self.clip}"
        moved = np.flatnonzero(self.old != self.new) + 1
        which = ", ".join(str(k) for k in moved) or "none"
        return f"move feature {which} of clip {self.clip}"

    def inverse(self) -> FeatureTimesEdit:
        return FeatureTimesEdit(self.clip, self.new, self.old)


class FeatureTimesCommand(QUndoCommand):
    """Undoable feature-time edit: ``apply(clip, times)`` sets a clip's feature times."""

    def __init__(self, edit: FeatureTimesEdit, apply: Callable[[str, np.ndarray], None]):
        super().__init__(edit.text)
        self.edit = edit
        self._apply = apply

    def redo(self) -> None:
        self._apply(self.edit.clip, self.edit.new)

    def undo(self) -> None:
        self._apply(self.edit.clip, self.edit.old)


class MotionTimeline(QWidget):
    """Contacts, feature markers, time warp and playhead of one clip (see module doc).

    Parameters
    ----------
    clip : str
        The clip's name, e.g. ``"A"``; named in signals and labels.
    n_frames : int
    fps : float
        Frames per second.
    """

    sigFeatureTimesEdited = Signal(str, object, object)
    sigSeekRequested = Signal(float)

    def __init__(self, clip: str, n_frames: int = 1, fps: float = 30.0, parent=None):
        super().__init__(parent)
        configure_pyqtgraph()
        self.clip = str(clip)
        self.n_frames, self.fps = 1, 30.0
        self._times = np.zeros(0)
        self._contacts: list[Contact] = []
        self._feet: list[str] = []
        self.markers: list[pg.InfiniteLine] = []
        self._warp_marks: list[pg.InfiniteLine] = []
        self._playhead: Playhead | None = None
        self._time_map: TimeMap | None = None

        self.graphics = pg.GraphicsLayoutWidget()
        self.graphics.setBackground("w")
        self.track = self.graphics.addPlot(row=0, col=0)
        self.warp_plot = self.graphics.addPlot(row=1, col=0)
        self.warp_plot.setXLink(self.track)
        self.graphics.ci.layout.setRowStretchFactor(0, 3)
        self.graphics.ci.layout.setRowStretchFactor(1, 2)
        for plot in (self.track, self.warp_plot):
            plot.setMenuEnabled(False)
            plot.hideButtons()
            plot.setMouseEnabled(x=False, y=False)
            for name in ("left", "bottom"):
                plot.getAxis(name).enableAutoSIPrefix(False)
            plot.getAxis("left").setWidth(_AXIS_WIDTH)  # same width: the time axes line up
        self.track.showGrid(x=True, alpha=0.15)
        self.warp_plot.showGrid(x=True, y=True, alpha=0.15)
        self.track.getAxis("bottom").setStyle(showValues=False)
        self.track.setTitle(f"clip {self.clip}: contacts and features", size="9pt")
        self.warp_plot.setLabel("bottom", f"time of clip {self.clip} (s)")
        self.bars: dict[str, pg.BarGraphItem] = {}
        self.warp_curve = self.warp_plot.plot([], [], pen=pen(_WARP_COLOR, 2.0))
        self.identity = self.warp_plot.plot([], [], pen=pen((0.5, 0.5, 0.5, 1.0), 1.0,
                                                            dash=True))
        self.playhead_line = pg.InfiniteLine(angle=90, movable=False, pen=pen(_PLAYHEAD_COLOR, 2.0))
        self.warp_cursor = pg.InfiniteLine(angle=90, movable=False,
                                           pen=pen(_PLAYHEAD_COLOR, 1.5))
        self.track.addItem(self.playhead_line)
        self.warp_plot.addItem(self.warp_cursor)
        self.track.scene().sigMouseClicked.connect(self._on_scene_click)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.graphics)
        self.set_clip(n_frames, fps)

    def sizeHint(self) -> QSize:  # Qt override
        return QSize(640, 190)  # a strip under the views, not a panel of its own

    def minimumSizeHint(self) -> QSize:  # Qt override
        return QSize(240, 120)

    # -- data --------------------------------------------------------------------------
    @property
    def duration(self) -> float:
        """Seconds from the first frame to the last."""
        return (self.n_frames - 1) / self.fps

    @property
    def feature_times(self) -> np.ndarray:
        """(K,) feature times, seconds, increasing (a copy)."""
        return self._times.copy()

    @property
    def contacts(self) -> list[Contact]:
        return list(self._contacts)

    def set_clip(self, n_frames: int, fps: float) -> None:
        """A new clip length; contacts, features and warp are cleared."""
        if int(n_frames) != n_frames or n_frames < 1:
            raise InputError(f"a clip needs a whole number >= 1 of frames, got {n_frames}")
        if not (np.isfinite(fps) and fps > 0):
            raise InputError(f"fps must be > 0, got {fps}")
        self.n_frames, self.fps = int(n_frames), float(fps)
        for plot in (self.track, self.warp_plot):
            plot.setXRange(0.0, max(self.duration, 1.0 / self.fps), padding=0.02)
        self.set_contacts([])
        self.set_feature_times([])
        self.set_warp([], [])
        self.show_time(0.0)

    def set_contacts(self, contacts: Sequence) -> None:
        """Contact bars from ``(start_frame, end_frame, foot_name)`` triples (inclusive)."""
        self._contacts = contact_intervals(contacts, self.n_frames)
        feet = sorted({c.foot for c in self._contacts})
        if feet != self._feet:  # lanes change: rebuild the bar items and the lane ticks
            for item in self.bars.values():
                self.track.removeItem(item)
            self.bars = {}
            for lane, foot in enumerate(feet):
                c = foot_color(foot)
                bar = pg.BarGraphItem(x0=[0.0], width=[0.0], y0=lane + (1 - _LANE_HEIGHT) / 2,
                                      height=_LANE_HEIGHT, brush=qcolor(c, 0.75),
                                      pen=pg.mkPen(qcolor(c)))
                self.track.addItem(bar)
                self.bars[foot] = bar
            self._feet = feet
            self.track.getAxis("left").setTicks([[(k + 0.5, f) for k, f in enumerate(feet)]])
            self.track.setYRange(0.0, max(len(feet), 1), padding=0.05)
        half = 0.5 / self.fps  # a frame's bar is centred on its time
        for foot, bar in self.bars.items():
            mine = [c for c in self._contacts if c.foot == foot]
            x0 = np.array([c.start / self.fps - half for c in mine])
            width = np.array([(c.end - c.start + 1) / self.fps for c in mine])
            bar.setOpts(x0=x0, width=width)

    def set_feature_times(self, times) -> None:
        """Place the markers (reusing the line items when the count stays)."""
        t = np.sort(_times(times, "feature times"))
        if len(t) and (t[0] < 0.0 or t[-1] > self.duration + 1e-9):
            raise InputError(f"feature times must lie in the clip, 0..{self.duration:.3f} s")
        while len(self.markers) > len(t):
            self.track.removeItem(self.markers.pop())
            self.warp_plot.removeItem(self._warp_marks.pop())
        while len(self.markers) < len(t):
            self._add_marker()
        self._times = t
        for k, (line, mark) in enumerate(zip(self.markers, self._warp_marks, strict=True)):
            line.setBounds((None, None))  # free first, or the old bounds clamp the new value
            line.setValue(t[k])
            mark.setValue(t[k])
        self._update_bounds()

    def set_warp(self, own_times, other_times, other: str = "") -> None:
        """The time warp as a curve: ``other_times[i]`` of the other clip matches
        ``own_times[i]`` of this one. (N,) arrays, seconds; empty to clear."""
        x = _times(own_times, "warp times")
        y = _times(other_times, "warp times")
        if len(x) != len(y):
            raise InputError(f"a warp needs as many times of each clip, got {len(x)} and "
                             f"{len(y)}")
        self.warp_curve.setData(x, y)
        if len(x):
            span = [0.0, max(self.duration, float(x[-1]))]
            self.identity.setData(span, span)
            self.warp_plot.setYRange(min(0.0, float(y.min())), float(y.max()), padding=0.05)
        else:
            self.identity.setData([], [])
        name = f"clip {other}" if other else "other clip"
        self.warp_plot.setLabel("left", f"{name} (s)")

    # -- playhead ------------------------------------------------------------------------
    def attach_playhead(self, playhead: Playhead | None, time_map: TimeMap | None = None
                        ) -> None:
        """Follow ``playhead``; ``time_map`` turns its time into this clip's (identity by
        default). Clicking a row then seeks it."""
        if self._playhead is not None:
            self._playhead.sigTimeChanged.disconnect(self._on_playhead_time)
        self._playhead, self._time_map = playhead, time_map
        if playhead is not None:
            playhead.sigTimeChanged.connect(self._on_playhead_time)
            self._on_playhead_time(playhead.time)

    def show_time(self, time: float) -> None:
        """Put the cursor at ``time`` seconds of this clip."""
        self.playhead_line.setValue(float(time))
        self.warp_cursor.setValue(float(time))

    def move_feature(self, index: int, time: float) -> None:
        """Move feature ``index`` as a drag would: kept between its neighbours and in the
        clip, and reported by ``sigFeatureTimesEdited``."""
        if not 0 <= index < len(self.markers):
            raise InputError(f"no feature {index} on clip {self.clip} "
                             f"(it has {len(self.markers)})")
        self.markers[index].setValue(float(time))  # setValue honours the bounds
        self._on_drag_finished()

    # -- internals -------------------------------------------------------------------------
    def _add_marker(self) -> None:
        k = len(self.markers)
        line = pg.InfiniteLine(pos=0.0, angle=90, movable=True, pen=pen(_FEATURE_COLOR, 2.0),
                               hoverPen=pen((1.0, 0.35, 0.35, 1.0), 3.0),
                               label=str(k + 1), labelOpts={"position": 0.92,
                                                            "color": (200, 30, 30)})
        line.setToolTip(f"feature {k + 1} of clip {self.clip}: drag to move")
        line.sigPositionChanged.connect(self._on_marker_moved)
        line.sigPositionChangeFinished.connect(self._on_drag_finished)
        mark = pg.InfiniteLine(pos=0.0, angle=90, movable=False,
                               pen=pen(_FEATURE_COLOR, 1.0, alpha=0.5))
        self.track.addItem(line)
        self.warp_plot.addItem(mark)
        self.markers.append(line)
        self._warp_marks.append(mark)

    def _update_bounds(self) -> None:
        """Each marker stays a frame away from its neighbours and inside the clip."""
        gap = 1.0 / self.fps
        t = self._times
        for k, line in enumerate(self.markers):
            lo = t[k - 1] + gap if k > 0 else 0.0
            hi = t[k + 1] - gap if k + 1 < len(t) else self.duration
            # features set closer than a frame apart stay where they were put
            line.setBounds((min(lo, t[k]), max(hi, t[k])))

    def _on_marker_moved(self, line) -> None:
        k = self.markers.index(line) if line in self.markers else -1
        if k >= 0:
            self._warp_marks[k].setValue(line.value())

    def _on_drag_finished(self, _line=None) -> None:
        new = np.array([float(m.value()) for m in self.markers])
        old = self._times
        if len(new) == len(old) and np.array_equal(new, old):
            return
        self._times = new
        self._update_bounds()
        self.sigFeatureTimesEdited.emit(self.clip, old.copy(), new.copy())

    def _on_playhead_time(self, time: float) -> None:
        local = time if self._time_map is None else self._time_map(time)
        self.show_time(local)

    def _on_scene_click(self, ev) -> None:
        if ev.button() != Qt.MouseButton.LeftButton or ev.isAccepted():
            return  # an item took it
        plots = [p for p in (self.track, self.warp_plot)
                 if p.getViewBox().sceneBoundingRect().contains(ev.scenePos())]
        if not plots:
            return  # on an axis or a title
        x = float(plots[0].getViewBox().mapSceneToView(ev.scenePos()).x())
        x = min(max(x, 0.0), self.duration)
        self.sigSeekRequested.emit(x)
        if self._playhead is not None:
            shared = x if self._time_map is None else self._time_map.inverse(x)
            self._playhead.seek(shared)
