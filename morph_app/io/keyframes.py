"""The keyframe timeline shared by the web animation exports (Lottie and animated SVG).

An export of ``K`` frames plays them one frame period apart: frame ``f`` at ``f / fps``
seconds, the target then lingering ``round(hold_end_s · fps)`` periods more, and with
ping-pong the frames running back to the source, which lingers as long, so a looping player
turns seamlessly. Without ping-pong the last frame is shown for one period, as in the GIF
(``F`` frames last ``F / fps`` seconds). Every frame is a keyframe, except inside a hold:
a run of copies of one shape (frames with equal ``t``: the timing's held frames, the
lingering) is one keyframe where the hold starts and one where it ends.

Between two keyframes a player interpolates the vertices linearly; *when* it gets there is
a cubic Bézier timing function (Lottie's ``i``/``o`` handles, SVG's ``keySplines``). The
frames of an eased export sample the geodesic at eased times ``t_f``, so the timing
function of each interval continues the easing between its two frames. With ``d_f`` the
slope ``dt/df`` at frame ``f``, by finite differences within each run of frames that moves
(exact for the standard easings, all cubics), the interval ``f → f + 1`` starts at speed
``a = d_f / Δt`` and ends at ``b = d_{f+1} / Δt`` (in units of the interval): the Hermite
cubic with control points ``(1/3, a/3)`` and ``(2/3, 1 − b/3)``. Linear timing gives speed
1 everywhere: the straight line. Speeds are capped at 3, the Fritsch–Carlson bound that
keeps the cubic monotone and SVG's control points in [0, 1].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError
from .sequence import check_fps

__all__ = ["KeyframeTimeline", "keyframe_timeline", "MAX_SPEED"]

MAX_SPEED = 3.0  # Fritsch–Carlson: a Hermite cubic with end speeds ≤ 3 is monotone
_LINEAR_TOL = 1e-6


@dataclass(frozen=True)
class KeyframeTimeline:
    """Which frame each keyframe shows, when, and how each interval is timed.

    Attributes
    ----------
    frame : (J,) int array
        Index into the exported frames of keyframe ``j``.
    time : (J,) int array
        When keyframe ``j`` is reached, in frame periods (``time / fps`` seconds),
        increasing from 0.
    duration : int
        The animation's length in frame periods (Lottie's out point ``op``).
    start_speed, end_speed : (J - 1,) float arrays
        Speed of interval ``j`` (keyframe ``j`` to ``j + 1``) at its two ends, in units of
        the interval: 1 and 1 is linear.
    held : (J - 1,) bool array
        Intervals between two copies of one shape (a hold: nothing moves).
    fps : float
    """

    frame: np.ndarray
    time: np.ndarray
    duration: int
    start_speed: np.ndarray
    end_speed: np.ndarray
    held: np.ndarray
    fps: float

    @property
    def linear(self) -> bool:
        """Whether every moving interval is linear (no easing to write)."""
        moving = ~self.held
        return bool(np.all(np.abs(self.start_speed[moving] - 1.0) < _LINEAR_TOL)
                    and np.all(np.abs(self.end_speed[moving] - 1.0) < _LINEAR_TOL))

    @property
    def seconds(self) -> float:
        """The animation's length in seconds."""
        return self.duration / self.fps

    def bezier_handles(self) -> np.ndarray:
        """``(J - 1, 4)``: ``x1, y1, x2, y2`` of each interval's cubic timing function.

        Held intervals get the straight line ``0 0 1 1``.
        """
        a, b = self.start_speed, self.end_speed
        out = np.stack([np.full_like(a, 1.0 / 3.0), a / 3.0,
                        np.full_like(b, 2.0 / 3.0), 1.0 - b / 3.0], axis=1)
        out[self.held] = (0.0, 0.0, 1.0, 1.0)
        return out


_ONE_SIDED = np.array([[-11.0, 18.0, -9.0, 2.0], [-2.0, -3.0, 6.0, -1.0],
                       [1.0, -6.0, 3.0, 2.0], [-2.0, 9.0, -18.0, 11.0]]) / 6.0


def _run_slopes(t: np.ndarray) -> np.ndarray:
    """``dt/df`` at frames ``0 … m`` of one monotone run ``t`` ((m + 1,) array, m ≥ 1).

    Finite differences exact for cubics (every standard easing): the five-point central
    difference inside, the derivative of the cubic through the four frames at the ends;
    runs of three or two frames use the parabola or the secant.
    """
    m = len(t) - 1
    if m == 1:
        return np.full(2, t[1] - t[0])
    if m == 2:
        return np.array([-1.5 * t[0] + 2.0 * t[1] - 0.5 * t[2], 0.5 * (t[2] - t[0]),
                         0.5 * t[0] - 2.0 * t[1] + 1.5 * t[2]])
    d = np.empty(m + 1)
    d[2:-2] = (t[:-4] - 8.0 * t[1:-3] + 8.0 * t[3:-1] - t[4:]) / 12.0
    d[:2] = _ONE_SIDED[:2] @ t[:4]
    d[-2:] = _ONE_SIDED[2:] @ t[-4:]
    return d


def _frame_slopes(times: np.ndarray) -> np.ndarray:
    """``dt/df`` at both ends of every interval ``f → f + 1``: ``(K - 1, 2)`` array.

    Slopes are taken within each run of intervals that move the same way, so a frame
    between two runs (the end of a hold) has one slope per run; held intervals get 0.
    """
    k = len(times)
    sign = np.sign(np.diff(times))
    slopes = np.zeros((k - 1, 2))
    start = 0
    while start < k - 1:
        stop = start
        while stop + 1 < k - 1 and sign[stop + 1] == sign[start]:
            stop += 1
        if sign[start] != 0:  # frames start … stop + 1 move one way
            d = _run_slopes(times[start:stop + 2])
            slopes[start:stop + 1, 0] = d[:-1]
            slopes[start:stop + 1, 1] = d[1:]
        start = stop + 1
    return slopes


def keyframe_timeline(times, *, fps: float, pingpong: bool = False,
                      hold_end_s: float = 0.0) -> KeyframeTimeline:
    """The keyframes of an export whose frame ``f`` draws the geodesic at ``times[f]``.

    Parameters
    ----------
    times : (K,) array_like
        Each exported frame's geodesic parameter ``t`` (``Timing.schedule(...).t``: eased,
        holds repeated), K ≥ 1.
    fps : float
    pingpong : bool
        Play forward then back to the source.
    hold_end_s : float
        Linger this long on the target (and, with ping-pong, on the source).

    Returns
    -------
    KeyframeTimeline
    """
    t = np.asarray(times, dtype=float).reshape(-1)
    if t.size < 1 or not np.all(np.isfinite(t)):
        raise InputError("times must be one finite path parameter per frame")
    fps = check_fps(fps)
    if not np.isfinite(hold_end_s) or hold_end_s < 0:
        raise InputError(f"hold_end_s must be >= 0, got {hold_end_s}")
    k = len(t)
    hold = int(round(float(hold_end_s) * fps))
    forward = list(range(k)) + [k - 1] * hold
    if pingpong and k > 1:
        order = forward + list(range(k - 2, -1, -1)) + [0] * hold
        duration = len(order) - 1  # ends on the source, where the loop starts again
    else:
        order = forward
        duration = len(order)  # the last keyframe is shown one period, like a GIF frame
    frame = np.array(order, dtype=int)
    slopes = _frame_slopes(t) if k > 1 else np.zeros((0, 2))
    n_int = len(frame) - 1
    start, end = np.ones(n_int), np.ones(n_int)
    held = np.zeros(n_int, dtype=bool)
    for j in range(n_int):
        a, b = int(frame[j]), int(frame[j + 1])
        lo = min(a, b)
        step = t[lo + 1] - t[lo] if a != b else 0.0
        if step == 0.0:
            held[j] = True
            continue
        at_lo, at_hi = slopes[lo] / step  # both >= 0: the run moves one way
        start[j], end[j] = (at_lo, at_hi) if b > a else (at_hi, at_lo)
    # a hold is one interval: drop the keyframes inside runs of held periods
    keep = np.ones(len(frame), dtype=bool)
    keep[1:-1] = ~(held[:-1] & held[1:])
    time = np.flatnonzero(keep)
    first = time[:-1]  # each kept interval's first period (the whole hold for a merged one)
    return KeyframeTimeline(frame=frame[keep], time=time, duration=duration,
                            start_speed=np.clip(start[first], 0.0, MAX_SPEED),
                            end_speed=np.clip(end[first], 0.0, MAX_SPEED), held=held[first],
                            fps=fps)
