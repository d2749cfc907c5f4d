"""The geodesic as SVG frames: one file per frame, the curve as coloured path segments.

Each frame holds one ``<path>`` per colour (the segments of one parametrization-colour
bin), landmark markers with their labels, and shares one viewBox with every other frame
(fitted to the whole path), so the frames line up when stepped through.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from ..core.errors import InputError
from .atomic import atomic_write_text
from .frame_geometry import ViewBox, check_frames, check_params, fit_view_box, landmark_points
from .sequence import check_fps, check_times, write_frame_folder

__all__ = ["write_svg_frames", "frame_svg"]


def _labels(m: int) -> list[str]:
    out = []
    for i in range(m):
        s, j = "", i + 1
        while j:
            j, r = divmod(j - 1, 26)
            s = chr(97 + r) + s
        out.append(s)
    return out


def write_svg_frames(folder, frames, *, params, landmark_params=(), closed: bool,
                     size=(640, 480), times=None, fps: float = 25.0, segment_colors=None,
                     overwrite: bool = False, line_width: float = 3.0,
                     transparent: bool = False, overlays=(), lines=None,
                     marks=None) -> list[Path]:
    """``folder/frame_0000.svg …`` plus ``folder/frames.json``.

    Parameters
    ----------
    frames : (K, n, 2) array
        The path, point k of every frame at source parameter ``params[k]``.
    params : (n,) array
    landmark_params : sequence of float
        Source parameters of the landmarks, drawn as labelled markers (a, b, c …).
    closed : bool
    size : (width, height)
        Pixel size written on each ``<svg>``.
    transparent : bool
        Leave out the white background rectangle.
    segment_colors : (n_segments, 3 or 4) float array, optional
        RGB(A) in [0, 1] of each segment (``n - 1`` open, ``n`` closed): the
        parametrization colours (``morph_app.model.palette``). Default: all dark grey.
    overlays : sequence of ((n, 2) array, rgba), optional
        Curves drawn faintly under every frame (the source and the target, as in the PNG,
        GIF and MP4 exports), in the same view box.
    lines : sequence of (2 m, 2) arrays, optional
        Per frame, correspondence segments (end points interleaved) drawn thin and grey
        under the curve.
    marks : mapping frame index -> (c, 2) array, optional
        Self-crossing points of a frame, drawn as red rings with a cross.

    Returns
    -------
    list of Path
        The frame files followed by ``frames.json``.
    """
    arr = check_frames(frames, need_2d=True)
    k, n, _ = arr.shape
    par = check_params(params, n)
    fps, times = check_fps(fps), check_times(times, k)
    n_seg = n if closed else n - 1
    if segment_colors is None:
        colors = np.tile([0.2, 0.2, 0.2], (n_seg, 1))
    else:
        colors = np.asarray(segment_colors, dtype=float)
        if colors.ndim != 2 or colors.shape[0] != n_seg or colors.shape[1] not in (3, 4):
            raise InputError(f"segment_colors must be ({n_seg}, 3|4), got {colors.shape}")
    faint = [(np.asarray(c, dtype=float), rgba) for c, rgba in overlays]
    for curve, _ in faint:
        if curve.ndim != 2 or curve.shape[1] != 2:
            raise InputError(f"an overlay must be an (m, 2) array, got {curve.shape}")
    if lines is not None and len(lines) != k:
        raise InputError(f"lines must hold one array per frame ({k}), got {len(lines)}")
    marks = dict(marks or {})
    box = fit_view_box(arr, size)

    def write(j: int, path) -> None:
        atomic_write_text(path, frame_svg(arr[j], box, par, landmark_params, closed, colors,
                                          line_width=line_width, transparent=transparent,
                                          overlays=faint,
                                          lines=None if lines is None else lines[j],
                                          marks=marks.get(j)))

    return write_frame_folder(folder, ".svg", k, write, times=times, fps=fps, size=size,
                              overwrite=overwrite)


def frame_svg(frame: np.ndarray, box: ViewBox, params: np.ndarray, landmark_params,
              closed: bool, colors: np.ndarray, *, line_width: float = 3.0,
              transparent: bool = False, overlays=(), lines=None, marks=None) -> str:
    """The SVG text of one ``(n, 2)`` frame drawn in ``box`` (shared by all frames)."""
    width, height = box.width, box.height
    px = box.to_pixels(frame)
    if closed:
        px = np.vstack([px, px[:1]])
    hexes = ["#" + "".join(f"{int(round(v * 255)):02x}" for v in np.clip(c[:3], 0, 1))
             for c in colors]
    body = [] if transparent else [f'  <rect width="{width}" height="{height}" fill="white"/>']
    for curve, rgba in overlays:
        # faint and thinner, like the image exports' overlay (gui/render.py)
        pts = box.to_pixels(curve)
        d = "M " + " L ".join(f"{x:.3f} {y:.3f}" for x, y in pts) + (" Z" if closed else "")
        colour = "#" + "".join(f"{int(round(v * 255)):02x}" for v in np.clip(rgba[:3], 0, 1))
        body.append(f'  <path class="overlay" fill="none" stroke="{colour}" '
                    f'stroke-opacity="0.28" stroke-width="{0.7 * line_width:g}" '
                    f'stroke-linecap="round" stroke-linejoin="round" d="{d}"/>')
    if lines is not None and len(lines):
        ends = box.to_pixels(np.asarray(lines, dtype=float))
        d = " ".join(f"M {a[0]:.3f} {a[1]:.3f} L {b[0]:.3f} {b[1]:.3f}"
                     for a, b in zip(ends[0::2], ends[1::2], strict=True))
        body.append(f'  <path class="correspondence" fill="none" stroke="#808080" '
                    f'stroke-opacity="0.6" stroke-width="{max(line_width / 3.0, 1.0):g}" '
                    f'd="{d}"/>')
    # one <path> per colour: each maximal run of same-coloured segments is a subpath
    runs: dict[str, list[str]] = {}
    start = 0
    for s in range(1, len(hexes) + 1):
        if s == len(hexes) or hexes[s] != hexes[start]:
            pts = px[start:s + 1]
            runs.setdefault(hexes[start], []).append(
                "M " + " L ".join(f"{x:.3f} {y:.3f}" for x, y in pts))
            start = s
    for colour, parts in runs.items():
        body.append(f'  <path class="segment" fill="none" stroke="{colour}" '
                    f'stroke-width="{line_width:g}" stroke-linecap="round" '
                    f'stroke-linejoin="round" d="{" ".join(parts)}"/>')
    if marks is not None and len(marks):
        r = 2.2 * line_width + 3.0
        for x, y in box.to_pixels(np.asarray(marks, dtype=float)).tolist():
            body.append(f'  <g class="crossing" stroke="#d62728" stroke-width="2" fill="none">'
                        f'<circle cx="{x:.3f}" cy="{y:.3f}" r="{r:.3f}"/>'
                        f'<path d="M {x - r * 0.6:.3f} {y - r * 0.6:.3f} '
                        f'L {x + r * 0.6:.3f} {y + r * 0.6:.3f} M {x - r * 0.6:.3f} '
                        f'{y + r * 0.6:.3f} L {x + r * 0.6:.3f} {y - r * 0.6:.3f}"/></g>')
    marks = landmark_points(frame, params, landmark_params, closed)
    for label, (x, y) in zip(_labels(len(marks)), box.to_pixels(marks).tolist(), strict=True):
        body.append(f'  <g class="landmark" id={quoteattr("landmark-" + label)}>'
                    f'<circle cx="{x:.3f}" cy="{y:.3f}" r="5" fill="white" stroke="#1a1a1a" '
                    f'stroke-width="1.5"/><text x="{x + 7:.3f}" y="{y - 7:.3f}" '
                    f'font-family="sans-serif" font-size="13" fill="#1a1a1a">'
                    f"{escape(label)}</text></g>")
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
            f'viewBox="0 0 {width} {height}">\n' + "\n".join(body) + "\n</svg>\n")
