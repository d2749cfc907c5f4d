"""The geodesic as one self-contained animated SVG (SMIL), playing in any browser.

One ``<path>`` per part (a morph has one part today) whose ``d`` runs through every
exported frame with ``<animate attributeName="d" values="…" keyTimes="…">``: every value
has the same commands (``M`` then ``L`` per point, ``Z`` when closed), so the browser
interpolates vertex by vertex, along the elastic correspondence. The keyframes are those
of the Lottie export (:mod:`.keyframes`): one per frame, one frame period apart, each hold
two equal values; ``calcMode="linear"`` for linear timing and ``calcMode="spline"`` with one
``keySplines`` cubic per interval continuing the easing otherwise. ``loop`` repeats
forever; otherwise the animation plays once and stays on its last frame. No script, no
external reference: ``<img src="morph.svg">`` plays it. The path has class ``morph-part``
(restyle it with CSS when the SVG is inline); its stroke is the morph view's plain style.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.errors import InputError
from .atomic import atomic_write_text, check_output_file
from .frame_geometry import check_frames, check_size, fit_view_box
from .keyframes import KeyframeTimeline, keyframe_timeline
from .lottie import STROKE_COLOR, STROKE_WIDTH
from .sequence import check_times

__all__ = ["write_animated_svg", "animated_svg"]


def _hex(rgb) -> str:
    return "#" + "".join(f"{int(round(v * 255)):02x}" for v in np.clip(rgb, 0.0, 1.0))


def _path_data(points: np.ndarray, closed: bool) -> str:
    d = "M" + " L".join(f"{x:.3f} {y:.3f}" for x, y in points)
    return d + (" Z" if closed else "")


def _animate(px: np.ndarray, closed: bool, timeline: KeyframeTimeline, loop: bool) -> str:
    frames = timeline.frame.tolist()
    times = timeline.time / timeline.duration
    values = [_path_data(px[f], closed) for f in frames]
    if times[-1] < 1.0:  # the last keyframe is shown one period: it holds until the end
        times = np.append(times, 1.0)
        values.append(values[-1])
    attrs = [f'attributeName="d" dur="{timeline.seconds:.6g}s" begin="0s"',
             'repeatCount="indefinite"' if loop else 'repeatCount="1" fill="freeze"']
    key_times = ";".join(f"{v:.6g}" for v in times)
    if timeline.linear:
        attrs.append(f'calcMode="linear" keyTimes="{key_times}"')
    else:
        handles = timeline.bezier_handles()
        if len(handles) < len(times) - 1:  # the final hold
            handles = np.vstack([handles, [0.0, 0.0, 1.0, 1.0]])
        splines = ";".join(" ".join(f"{v:.6g}" for v in row) for row in handles)
        attrs.append(f'calcMode="spline" keyTimes="{key_times}" keySplines="{splines}"')
    body = ";\n".join(values)
    return f'<animate {" ".join(attrs)}\n values="{body}"/>'


def animated_svg(frames, *, closed: bool, size=(640, 480), fps: float = 25.0, times=None,
                 pingpong: bool = False, hold_end_s: float = 0.0, loop: bool = False,
                 transparent: bool = False) -> str:
    """The text of the animated SVG of ``frames``.

    Parameters
    ----------
    frames : (K, n, 2) array
        The exported frames (``res.path_at(schedule.t)``: eased, holds repeated).
    closed : bool
    size : (width, height)
        Pixel size of the ``<svg>``; the frames share one view box fitted to the path.
    fps : float
        Frame ``f`` is reached at ``f / fps`` seconds.
    times : (K,) array_like, optional
        Each frame's geodesic parameter ``t``; the easing of the intervals is read from
        it. Default uniform (linear).
    pingpong, hold_end_s
        Play forward then back; linger on the target (and the source) this long.
    loop : bool
        Repeat forever (``repeatCount="indefinite"``); otherwise play once and freeze.
    transparent : bool
        Leave out the white background rectangle.

    Returns
    -------
    str
    """
    arr = check_frames(frames, need_2d=True)
    k = arr.shape[0]
    width, height = check_size(size)
    timeline = keyframe_timeline(check_times(times, k), fps=fps, pingpong=pingpong,
                                 hold_end_s=hold_end_s)
    box = fit_view_box(arr, (width, height))
    px = np.stack([box.to_pixels(f) for f in arr])
    body = [] if transparent else [f'<rect width="{width}" height="{height}" fill="white"/>']
    body.append(f'<path class="morph-part" id="part-1" fill="none" '
                f'stroke="{_hex(STROKE_COLOR)}" stroke-width="{STROKE_WIDTH:g}" '
                f'stroke-linecap="round" stroke-linejoin="round"\n d="{_path_data(px[0], closed)}">'
                f"\n{_animate(px, closed, timeline, loop)}\n</path>")
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
            f'viewBox="0 0 {width} {height}">\n<title>morph</title>\n'
            + "\n".join(body) + "\n</svg>\n")


def write_animated_svg(path, frames, *, closed: bool, size=(640, 480), fps: float = 25.0,
                       times=None, pingpong: bool = False, hold_end_s: float = 0.0,
                       loop: bool = False, transparent: bool = False,
                       overwrite: bool = False) -> Path:
    """Write :func:`animated_svg` to ``path`` (``.svg``), atomically.

    Parameters are those of :func:`animated_svg`; ``overwrite`` allows replacing an
    existing file.

    Returns
    -------
    Path
    """
    path = Path(path)
    if path.suffix.lower() != ".svg":
        raise InputError(f"{path}: an animated SVG is a .svg file")
    check_output_file(path, overwrite=overwrite)  # before any work
    text = animated_svg(frames, closed=closed, size=size, fps=fps, times=times,
                        pingpong=pingpong, hold_end_s=hold_end_s, loop=loop,
                        transparent=transparent)
    atomic_write_text(path, text)
    return path
