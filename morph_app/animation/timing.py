"""The timing of a morph: easing of the geodesic's time, and held frames (issue 21, item 4).

An exported morph of ``n`` frames with ``hold_start`` and ``hold_end`` holds is the sequence

    source × hold_start,  path(e(u_0)), …, path(e(u_{n−1})),  target × hold_end

with ``u_k = k / (n − 1)`` uniform in clock time and ``e`` the easing, a nondecreasing map of
[0, 1] onto itself with ``e(0) = 0`` and ``e(1) = 1``; frame ``f`` is shown at ``f / fps``
seconds. The geodesic's own parameter ``t = e(u)`` is what ``frames.json`` records and what
``geodesic.frames_at(t)`` draws.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from ..core.errors import InputError
from ..core.options import check_int, check_nonnegative, choose

__all__ = ["Easing", "EasingCurve", "Timing", "FrameSchedule", "frame_schedule",
           "MAX_HOLD", "MAX_CONTROL_POINTS", "MIN_SPACING", "monotone_slopes"]

# Holds are frames of the key shapes: an hour at 25 fps is more than any cut needs.
MAX_HOLD = 90000
MAX_CONTROL_POINTS = 64
# Control points closer than this in x would make the curve a near-jump of time.
MIN_SPACING = 1e-6
# No export holds more frames than this (the io layer bounds exports much lower).
_MAX_SCHEDULE = 10**7


class Easing(StrEnum):
    LINEAR = "linear"
    EASE_IN = "ease-in"          # starts slowly: e(u) = u²
    EASE_OUT = "ease-out"        # ends slowly: e(u) = 1 − (1 − u)²
    EASE_IN_OUT = "ease-in-out"  # both: e(u) = 3u² − 2u³ (smoothstep)
    CUSTOM = "custom"            # monotone cubic through control points


def _standard(kind: Easing, u: np.ndarray) -> np.ndarray:
    if kind is Easing.LINEAR:
        return u.copy()
    if kind is Easing.EASE_IN:
        return u * u
    if kind is Easing.EASE_OUT:
        return 1.0 - (1.0 - u) ** 2
    if kind is Easing.EASE_IN_OUT:
        return u * u * (3.0 - 2.0 * u)
    raise InputError(f"{kind.value!r} easing needs control points")


def _control_points(points) -> tuple[tuple[float, float], ...]:
    """Validate custom control points: ``(x, y)`` in [0, 1]², x increasing, y nondecreasing.

    (0, 0) and (1, 1) are added when missing; an end given with another value is refused.
    """
    try:
        arr = np.array(points, dtype=float)
    except (TypeError, ValueError):
        raise InputError("easing control points must be (x, y) number pairs") from None
    if arr.size == 0:
        arr = np.zeros((0, 2))
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InputError(f"easing control points must be (x, y) pairs; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError("easing control points must be finite numbers")
    if np.any((arr < 0.0) | (arr > 1.0)):
        raise InputError("easing control points must lie in [0, 1] × [0, 1]")
    if len(arr) and arr[0, 0] == 0.0 and arr[0, 1] != 0.0:
        raise InputError(f"an easing starts at 0: the point at x = 0 has y = {arr[0, 1]:g}")
    if len(arr) and arr[-1, 0] == 1.0 and arr[-1, 1] != 1.0:
        raise InputError(f"an easing ends at 1: the point at x = 1 has y = {arr[-1, 1]:g}")
    if not len(arr) or arr[0, 0] > 0.0:
        arr = np.vstack([[0.0, 0.0], arr])
    if arr[-1, 0] < 1.0:
        arr = np.vstack([arr, [1.0, 1.0]])
    if len(arr) > MAX_CONTROL_POINTS:
        raise InputError(f"at most {MAX_CONTROL_POINTS} easing control points, got {len(arr)}")
    if np.any(np.diff(arr[:, 0]) <= 0.0):
        raise InputError("easing control points must have strictly increasing x")
    if np.any(np.diff(arr[:, 0]) < MIN_SPACING):
        raise InputError(f"easing control points must be at least {MIN_SPACING:g} apart in x")
    if np.any(np.diff(arr[:, 1]) < 0.0):
        raise InputError("easing control points must have nondecreasing y: time never runs "
                         "backwards")
    return tuple((float(x), float(y)) for x, y in arr)


def monotone_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Node slopes of the Fritsch–Carlson monotone cubic (PCHIP) through ``(x, y)``.

    Interior slopes are the weighted harmonic mean of the neighbouring secants (0 where
    they differ in sign or one is 0); the end slopes use the one-sided three-point formula,
    limited so the cubic keeps the data's monotonicity (Fritsch & Carlson 1980; the same
    choices as SciPy's ``PchipInterpolator``).

    Parameters
    ----------
    x : (K,) array
        Strictly increasing, K ≥ 2.
    y : (K,) array

    Returns
    -------
    (K,) array
    """
    h = np.diff(x)
    m = np.diff(y) / h
    if len(m) == 1:
        return np.array([m[0], m[0]])
    d = np.zeros(len(x))
    w1 = 2.0 * h[1:] + h[:-1]
    w2 = h[1:] + 2.0 * h[:-1]
    m0, m1 = m[:-1], m[1:]
    same = (m0 * m1) > 0.0
    # (w1 + w2) / (w1 / m0 + w2 / m1), written without dividing by a small slope
    den = np.where(same, w1 * m1 + w2 * m0, 1.0)
    d[1:-1] = np.where(same, (w1 + w2) * m0 * m1 / den, 0.0)
    d[0] = _end_slope(h[0], h[1], m[0], m[1])
    d[-1] = _end_slope(h[-1], h[-2], m[-1], m[-2])
    return d


def _end_slope(h0: float, h1: float, m0: float, m1: float) -> float:
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if np.sign(d) != np.sign(m0):
        return 0.0
    if np.sign(m0) != np.sign(m1) and abs(d) > abs(3.0 * m0):
        return 3.0 * m0
    return float(d)


def _hermite(x: np.ndarray, y: np.ndarray, d: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The piecewise cubic Hermite interpolant with node values y and slopes d at u."""
    k = np.clip(np.searchsorted(x, u, side="right") - 1, 0, len(x) - 2)
    h = x[k + 1] - x[k]
    s = (u - x[k]) / h
    s2, s3 = s * s, s * s * s
    return ((2 * s3 - 3 * s2 + 1) * y[k] + (s3 - 2 * s2 + s) * h * d[k]
            + (-2 * s3 + 3 * s2) * y[k + 1] + (s3 - s2) * h * d[k + 1])


@dataclass(frozen=True)
class EasingCurve:
    """A nondecreasing map ``e`` of [0, 1] onto itself with ``e(0) = 0``, ``e(1) = 1``.

    Parameters
    ----------
    kind : Easing or str
        ``"linear"``, ``"ease-in"``, ``"ease-out"``, ``"ease-in-out"`` or ``"custom"``.
    points : sequence of (x, y), optional
        For ``"custom"`` only: control points the curve passes through, x strictly
        increasing, y nondecreasing, in [0, 1]² ((0, 0) and (1, 1) are added when missing).
        The curve between them is the monotone piecewise cubic of Fritsch and Carlson
        (PCHIP): it never overshoots, so time never runs backwards.

    Examples
    --------
    >>> e = EasingCurve("ease-in-out")
    >>> [round(float(v), 3) for v in e([0.0, 0.25, 0.5, 1.0])]
    [0.0, 0.156, 0.5, 1.0]
    >>> c = EasingCurve("custom", [(0.5, 0.2)])
    >>> c.points
    ((0.0, 0.0), (0.5, 0.2), (1.0, 1.0))
    >>> float(c(0.5))
    0.2
    """

    kind: Easing = Easing.LINEAR
    points: tuple[tuple[float, float], ...] = ()
    _slopes: np.ndarray | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        put = object.__setattr__  # frozen: canonicalise once
        put(self, "kind", choose(Easing, self.kind, "easing"))
        if self.kind is Easing.CUSTOM:
            pts = _control_points(self.points)
            put(self, "points", pts)
            arr = np.array(pts)
            put(self, "_slopes", monotone_slopes(arr[:, 0], arr[:, 1]))
        elif self.points is not None and len(self.points):
            raise InputError(f"control points are for the custom easing, not {self.kind.value!r}")
        else:
            put(self, "points", ())

    def __call__(self, u):
        """``e(u)`` for ``u`` in [0, 1] (array or scalar); outside [0, 1] is a mistake."""
        arr = np.asarray(u, dtype=float)
        if not np.all(np.isfinite(arr)) or np.any((arr < 0.0) | (arr > 1.0)):
            raise InputError("easing is defined for times in [0, 1]")
        if self._slopes is None:
            out = _standard(self.kind, arr)
        else:
            nodes = np.array(self.points)
            out = _hermite(nodes[:, 0], nodes[:, 1], self._slopes, arr)
        # rounding may step a hair outside [0, 1]; the ends are exact by definition
        out = np.clip(out, 0.0, 1.0)
        out = np.where(arr == 0.0, 0.0, np.where(arr == 1.0, 1.0, out))
        return float(out) if np.ndim(u) == 0 else out

    def as_dict(self) -> dict:
        """JSON: ``{"kind": ...}`` plus ``"points"`` for a custom curve."""
        out: dict[str, object] = {"kind": self.kind.value}
        if self.kind is Easing.CUSTOM:
            out["points"] = [list(p) for p in self.points]
        return out

    @classmethod
    def from_dict(cls, doc) -> EasingCurve:
        """The inverse of :meth:`as_dict` (a bare string is a standard easing)."""
        if isinstance(doc, str):
            return cls(choose(Easing, doc, "easing"))
        if not isinstance(doc, dict) or "kind" not in doc:
            raise InputError('an easing is a name or {"kind": ..., "points": [...]}')
        unknown = sorted(set(doc) - {"kind", "points"})
        if unknown:
            raise InputError(f"unknown easing setting(s): {', '.join(unknown)}")
        return cls(doc["kind"], doc.get("points", ()))


@dataclass(frozen=True)
class FrameSchedule:
    """When each exported frame is shown and which geodesic time it draws.

    Attributes
    ----------
    t : (F,) array
        The eased geodesic parameter of each frame, nondecreasing from 0 to 1 (0 on the
        start holds, 1 on the end holds).
    time_s : (F,) array
        Clock time of each frame, ``f / fps`` seconds.
    clock : (F,) array
        The uneased morph time ``u`` in [0, 1] (0 on the start holds, 1 on the end holds).
    held : (F,) bool array
        Whether the frame is a hold (a copy of the source or of the target).
    fps : float
    """

    t: np.ndarray
    time_s: np.ndarray
    clock: np.ndarray
    held: np.ndarray
    fps: float

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration_s(self) -> float:
        """How long the sequence plays: ``F / fps`` seconds."""
        return len(self.t) / self.fps

    def records(self) -> list[dict]:
        """One ``{"index", "t", "time_s", "held"}`` per frame (for ``frames.json``)."""
        return [{"index": k, "t": float(t), "time_s": float(s), "held": bool(h)}
                for k, (t, s, h) in enumerate(zip(self.t, self.time_s, self.held,
                                                  strict=True))]


@dataclass(frozen=True)
class Timing:
    """How a morph plays: its easing and the frames held at the start and the end.

    Attributes
    ----------
    easing : EasingCurve
    hold_start : int
        Frames of the source shown before the morph, 0 … ``MAX_HOLD``.
    hold_end : int
        Frames of the target shown after it, 0 … ``MAX_HOLD``.
    """

    easing: EasingCurve = field(default_factory=EasingCurve)
    hold_start: int = 0
    hold_end: int = 0

    def __post_init__(self):
        put = object.__setattr__
        if isinstance(self.easing, str | Easing):
            put(self, "easing", EasingCurve(self.easing))
        elif not isinstance(self.easing, EasingCurve):
            raise InputError(f"easing must be an EasingCurve or a name, got {self.easing!r}")
        put(self, "hold_start", check_int("hold_start", self.hold_start, 0, MAX_HOLD))
        put(self, "hold_end", check_int("hold_end", self.hold_end, 0, MAX_HOLD))

    def schedule(self, n_frames: int, fps: float) -> FrameSchedule:
        """The :class:`FrameSchedule` of ``n_frames`` morph frames (plus the holds)."""
        return frame_schedule(n_frames, fps, self)

    def as_dict(self) -> dict:
        """JSON for the project file."""
        return {"easing": self.easing.as_dict(), "hold_start": self.hold_start,
                "hold_end": self.hold_end}

    @classmethod
    def from_dict(cls, doc) -> Timing:
        """The inverse of :meth:`as_dict`; missing keys take their defaults."""
        if not isinstance(doc, dict):
            raise InputError("timing must be an object with easing, hold_start, hold_end")
        unknown = sorted(set(doc) - {"easing", "hold_start", "hold_end"})
        if unknown:
            raise InputError(f"unknown timing setting(s): {', '.join(unknown)}")
        easing = EasingCurve.from_dict(doc.get("easing", "linear"))
        return cls(easing=easing, hold_start=doc.get("hold_start", 0),
                   hold_end=doc.get("hold_end", 0))


def frame_schedule(n_frames: int, fps: float, timing: Timing | None = None) -> FrameSchedule:
    """Eased geodesic time and clock time of every exported frame.

    Parameters
    ----------
    n_frames : int
        Frames of the morph itself, from the source (u = 0) to the target (u = 1), ≥ 2.
    fps : float
        Frames per second, > 0.
    timing : Timing, optional
        Easing and holds (default: linear, no holds).

    Returns
    -------
    FrameSchedule
        ``hold_start + n_frames + hold_end`` frames.

    Examples
    --------
    >>> s = frame_schedule(3, 10.0, Timing("ease-in", hold_start=1, hold_end=2))
    >>> s.t.tolist(), s.time_s.tolist()
    ([0.0, 0.0, 0.25, 1.0, 1.0, 1.0], [0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    """
    timing = Timing() if timing is None else timing
    if not isinstance(timing, Timing):
        raise InputError(f"timing must be a Timing, got {type(timing).__name__}")
    n_frames = check_int("n_frames", n_frames, 2, _MAX_SCHEDULE)
    fps = check_nonnegative("fps", fps)
    if fps == 0.0 or not math.isfinite(1.0 / fps):
        raise InputError(f"fps must be positive, got {fps:g}")
    total = timing.hold_start + n_frames + timing.hold_end
    if total > _MAX_SCHEDULE:
        raise InputError(f"at most {_MAX_SCHEDULE} frames in all, got {total}")
    u = np.linspace(0.0, 1.0, n_frames)
    clock = np.concatenate([np.zeros(timing.hold_start), u, np.ones(timing.hold_end)])
    held = np.concatenate([np.ones(timing.hold_start, bool), np.zeros(n_frames, bool),
                           np.ones(timing.hold_end, bool)])
    t = timing.easing(clock)
    time_s = np.arange(total) / fps
    for arr in (t, time_s, clock, held):
        arr.setflags(write=False)
    return FrameSchedule(t=t, time_s=time_s, clock=clock, held=held, fps=fps)
