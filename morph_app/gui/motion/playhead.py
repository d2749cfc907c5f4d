"""One playhead shared by every Motion view: a time, play/pause, loop and speed.

:class:`PlayheadBar` is its row of controls (play, scrub, time, loop, speed).

The rules live in the Qt-free :class:`PlayheadState` (a frozen value: each step returns a
new state), so they are tested without Qt; :class:`Playhead` is the thin ``QObject`` that
holds one state, advances it from a ``QTimer`` by the wall-clock time that really passed
and emits a signal per field that changed (napari's habit: an event per field).

A view shows its own clip at the playhead's time through a :class:`TimeMap` (identity by
default; a time warp maps the shared time onto clip B's time) and
:func:`~morph_app.model.motion.views.frame_at`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from PySide6.QtCore import QElapsedTimer, QObject, Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QHBoxLayout,
    QLabel,
    QSlider,
    QToolButton,
    QWidget,
)

from ...core.errors import InputError

__all__ = ["PlayheadState", "Playhead", "PlayheadBar", "TimeMap", "MIN_SPEED",
           "MAX_SPEED", "SPEEDS"]

MIN_SPEED = 0.05  # slower than 1/20 looks frozen
MAX_SPEED = 8.0   # faster skips most frames of a 30 fps clip at 60 Hz ticks
TICK_MS = 16      # about one tick per screen refresh
SPEEDS = (0.25, 0.5, 1.0, 1.5, 2.0, 4.0)  # the speed menu of PlayheadBar
_SCRUB_STEPS = 1000  # slider resolution over the duration


def _check_speed(speed: float) -> float:
    speed = float(speed)
    if not MIN_SPEED <= speed <= MAX_SPEED:  # also rejects NaN
        raise InputError(f"playback speed must be between {MIN_SPEED} and {MAX_SPEED}, "
                         f"got {speed:g}")
    return speed


def _check_duration(duration: float) -> float:
    duration = float(duration)
    if not (np.isfinite(duration) and duration >= 0.0):
        raise InputError(f"a playhead's duration must be a finite number >= 0, got {duration}")
    return duration


@dataclass(frozen=True)
class PlayheadState:
    """Where playback stands; every method returns a new state.

    Parameters
    ----------
    duration : float
        Length of what is played, seconds (the playhead runs over ``[0, duration]``).
    time : float
        Current time, seconds, in ``[0, duration]``.
    speed : float
        Playback rate (1 = real time), in ``[MIN_SPEED, MAX_SPEED]``.
    loop : bool
        Whether playing past the end starts again from 0 (else it stops at the end).
    playing : bool

    Examples
    --------
    >>> s = PlayheadState(duration=2.0, loop=True).play()
    >>> round(s.advance(2.5).time, 6)
    0.5
    >>> PlayheadState(duration=2.0, loop=False).play().advance(3.0).playing
    False
    """

    duration: float = 0.0
    time: float = 0.0
    speed: float = 1.0
    loop: bool = True
    playing: bool = False

    def __post_init__(self):
        d = _check_duration(self.duration)
        object.__setattr__(self, "duration", d)
        object.__setattr__(self, "speed", _check_speed(self.speed))
        t = float(self.time)
        if not np.isfinite(t):
            raise InputError(f"playhead time must be finite, got {t}")
        object.__setattr__(self, "time", min(max(t, 0.0), d))

    @property
    def at_end(self) -> bool:
        return self.time >= self.duration

    def advance(self, wall_seconds: float) -> PlayheadState:
        """The state ``wall_seconds`` of real time later (unchanged when paused).

        Time moves by ``speed * wall_seconds``. Past the end it wraps to the start when
        looping (``time mod duration``, so a long tick lands where real playback would),
        otherwise it stops at the end and playback pauses.
        """
        if not self.playing:
            return self
        if wall_seconds < 0:
            raise InputError(f"cannot advance a playhead by negative time {wall_seconds}")
        if self.duration == 0.0:  # nothing to play
            return replace(self, playing=False)
        t = self.time + self.speed * float(wall_seconds)
        if t < self.duration:
            return replace(self, time=t)
        if self.loop:
            return replace(self, time=float(np.fmod(t, self.duration)))
        return replace(self, time=self.duration, playing=False)

    def play(self) -> PlayheadState:
        """Start playing; from the start again when stopped at the end."""
        return replace(self, playing=True, time=0.0 if self.at_end else self.time)

    def pause(self) -> PlayheadState:
        return replace(self, playing=False)

    def seek(self, time: float) -> PlayheadState:
        """Jump to ``time`` (clamped to ``[0, duration]``)."""
        return replace(self, time=time)

    def with_speed(self, speed: float) -> PlayheadState:
        return replace(self, speed=speed)

    def with_loop(self, loop: bool) -> PlayheadState:
        return replace(self, loop=bool(loop))

    def with_duration(self, duration: float) -> PlayheadState:
        """A new length; the time is clamped into it."""
        return replace(self, duration=duration)


@dataclass(frozen=True, eq=False)
class TimeMap:
    """A monotone map from the playhead's time to one clip's time (piecewise linear).

    Parameters
    ----------
    shared : (N,) array
        Playhead times, strictly increasing.
    local : (N,) array
        The clip's time at each of them, non-decreasing. Outside ``shared`` the map is
        constant (the first or last value).
    period : float, optional
        For a loop: ``local`` runs on unwrapped (a cyclic alignment's warp may pass the
        loop's end) and the clip's time is taken modulo ``period`` seconds.
    """

    shared: np.ndarray
    local: np.ndarray
    period: float | None = None

    def __post_init__(self):
        s = np.asarray(self.shared, dtype=float).reshape(-1)
        v = np.asarray(self.local, dtype=float).reshape(-1)
        if len(s) != len(v) or len(s) < 2:
            raise InputError("a time map needs two arrays of the same length >= 2, got "
                             f"{len(s)} and {len(v)}")
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(v))):
            raise InputError("a time map's times must be finite")
        if np.any(np.diff(s) <= 0) or np.any(np.diff(v) < 0):
            raise InputError("a time map must be increasing (a time warp never runs back)")
        object.__setattr__(self, "shared", s)
        object.__setattr__(self, "local", v)
        if self.period is not None:
            p = float(self.period)
            if not (np.isfinite(p) and p > 0):
                raise InputError(f"a loop's period must be > 0 s, got {self.period}")
            object.__setattr__(self, "period", p)

    @classmethod
    def identity(cls, duration: float) -> TimeMap:
        d = max(_check_duration(duration), 1e-9)
        return cls(np.array([0.0, d]), np.array([0.0, d]))

    @classmethod
    def from_warp(cls, times_a, times_b) -> TimeMap:
        """Play clip B in clip A's time: the warp's samples ``(times_a, times_b)``."""
        return cls(times_a, times_b)

    def __call__(self, time):
        """Clip time(s) at playhead time(s) ``time`` (float or array)."""
        out = np.interp(time, self.shared, self.local)
        if self.period is not None:
            out = np.mod(out, self.period)
        return float(out) if np.ndim(out) == 0 else out

    def inverse(self, local_time: float) -> float:
        """The first playhead time at which the clip reaches ``local_time`` (for seeking
        from a clip's timeline); clamped to the map's range (for a loop: the first lap
        that reaches it)."""
        v = float(local_time)
        if self.period is not None:  # the lap at or after the map's start
            v = self.local[0] + np.mod(v - self.local[0], self.period)
        v = np.clip(v, self.local[0], self.local[-1])
        k = int(np.searchsorted(self.local, v, side="left"))
        if k == 0:
            return float(self.shared[0])
        v0, v1 = self.local[k - 1], self.local[k]
        frac = (v - v0) / (v1 - v0)  # v1 > v0: searchsorted skipped the flat runs below v
        return float(self.shared[k - 1] + frac * (self.shared[k] - self.shared[k - 1]))


class Playhead(QObject):
    """The shared playhead: a :class:`PlayheadState` advanced by a ``QTimer``.

    Each tick advances by the wall-clock time measured since the last one, so the speed
    holds however late the timer fires.

    Signals
    -------
    sigTimeChanged(float)
        The time moved (seek or playback), seconds.
    sigPlayingChanged(bool)
    sigSpeedChanged(float)
    sigLoopChanged(bool)
    sigDurationChanged(float)
    """

    sigTimeChanged = Signal(float)
    sigPlayingChanged = Signal(bool)
    sigSpeedChanged = Signal(float)
    sigLoopChanged = Signal(bool)
    sigDurationChanged = Signal(float)

    def __init__(self, duration: float = 0.0, parent: QObject | None = None):
        super().__init__(parent)
        self._state = PlayheadState(duration=duration)
        self.timer = QTimer(self)
        self.timer.setInterval(TICK_MS)
        self.timer.timeout.connect(self._on_tick)
        self._clock = QElapsedTimer()

    # -- reading -------------------------------------------------------------------------
    @property
    def state(self) -> PlayheadState:
        return self._state

    @property
    def time(self) -> float:
        return self._state.time

    @property
    def playing(self) -> bool:
        return self._state.playing

    @property
    def speed(self) -> float:
        return self._state.speed

    @property
    def loop(self) -> bool:
        return self._state.loop

    @property
    def duration(self) -> float:
        return self._state.duration

    # -- writing -------------------------------------------------------------------------
    def play(self) -> None:
        self._set(self._state.play())

    def pause(self) -> None:
        self._set(self._state.pause())

    def toggle(self) -> None:
        if self.playing:
            self.pause()
        else:
            self.play()

    def seek(self, time: float) -> None:
        self._set(self._state.seek(time))

    def set_speed(self, speed: float) -> None:
        self._set(self._state.with_speed(speed))

    def set_loop(self, loop: bool) -> None:
        self._set(self._state.with_loop(loop))

    def set_duration(self, duration: float) -> None:
        self._set(self._state.with_duration(duration))

    def tick(self, wall_seconds: float) -> None:
        """Advance by ``wall_seconds`` of real time (what the timer does; tests call it)."""
        self._set(self._state.advance(wall_seconds))

    # -- internals -----------------------------------------------------------------------
    def _on_tick(self) -> None:
        elapsed = self._clock.restart() / 1000.0
        self.tick(elapsed)

    def _set(self, new: PlayheadState) -> None:
        old, self._state = self._state, new
        if new.playing and not self.timer.isActive():
            self._clock.start()
            self.timer.start()
        elif not new.playing and self.timer.isActive():
            self.timer.stop()
        if new.duration != old.duration:
            self.sigDurationChanged.emit(new.duration)
        if new.speed != old.speed:
            self.sigSpeedChanged.emit(new.speed)
        if new.loop != old.loop:
            self.sigLoopChanged.emit(new.loop)
        if new.time != old.time:
            self.sigTimeChanged.emit(new.time)
        if new.playing != old.playing:
            self.sigPlayingChanged.emit(new.playing)


class PlayheadBar(QWidget):
    """Play/pause, a scrub slider, the time, loop and speed, bound both ways to a
    :class:`Playhead` (the playhead's signals update the controls; the controls call its
    setters)."""

    def __init__(self, playhead: Playhead, parent=None):
        super().__init__(parent)
        self.playhead = playhead
        self.play_button = QToolButton()
        self.play_button.setCheckable(True)
        self.play_button.setToolTip("play / pause")
        self.play_button.toggled.connect(self._on_play_toggled)
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setRange(0, _SCRUB_STEPS)
        self.slider.valueChanged.connect(self._on_slider)
        self.time_label = QLabel()
        self.loop_box = QCheckBox("loop")
        self.loop_box.toggled.connect(playhead.set_loop)
        self.speed_box = QComboBox()
        for v in SPEEDS:
            self.speed_box.addItem(f"{v:g}×", v)
        self.speed_box.setToolTip("playback speed")
        self.speed_box.currentIndexChanged.connect(
            lambda i: playhead.set_speed(self.speed_box.itemData(i)))
        lay = QHBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        for w in (self.play_button, self.slider, self.time_label, self.loop_box,
                  self.speed_box):
            lay.addWidget(w)
        lay.setStretch(1, 1)
        playhead.sigTimeChanged.connect(self._on_time)
        playhead.sigDurationChanged.connect(self._on_time)
        playhead.sigPlayingChanged.connect(self._on_playing)
        playhead.sigLoopChanged.connect(self._on_loop)
        playhead.sigSpeedChanged.connect(self._on_speed)
        self._on_time()
        self._on_playing(playhead.playing)
        self._on_loop(playhead.loop)
        self._on_speed(playhead.speed)

    # -- playhead -> controls ------------------------------------------------------------
    def _on_time(self, _value=None) -> None:
        ph = self.playhead
        self.time_label.setText(f"{ph.time:.2f} / {ph.duration:.2f} s")
        frac = ph.time / ph.duration if ph.duration > 0 else 0.0
        self.slider.blockSignals(True)  # showing the time is no request to seek
        self.slider.setValue(int(round(frac * _SCRUB_STEPS)))
        self.slider.blockSignals(False)

    def _on_playing(self, on: bool) -> None:
        self.play_button.blockSignals(True)
        self.play_button.setChecked(on)
        self.play_button.blockSignals(False)
        self.play_button.setText("Pause" if on else "Play")

    def _on_loop(self, on: bool) -> None:
        self.loop_box.blockSignals(True)
        self.loop_box.setChecked(on)
        self.loop_box.blockSignals(False)

    def _on_speed(self, speed: float) -> None:
        i = self.speed_box.findData(speed)
        if i < 0:  # a speed set elsewhere that the menu lacks: list it
            self.speed_box.blockSignals(True)
            self.speed_box.addItem(f"{speed:g}×", speed)
            self.speed_box.blockSignals(False)
            i = self.speed_box.count() - 1
        self.speed_box.blockSignals(True)
        self.speed_box.setCurrentIndex(i)
        self.speed_box.blockSignals(False)

    # -- controls -> playhead ------------------------------------------------------------
    def _on_play_toggled(self, on: bool) -> None:
        if on:
            self.playhead.play()
        else:
            self.playhead.pause()

    def _on_slider(self, value: int) -> None:
        self.playhead.seek(value / _SCRUB_STEPS * self.playhead.duration)
