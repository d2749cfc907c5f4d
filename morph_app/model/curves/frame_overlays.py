"""What the morph view and the exports draw over the frames (Qt-free, numpy only).

- **Correspondence lines** (:func:`correspondence_segments`): every ``step``-th material
  point joined across a sequence of shapes. Point ``k`` of every frame is the same material
  point (frames are sampled at the same source parameters), so joining point ``k`` of
  consecutive shapes traces where that point goes.
- **Self-crossing warnings** (:func:`crossing_report`): in-between frames that cross
  themselves while neither key does (the core's
  :func:`~morph_app.animation.crossings.in_between_crossings`), with the note for the status bar.
- **Stretch colouring** (:func:`segment_stretch`, :func:`stretch_bins`): ``|φ′|`` per
  segment on a diverging scale centred on 1 — compressed (< 1) blue, stretched (> 1) red,
  on a log₂ scale clipped at ``STRETCH_RANGE`` octaves either way.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...animation.crossings import in_between_crossings, self_crossings
from ...core.errors import InputError

__all__ = [
    "MAX_STEP", "STRETCH_RANGE", "STRETCH_BINS", "correspondence_indices",
    "correspondence_segments", "CrossingReport", "crossing_report", "shape_crossings",
    "segment_stretch", "stretch_colors", "stretch_bins", "stretch_bin_of", "legend_stops",
]

MAX_STEP = 1000
# |φ′| from 1/4 to 4 spans the colour scale; beyond it the end colours
STRETCH_RANGE = 2.0
# odd, so |φ′| = 1 is the centre of a bin (the neutral colour)
STRETCH_BINS = 15
_LOW = np.array([0.13, 0.40, 0.75])     # compressed
_MID = np.array([0.72, 0.72, 0.72])     # |φ′| = 1: a neutral grey that shows on white
_HIGH = np.array([0.80, 0.15, 0.12])    # stretched


# -- correspondence lines --------------------------------------------------------------------
def correspondence_indices(n_points: int, step: int) -> np.ndarray:
    """Indices ``0, step, 2·step, …`` below ``n_points`` (the points whose lines are drawn)."""
    if isinstance(step, bool) or not isinstance(step, int | np.integer) or not (
            1 <= step <= MAX_STEP):
        raise InputError(f"the correspondence step must be a whole number in 1 … {MAX_STEP}, "
                         f"got {step!r}")
    return np.arange(0, int(n_points), int(step))


def correspondence_segments(shapes, step: int) -> np.ndarray:
    """Segments joining point ``k`` of each shape to point ``k`` of the next one.

    Parameters
    ----------
    shapes : (F, n, d) array_like
        Frames of one morph (each sampled at the same source parameters), in order.
    step : int
        Every ``step``-th point gets a line.

    Returns
    -------
    (2 m, d) array
        End points interleaved (``connect="pairs"``), ``m = (F − 1) · ceil(n / step)``;
        empty for fewer than two shapes.
    """
    arr = np.asarray(shapes, dtype=float)
    if arr.ndim != 3:
        raise InputError(f"shapes must be an (F, n, d) array, got shape {arr.shape}")
    idx = correspondence_indices(arr.shape[1], step)
    if arr.shape[0] < 2 or not len(idx):
        return np.zeros((0, arr.shape[2]))
    a = arr[:-1, idx]                      # (F-1, m, d)
    b = arr[1:, idx]
    out = np.empty((2 * a.shape[0] * a.shape[1], arr.shape[2]))
    out[0::2] = a.reshape(-1, arr.shape[2])
    out[1::2] = b.reshape(-1, arr.shape[2])
    return out


# -- self-crossing warnings ------------------------------------------------------------------
@dataclass(frozen=True)
class CrossingReport:
    """In-between frames of a path that cross themselves while neither key does.

    Attributes
    ----------
    frames : dict
        Frame index → list of :class:`~morph_app.animation.crossings.Crossing`.
    times : (K,) array
        The path time of each crossing frame, ascending.
    keys_cross : bool
        A key crosses itself already (then nothing is reported: the crossing is the
        drawing's, not the morph's).
    """

    frames: dict = field(default_factory=dict)
    times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    keys_cross: bool = False

    def __bool__(self) -> bool:
        return bool(self.frames)

    def message(self) -> str:
        """The status-bar note ("" when nothing crosses)."""
        if not self.frames:
            return ""
        lo, hi = float(self.times[0]), float(self.times[-1])
        when = f"t = {lo:.2f}" if hi - lo < 1e-9 else f"t = {lo:.2f} … {hi:.2f}"
        n = len(self.frames)
        return (f"the morph crosses itself at {when} ({n} in-between frame"
                f"{'s' if n != 1 else ''}) while neither key does: add a landmark there or "
                "raise λ")


def crossing_report(frames, closed: bool, times=None) -> CrossingReport:
    """The :class:`CrossingReport` of a path (frame 0 the source, the last the target).

    ``times`` (default uniform in [0, 1]) are the frames' path times.
    """
    arr = np.asarray(frames, dtype=float)
    if arr.ndim != 3 or arr.shape[2] != 2 or len(arr) < 1:
        return CrossingReport()
    keys_cross = bool(self_crossings(arr[0], closed) or self_crossings(arr[-1], closed))
    if keys_cross:
        return CrossingReport(keys_cross=True)
    found = in_between_crossings(arr, closed)
    t = np.linspace(0.0, 1.0, len(arr)) if times is None else np.asarray(times, float)
    order = sorted(found)
    return CrossingReport(frames={f: found[f] for f in order}, times=t[order])


def shape_crossings(shape, closed: bool) -> np.ndarray:
    """Crossing points of one shape (an (m, 2) array; empty when it is simple)."""
    found = self_crossings(np.asarray(shape, dtype=float)[:, :2], closed)
    if not found:
        return np.zeros((0, 2))
    return np.array([c.point for c in found], dtype=float)


# -- stretch colouring -----------------------------------------------------------------------
def segment_stretch(warp, params, closed: bool) -> np.ndarray:
    """``|φ′|`` on each segment of the frames: the warp's mean slope over the segment.

    Parameters
    ----------
    warp : callable
        φ (a :class:`~morph_app.core.warp.Warp`; a closed curve's is unwrapped, φ(1) = φ(0) + 1).
    params : (n,) array
        Source parameters of the frames' points (``SolveOutput.frame_params``).
    closed : bool
        A closed curve's last segment runs from ``params[-1]`` to ``params[0] + 1``.

    Returns
    -------
    (m,) array
        ``|φ(b) − φ(a)| / (b − a)`` for each segment ``[a, b]`` (``m = n`` closed, ``n − 1``
        open), in the order of :func:`~morph_app.model.palette.segment_params`.
    """
    p = np.asarray(params, dtype=float).reshape(-1)
    ends = np.append(p[1:], p[0] + 1.0) if closed else p[1:]
    starts = p[: len(ends)]
    phi = np.asarray(warp(np.concatenate([starts, ends])), dtype=float)
    d_phi = phi[len(starts):] - phi[: len(starts)]
    return np.abs(d_phi) / np.maximum(ends - starts, 1e-300)


def _diverging(x: np.ndarray) -> np.ndarray:
    """RGBA of ``x`` in [−1, 1]: −1 blue, 0 grey, +1 red (linear in RGB on each side)."""
    x = np.clip(np.asarray(x, dtype=float), -1.0, 1.0)[:, None]
    rgb = np.where(x < 0, _MID + (-x) * (_LOW - _MID), _MID + x * (_HIGH - _MID))
    return np.concatenate([rgb, np.ones((len(rgb), 1))], axis=1)


def stretch_colors(stretch) -> np.ndarray:
    """RGBA (k, 4) of ``|φ′|`` values on the diverging scale (1 ↦ grey)."""
    s = np.asarray(stretch, dtype=float).reshape(-1)
    with np.errstate(divide="ignore"):
        x = np.log2(np.maximum(s, 0.0)) / STRETCH_RANGE
    return _diverging(np.nan_to_num(x, neginf=-1.0, posinf=1.0))


def stretch_bin_of(stretch, n_bins: int = STRETCH_BINS) -> np.ndarray:
    """The colour bin of each ``|φ′|``: equal bins of ``log₂|φ′|`` over ±``STRETCH_RANGE``."""
    s = np.asarray(stretch, dtype=float).reshape(-1)
    with np.errstate(divide="ignore"):
        x = np.log2(np.maximum(s, 0.0))
    x = np.clip(np.nan_to_num(x, neginf=-STRETCH_RANGE, posinf=STRETCH_RANGE),
                -STRETCH_RANGE, STRETCH_RANGE)
    b = np.floor((x + STRETCH_RANGE) / (2 * STRETCH_RANGE) * n_bins).astype(int)
    return np.clip(b, 0, n_bins - 1)


def stretch_bins(warp, params, closed: bool, n_bins: int = STRETCH_BINS):
    """Segments grouped by stretch colour, like :func:`~morph_app.model.palette.color_bins`.

    Returns
    -------
    list of (color, segments)
        ``color`` the bin centre's RGBA, ``segments`` the segment indices whose ``|φ′|``
        falls in the bin (empty bins left out).
    """
    which = stretch_bin_of(segment_stretch(warp, params, closed), n_bins)
    centres = (np.arange(n_bins) + 0.5) / n_bins * 2.0 - 1.0  # in [−1, 1]
    colours = _diverging(centres)
    return [(colours[b], np.flatnonzero(which == b)) for b in range(n_bins)
            if np.any(which == b)]


def legend_stops() -> list[tuple[float, np.ndarray]]:
    """``(|φ′|, RGBA)`` at ¼, ½, 1, 2, 4 for the legend."""
    values = 2.0 ** np.arange(-STRETCH_RANGE, STRETCH_RANGE + 1)
    return list(zip(values.tolist(), stretch_colors(values), strict=True))
