"""The morph's timing in the app: project keys, eased frames and the playback clock.

:class:`~morph_app.animation.timing.Timing` (easing plus held frames) is a document field; this
module keeps the app's side of it Qt-free:

- :func:`timing_to_settings` / :func:`timing_from_settings`: the timing as JSON scalars
  under a project's ``settings`` (the project format keeps scalars there: a custom curve's
  control points travel as text, as the unmatched pairs do).
- :func:`eased_frames`: the exported frames, drawn at the schedule's eased times.
- :class:`PlaybackClock`: what playback shows after a given wall time, with the easing and
  the holds (a hold of ``K`` frames lasts ``K / PLAYBACK_FPS`` seconds at 1×).
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from ...animation.timing import Easing, EasingCurve, FrameSchedule, Timing
from ...core.errors import InputError
from ...core.options import choose
from .anchor import Anchor, anchor_frames

__all__ = [
    "TIMING_KEYS", "PLAYBACK_FPS", "MORPH_SECONDS", "Loop", "PlaybackStep", "PlaybackClock",
    "timing_to_settings", "timing_from_settings", "points_to_text", "points_from_text",
    "eased_frames", "inverse_easing", "timing_words",
]

# settings keys of a project file; none of them is a SolveOptions name
EASING_KEY, POINTS_KEY, HOLD_START_KEY, HOLD_END_KEY = (
    "easing", "easing_points", "hold_start", "hold_end")
TIMING_KEYS = (EASING_KEY, POINTS_KEY, HOLD_START_KEY, HOLD_END_KEY)
# playback: 1× plays the morph in this many seconds; holds count frames at this rate
MORPH_SECONDS = 2.0
PLAYBACK_FPS = 25.0
# the dense path an anchored eased export is interpolated from (see eased_frames)
_DENSE_FRAMES = 401


def points_to_text(points) -> str:
    """``((0, 0), (0.5, 0.2), (1, 1))`` → ``"0.5:0.2"`` (the fixed ends are left out)."""
    inner = [(x, y) for x, y in points if 0.0 < x < 1.0]
    return ",".join(f"{x:.6g}:{y:.6g}" for x, y in inner)


def points_from_text(text: str) -> tuple[tuple[float, float], ...]:
    """The inverse of :func:`points_to_text`; a malformed text is an InputError."""
    if not isinstance(text, str):
        raise InputError(f"project settings: {POINTS_KEY} must be text such as "
                         f"\"0.5:0.2,0.8:0.9\", got {text!r}")
    out = []
    for part in filter(None, (p.strip() for p in text.split(","))):
        try:
            x, y = (float(v) for v in part.split(":"))
        except ValueError:
            raise InputError(f"project settings: {POINTS_KEY} holds {part!r}, which is not "
                             "an x:y pair of numbers") from None
        out.append((x, y))
    return tuple(out)


def timing_to_settings(timing: Timing) -> dict:
    """A project's ``settings`` entries for ``timing`` (JSON scalars only)."""
    out = {EASING_KEY: timing.easing.kind.value, HOLD_START_KEY: timing.hold_start,
           HOLD_END_KEY: timing.hold_end}
    if timing.easing.kind is Easing.CUSTOM:
        out[POINTS_KEY] = points_to_text(timing.easing.points)
    return out


def timing_from_settings(settings: dict | None) -> Timing:
    """The timing stored in a project's ``settings``; missing keys take the defaults.

    Raises
    ------
    InputError
        A bad easing name, control points or hold count (the core's own message).
    """
    s = dict(settings or {})
    kind = s.get(EASING_KEY) or Easing.LINEAR.value
    try:
        points = points_from_text(s.get(POINTS_KEY) or "") if kind == Easing.CUSTOM else ()
        easing = EasingCurve(choose(Easing, kind, "easing"), points)
        return Timing(easing=easing, hold_start=s.get(HOLD_START_KEY) or 0,
                      hold_end=s.get(HOLD_END_KEY) or 0)
    except InputError as exc:
        msg = str(exc)
        raise InputError(msg if msg.startswith("project settings") else
                         f"project settings: {msg}") from None


def timing_words(timing: Timing) -> str:
    """A short description ("ease-in-out, hold 3 + 5 frames")."""
    words = timing.easing.kind.value
    if timing.hold_start or timing.hold_end:
        words += f", hold {timing.hold_start} + {timing.hold_end} frames"
    return words


def inverse_easing(easing: EasingCurve, t: float, tol: float = 1e-9) -> float:
    """The smallest clock time ``u`` with ``easing(u) ≥ t`` (bisection: ``e`` is monotone)."""
    t = min(max(float(t), 0.0), 1.0)
    lo, hi = 0.0, 1.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if easing(mid) < t:
            lo = mid
        else:
            hi = mid
    return hi


def eased_frames(result, schedule: FrameSchedule, anchor: Anchor = Anchor.CENTROID,
                 closed: bool = False) -> np.ndarray:
    """The frames an export shows: the geodesic at the schedule's eased times.

    Parameters
    ----------
    result : MatchResult
        ``path_at(times)`` draws the geodesic at any time (``geodesic.frames_at`` for an
        older result type).
    schedule : FrameSchedule
    anchor : Anchor
        Where the in-betweens sit (:func:`~morph_app.model.curves.anchor.anchor_frames`).
    closed : bool

    Returns
    -------
    (F, n, d) array
        Frame ``f`` is the geodesic at ``schedule.t[f]``, placed by ``anchor``.
    """
    t = np.asarray(schedule.t, dtype=float)
    draw = getattr(result, "path_at", None) or result.geodesic.frames_at
    frames = np.asarray(draw(t), dtype=float)
    anchor = Anchor(anchor)
    if anchor is Anchor.CENTROID:
        return frames
    if "times" in inspect.signature(anchor_frames).parameters:
        return anchor_frames(frames, anchor, closed, times=t)
    # anchor_frames assumes uniform times: anchor a dense uniform path and interpolate it
    dense = anchor_frames(draw(np.linspace(0.0, 1.0, _DENSE_FRAMES)), anchor, closed)
    x = t * (_DENSE_FRAMES - 1)
    i = np.minimum(np.floor(x).astype(int), _DENSE_FRAMES - 2)
    w = (x - i)[:, None, None]
    return (1.0 - w) * dense[i] + w * dense[i + 1]


class Loop(IntEnum):
    """What playback does at the end (the morph view's loop box, in its order)."""

    ONCE = 0
    LOOP = 1
    PINGPONG = 2


@dataclass(frozen=True)
class PlaybackStep:
    """What :meth:`PlaybackClock.advance` returns.

    Attributes
    ----------
    t : float
        The eased geodesic time to show.
    clock : float
        The uneased morph time ``u`` in [0, 1].
    stopped : bool
        Playback reached the end in ``Loop.ONCE`` mode.
    """

    t: float
    clock: float
    stopped: bool


class PlaybackClock:
    """Playback's position in one cycle: start hold, eased morph, end hold.

    The position runs over ``[0, duration]`` seconds (at 1×): ``hold_start / PLAYBACK_FPS``
    on the source, ``MORPH_SECONDS`` of morph, ``hold_end / PLAYBACK_FPS`` on the target.
    Within the morph the clock time ``u`` is uniform and the geodesic time is ``e(u)``.
    """

    def __init__(self, timing: Timing | None = None):
        self.timing = timing or Timing()
        self.position = 0.0
        self.direction = 1.0

    @property
    def hold_start_s(self) -> float:
        return self.timing.hold_start / PLAYBACK_FPS

    @property
    def hold_end_s(self) -> float:
        return self.timing.hold_end / PLAYBACK_FPS

    @property
    def duration(self) -> float:
        """Seconds of one pass at 1× (holds included)."""
        return self.hold_start_s + MORPH_SECONDS + self.hold_end_s

    def set_timing(self, timing: Timing) -> None:
        """New timing; the shown time stays where it is."""
        t = self.time_at(self.position)
        self.timing = timing
        self.seek(t)

    def clock_at(self, position: float) -> float:
        """The uneased morph time ``u`` at ``position`` seconds."""
        u = (position - self.hold_start_s) / MORPH_SECONDS
        return min(max(u, 0.0), 1.0)

    def time_at(self, position: float) -> float:
        """The eased geodesic time at ``position`` seconds."""
        return float(self.timing.easing(self.clock_at(position)))

    def seek(self, t: float) -> None:
        """Put the position where the geodesic time ``t`` is shown (a slider drag)."""
        t = min(max(float(t), 0.0), 1.0)
        if t <= 0.0:
            self.position = 0.0
        elif t >= 1.0:
            self.position = self.duration
        else:
            u = inverse_easing(self.timing.easing, t)
            self.position = self.hold_start_s + u * MORPH_SECONDS

    def at_end(self) -> bool:
        return self.position >= self.duration

    def advance(self, seconds: float, loop: Loop) -> PlaybackStep:
        """Move on by ``seconds`` of (speed-scaled) wall time."""
        d = self.duration
        p = self.position + self.direction * float(seconds)
        stopped = False
        if p > d or p < 0.0:
            if loop is Loop.ONCE:
                p, stopped = min(max(p, 0.0), d), True
            elif loop is Loop.LOOP:
                p = p % d if d > 0 else 0.0
            else:
                self.direction = -self.direction
                p = 2.0 * d - p if p > d else -p
                p = min(max(p, 0.0), d)
        self.position = p
        return PlaybackStep(t=self.time_at(p), clock=self.clock_at(p), stopped=stopped)
