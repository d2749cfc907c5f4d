"""Export of a geodesic: the one orchestration used by the CLI and the app.

Everything is validated before anything is written (format, frames, fps, size, the
destination, the times of the schedule); data, SVG frames, Lottie and animated SVG are
written by the Qt-free writers of :mod:`morph_app.io`. Images (png, gif, mp4) are drawn by
a *renderer* the caller passes in — the app's offscreen renderer,
:func:`morph_app.gui.render.render_frames`, has the signature :class:`Renderer` names — and
handed to the encoders. This module imports no Qt and nothing of :mod:`morph_app.gui`
(an import-linter contract), so ``morph-app match --frames`` imports the gui only to draw
pixels.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Protocol

import numpy as np

from ..core.errors import InputError
from ..io.atomic import check_output_file
from ..io.encoders import (
    save_path_data,
    write_animated_svg,
    write_images,
    write_lottie,
)
from ..io.frame_geometry import check_frames, check_params, check_size
from ..io.sequence import check_fps, existing_frames
from ..io.svg_frames import write_svg_frames

__all__ = ["export_geodesic", "check_export_options", "EXPORT_FORMATS", "FOLDER_FORMATS",
           "IMAGE_FORMATS", "Renderer", "suffix_for_format"]

EXPORT_FORMATS = ("png", "gif", "mp4", "svg", "npy", "csv", "lottie", "animated-svg")
FOLDER_FORMATS = ("png", "svg")
#: the formats whose frames a :class:`Renderer` draws
IMAGE_FORMATS = ("png", "gif", "mp4")
_WEB_SUFFIXES = {"lottie": ".json", "animated-svg": ".svg"}  # one-file web animations


class Renderer(Protocol):
    """Draws frames as images: :func:`morph_app.gui.render.render_frames` is one.

    Called with the checked ``(K, n, 2)`` frames and returns ``K`` ``(height, width, 4)``
    uint8 RGBA arrays of ``size`` (width, height).
    """

    def __call__(self, frames: np.ndarray, *, params: np.ndarray, closed: bool,
                 landmark_params: np.ndarray, size: tuple[int, int], transparent: bool,
                 correspondence_step: int, crossings: dict[int, np.ndarray] | None,
                 colour_bins: list | None,
                 progress: Callable[[int, int], None] | None) -> Sequence[np.ndarray]: ...


def suffix_for_format(fmt: str) -> str:
    """The file name ending of a file format (``.gif``; ``.json`` for Lottie)."""
    return _WEB_SUFFIXES.get(fmt, f".{fmt}")


def check_export_options(out, *, fmt: str, fps=25.0, size=(640, 480),
                         overwrite: bool = False, hold_end_s: float = 0.0):
    """Validate an export's format, options and destination before anything is computed.

    Returns ``(fmt, out, fps, size)`` normalized; raises :class:`InputError` otherwise. The
    CLI calls this before solving, so a typo in ``--format`` costs no solve.
    """
    fmt = str(fmt).lower().lstrip(".")
    if fmt not in EXPORT_FORMATS:
        raise InputError(f"unknown export format {fmt!r}; use one of {', '.join(EXPORT_FORMATS)}")
    fps = check_fps(fps)
    size = check_size(size)
    if not np.isfinite(hold_end_s) or hold_end_s < 0:
        raise InputError(f"hold_end_s must be >= 0, got {hold_end_s}")
    out = Path(out)
    if fmt in FOLDER_FORMATS:
        _check_folder(out, f".{fmt}", overwrite)
    else:
        if out.suffix.lower() != suffix_for_format(fmt):
            raise InputError(f"{out}: a {fmt} export needs a file name ending in "
                             f"{suffix_for_format(fmt)}")
        check_output_file(out, overwrite=overwrite)
    return fmt, out, fps, size


def export_geodesic(frames, out, *, fmt: str, params, closed: bool, landmark_params=(),
                    fps: float = 25.0, size=(640, 480), transparent: bool = False,
                    pingpong: bool = False, overwrite: bool = False, hold_end_s: float = 0.0,
                    times=None, correspondence_step: int = 0, mark_crossings: bool = False,
                    loop: bool = False,
                    colour_bins=None,
                    progress: Callable[[int, int], None] | None = None,
                    renderer: Renderer | None = None) -> list[Path]:
    """Write the frames of a geodesic as images, an animation or data.

    Parameters
    ----------
    frames : (K, n, d) array
        ``res.path(K)``; ``d`` must be 2 except for ``npy``/``csv``.
    out : str or Path
        A folder for ``png`` and ``svg`` (``frame_0000.* …`` plus ``frames.json``), a file
        for ``gif``, ``mp4``, ``npy`` and ``csv``, a ``.json`` file for ``lottie`` (one
        Lottie animation) and a ``.svg`` file for ``animated-svg`` (one SMIL animation).
    fmt : {"png", "gif", "mp4", "svg", "npy", "csv", "lottie", "animated-svg"}
    params : (n,) array
        ``res.frame_params``: the source parameter of point k of every frame.
    closed : bool
    landmark_params : sequence of float
        The landmarks' source parameters ``s0``, drawn on every frame.
    fps : float
    size : (width, height)
        Image size in pixels (at least 16 a side; odd sizes are padded for MP4).
    transparent, pingpong, hold_end_s
        Transparent background (png, gif, svg, lottie, animated-svg); play forward then
        back (gif, mp4, lottie, animated-svg); linger on the target for this many seconds
        (gif, mp4, lottie, animated-svg).
    overwrite : bool
        Replace an existing file, or the earlier frames in a folder.
    times : (K,) array_like, optional
        Each frame's geodesic parameter ``t`` (an eased schedule with holds:
        ``Timing.schedule(...).t``), recorded in ``frames.json``; default uniform in [0, 1].
    correspondence_step : int
        Above 0: correspondence lines at every k-th point (png, gif, mp4).
    mark_crossings : bool
        Mark where an in-between crosses itself while neither key does (png, gif, mp4).
    loop : bool
        The animated SVG repeats forever (a Lottie player loops by its own setting).
    colour_bins : list of (colour, segment indices), optional
        The curve's colours (png, gif, mp4, svg): default by parameter; the app passes
        :func:`~morph_app.model.curves.frame_overlays.stretch_bins` when its morph view colours by
        stretch.
    progress : callable, optional
        ``progress(done, total)`` while frames are drawn.
    renderer : Renderer, optional
        Draws the frames of the image formats (png, gif, mp4), which need one:
        :func:`morph_app.gui.render.render_frames` (Qt, offscreen). Not used otherwise.

    Returns
    -------
    list of Path
        Every file written.

    Raises
    ------
    InputError
        Anything wrong with the arguments or the destination, before any file is written.
    """
    fmt, out, fps, size = check_export_options(out, fmt=fmt, fps=fps, size=size,
                                               overwrite=overwrite, hold_end_s=hold_end_s)
    arr = check_frames(frames, need_2d=fmt not in ("npy", "csv"))
    k, n, _ = arr.shape
    par = check_params(params, n)
    lms = np.asarray(landmark_params, dtype=float).reshape(-1)
    if np.any(~np.isfinite(lms)) or np.any((lms < 0) | (lms > 1)):
        raise InputError("landmark parameters must lie in [0, 1]")
    if times is None:
        times = np.linspace(0.0, 1.0, k) if k > 1 else np.zeros(1)
    times = np.asarray(times, dtype=float).reshape(-1)
    if len(times) != k or not np.all(np.isfinite(times)) or np.any((times < 0) | (times > 1)):
        raise InputError(f"times must be {k} path parameters in [0, 1], one per frame")
    if isinstance(correspondence_step, bool) or not isinstance(
            correspondence_step, int | np.integer) or not 0 <= correspondence_step <= n:
        raise InputError(f"correspondence_step must be a whole number in 0 … {n}, "
                         f"got {correspondence_step!r}")
    if fmt in IMAGE_FORMATS and renderer is None:
        raise InputError(f"a {fmt} export draws its frames with a renderer: pass "
                         "renderer=morph_app.gui.render.render_frames")

    if fmt in ("npy", "csv"):
        return [save_path_data(out, arr, overwrite=overwrite)]
    if fmt in _WEB_SUFFIXES:  # the outline alone, as the player interpolates it
        write = write_lottie if fmt == "lottie" else write_animated_svg
        extra = {"loop": bool(loop)} if fmt == "animated-svg" else {}
        return [write(out, arr, closed=closed, size=size, fps=fps, times=times,
                      pingpong=pingpong, hold_end_s=hold_end_s, transparent=transparent,
                      overwrite=overwrite, **extra)]
    marks = None
    if mark_crossings:
        from ..model.curves.frame_overlays import crossing_report

        report = crossing_report(arr, closed, times)
        marks = {f: np.array([c.point for c in found]) for f, found in report.frames.items()}
    if fmt == "svg":
        from ..model import palette

        lines = None
        if correspondence_step:
            from ..model.curves.frame_overlays import correspondence_segments

            lines = [correspondence_segments(np.stack([arr[0], f, arr[-1]]),
                                             int(correspondence_step)) for f in arr]

        colors = np.zeros((n if closed else n - 1, 4))
        bins = palette.color_bins(par, closed=closed) if colour_bins is None else colour_bins
        for colour, segs in bins:
            colors[segs] = colour
        return write_svg_frames(out, arr, params=par, landmark_params=lms, closed=closed,
                                size=size, times=times, fps=fps, segment_colors=colors,
                                overwrite=overwrite, transparent=transparent,
                                overlays=((arr[0], palette.SOURCE_COLOR),
                                          (arr[-1], palette.TARGET_COLOR)),
                                lines=lines, marks=marks)

    assert renderer is not None  # checked above, before anything was written
    images = renderer(arr, params=par, closed=closed, landmark_params=lms, size=size,
                           transparent=transparent and fmt != "mp4",
                           correspondence_step=int(correspondence_step), crossings=marks,
                           colour_bins=colour_bins, progress=progress)
    return write_images(out, images, fmt, times=times, fps=fps, pingpong=pingpong,
                        hold_end_s=hold_end_s, overwrite=overwrite)


def _check_folder(folder: Path, suffix: str, overwrite: bool) -> None:
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{folder}: exists and is not a folder")
    if not folder.exists() and not folder.parent.is_dir():
        raise InputError(f"{folder}: the folder {folder.parent} does not exist")
    count = existing_frames(folder, suffix)
    if count and not overwrite:
        raise InputError(f"{folder}: holds {count} earlier frame file(s) "
                         "(allow overwriting, e.g. --overwrite, to replace them)")
