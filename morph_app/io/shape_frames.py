"""Exports of a morph between shapes of several parts: every part drawn, holes as holes.

A frame is a list of ``(n_k, 2)`` arrays, one per part (``ShapeMatch.path``), or None for a
part absent from that frame (``ShapeChain.path``: a track born later or gone). The closed
parts are filled together under the even-odd rule, so a hole (a closed part inside an
outline) stays a hole through the morph and a vanishing hole closes up; every part is then
stroked in its pair's colour (open strokes are only stroked). SVG frames are written as
text (one ``fill-rule="evenodd"`` path per frame); PNG, GIF and MP4 frames are drawn with
Pillow (no Qt), supersampled for smooth edges.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image, ImageChops, ImageDraw

from ..core.errors import InputError
from .atomic import atomic_write_text, check_output_file
from .encoders import write_images
from .frame_geometry import ViewBox, check_size, fit_view_box
from .sequence import check_fps, check_output_folder, check_times, write_frame_folder

__all__ = ["SHAPE_FORMATS", "export_shapes", "render_shape_images", "shape_frame_svg",
           "write_shape_svg_frames", "check_shape_frames"]

SHAPE_FORMATS = ("png", "gif", "mp4", "svg")
FILL = (0.80, 0.82, 0.86)
# one colour per part (pair), cycled: Tableau 10
PART_COLORS = ((0.12, 0.47, 0.71), (1.0, 0.50, 0.05), (0.17, 0.63, 0.17), (0.84, 0.15, 0.16),
               (0.58, 0.40, 0.74), (0.55, 0.34, 0.29), (0.89, 0.47, 0.76), (0.50, 0.50, 0.50),
               (0.74, 0.74, 0.13), (0.09, 0.75, 0.81))
_SUPERSAMPLE = 3


def check_shape_frames(frames, closed) -> list[list]:
    """Validate ``K`` frames of ``P`` parts and one closedness flag per part.

    Each entry is an ``(n_k, 2)`` array, or None where the part is absent from the frame (a
    chain's part born later or gone); returns them as float arrays (None kept).
    """
    try:
        out = [[None if p is None else np.asarray(p, dtype=float) for p in frame]
               for frame in frames]
    except (TypeError, ValueError):
        raise InputError("shape frames must be lists of (n, 2) arrays of numbers") from None
    if not out:
        raise InputError("there are no frames to write")
    if not out[0] or len(closed) != len(out[0]):
        raise InputError(f"{len(closed)} closed flags for {len(out[0])} parts")
    for k, frame in enumerate(out):
        if len(frame) != len(closed):
            raise InputError(f"frame {k} has {len(frame)} parts, frame 0 {len(closed)}")
        for p in frame:
            if p is not None and (p.ndim != 2 or p.shape[1] != 2 or len(p) < 2
                                  or not np.all(np.isfinite(p))):
                raise InputError(f"frame {k}: every part must be a finite (n, 2) array")
    if all(p is None for frame in out for p in frame):
        raise InputError("no frame draws any part")
    return out


def _hex(rgb) -> str:
    return "#" + "".join(f"{int(round(v * 255)):02x}" for v in np.clip(rgb[:3], 0, 1))


def _box(frames, size) -> ViewBox:
    return fit_view_box(np.vstack([p for frame in frames for p in frame if p is not None]),
                        size)


def shape_frame_svg(frame: Sequence[np.ndarray], closed: Sequence[bool], box: ViewBox, *,
                    line_width: float = 2.5, transparent: bool = False) -> str:
    """The SVG text of one frame: closed parts filled even-odd, every part stroked."""
    body = [] if transparent else [f'  <rect width="{box.width}" height="{box.height}" '
                                   'fill="white"/>']
    subpaths = []
    strokes = []
    for k, (part, shut) in enumerate(zip(frame, closed, strict=True)):
        if part is None:
            continue
        px = box.to_pixels(part)
        d = "M " + " L ".join(f"{x:.3f} {y:.3f}" for x, y in px) + (" Z" if shut else "")
        if shut:
            subpaths.append(d)
        strokes.append(f'  <path class="part" data-part="{k}" fill="none" '
                       f'stroke="{_hex(PART_COLORS[k % len(PART_COLORS)])}" '
                       f'stroke-width="{line_width:g}" stroke-linejoin="round" '
                       f'stroke-linecap="round" d="{d}"/>')
    if subpaths:
        body.append(f'  <path class="fill" fill="{_hex(FILL)}" fill-rule="evenodd" '
                    f'stroke="none" d="{" ".join(subpaths)}"/>')
    body += strokes
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            f'<svg xmlns="http://www.w3.org/2000/svg" width="{box.width}" '
            f'height="{box.height}" viewBox="0 0 {box.width} {box.height}">\n'
            + "\n".join(body) + "\n</svg>\n")


def write_shape_svg_frames(folder, frames, *, closed, size=(640, 480), times=None,
                           fps: float = 25.0, overwrite: bool = False,
                           transparent: bool = False) -> list[Path]:
    """``folder/frame_0000.svg …`` plus ``folder/frames.json`` (one view box for all)."""
    arr = check_shape_frames(frames, closed)
    size = check_size(size)
    fps, times = check_fps(fps), check_times(times, len(arr))
    box = _box(arr, size)

    def write(j: int, path) -> None:
        atomic_write_text(path, shape_frame_svg(arr[j], closed, box, transparent=transparent))

    return write_frame_folder(folder, ".svg", len(arr), write, times=times, fps=fps,
                              size=size, overwrite=overwrite)


def render_shape_images(frames, *, closed, size=(640, 480), transparent: bool = False,
                        line_width: float = 2.5) -> list[np.ndarray]:
    """``(H, W, 4)`` uint8 images of the frames (Pillow), closed parts filled even-odd."""
    arr = check_shape_frames(frames, closed)
    width, height = check_size(size)
    box = _box(arr, (width, height))
    s = _SUPERSAMPLE
    big = (width * s, height * s)
    fill = tuple(int(round(v * 255)) for v in FILL) + (255,)
    background = (255, 255, 255, 0 if transparent else 255)
    out = []
    for frame in arr:
        mask = Image.new("1", big, 0)
        strokes = Image.new("RGBA", big, (0, 0, 0, 0))
        pen = ImageDraw.Draw(strokes)
        for k, (part, shut) in enumerate(zip(frame, closed, strict=True)):
            if part is None:
                continue
            px = [tuple(p) for p in (box.to_pixels(part) * s).tolist()]
            if shut and len(px) > 2:
                one = Image.new("1", big, 0)
                ImageDraw.Draw(one).polygon(px, fill=1)
                mask = ImageChops.logical_xor(mask, one)   # the even-odd rule
            colour = tuple(int(round(v * 255)) for v in PART_COLORS[k % len(PART_COLORS)])
            pen.line(px + (px[:1] if shut else []), fill=colour + (255,),
                     width=max(1, int(round(line_width * s))), joint="curve")
        image = Image.new("RGBA", big, background)
        image.paste(Image.new("RGBA", big, fill), (0, 0), mask.convert("L"))
        image = Image.alpha_composite(image, strokes)
        out.append(np.asarray(image.resize((width, height), Image.Resampling.LANCZOS)))
    return out


def export_shapes(frames, out, *, fmt: str, closed, fps: float = 25.0, size=(640, 480),
                  transparent: bool = False, pingpong: bool = False,
                  overwrite: bool = False, hold_end_s: float = 0.0,
                  times=None) -> list[Path]:
    """Write a multi-part morph as PNG or SVG frames (a folder), a GIF or an MP4.

    Parameters
    ----------
    frames : sequence of sequences of (n_k, 2) arrays
        ``ShapeMatch.path(K)``: per frame one array per part.
    out : str or Path
    fmt : {"png", "gif", "mp4", "svg"}
    closed : sequence of bool
        Per part: closed parts are filled (even-odd), open ones only stroked.
    fps, size, transparent, pingpong, overwrite, hold_end_s, times
        As for :func:`morph_app.export.export_geodesic`.

    Returns
    -------
    list of Path
        Every file written.
    """
    fmt = str(fmt).lower().lstrip(".")
    if fmt not in SHAPE_FORMATS:
        raise InputError(f"a morph of several parts exports as {', '.join(SHAPE_FORMATS)}; "
                         f"got {fmt!r}")
    out = Path(out)
    if fmt in ("png", "svg"):
        check_output_folder(out, f".{fmt}", overwrite=overwrite)
    else:
        if out.suffix.lower() != f".{fmt}":
            raise InputError(f"{out}: a {fmt} export needs a file name ending in .{fmt}")
        check_output_file(out, overwrite=overwrite)
    if fmt == "svg":
        return write_shape_svg_frames(out, frames, closed=closed, size=size, times=times,
                                      fps=fps, overwrite=overwrite, transparent=transparent)
    images = render_shape_images(frames, closed=closed, size=size,
                                 transparent=transparent and fmt != "mp4")
    return write_images(out, images, fmt, times=times, fps=fps, pingpong=pingpong,
                        hold_end_s=hold_end_s, overwrite=overwrite)
