"""The geodesic as one Lottie animation (``.json``, Bodymovin's format, as lottie-web plays it).

One shape layer per part (a morph has one part today), holding a group with the part's
outline as an animated path, a stroke and a transform. The path has one keyframe per
exported frame (:mod:`.keyframes`): equal vertex counts in every keyframe (point ``k`` of
every frame is the same point of the source, so the player's vertex-by-vertex
interpolation follows the elastic correspondence), each hold one keyframe marked
``"h": 1``, and each interval's Bézier timing continuing the export's easing. Coordinates
are pixels, y down, in the view box every other export uses (fitted to the whole path);
the frame rate is ``fps`` and the canvas ``size``. The stroke is the morph view's plain
style (dark grey, 2.5 px, round joins, no fill); a white solid layer underneath is the
background unless ``transparent``.

Lottie has no loop flag: players loop by default (``loop`` in lottie-web's options).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..core.errors import InputError
from .atomic import atomic_write_text, check_output_file
from .frame_geometry import check_frames, check_size, fit_view_box
from .keyframes import KeyframeTimeline, keyframe_timeline
from .sequence import check_times

__all__ = ["write_lottie", "lottie_document", "STROKE_COLOR", "STROKE_WIDTH"]

# the morph view's plain (uncoloured) curve: gui/curves/morph_view.py's pen
STROKE_COLOR = (0.1, 0.1, 0.1)
STROKE_WIDTH = 2.5
LOTTIE_VERSION = "5.7.4"
_DIGITS = 3  # pixel coordinates to a thousandth: far below what a screen shows


def _static(value) -> dict:
    return {"a": 0, "k": value}


def _transform() -> dict:
    return {"a": _static([0, 0]), "p": _static([0, 0]), "s": _static([100, 100]),
            "r": _static(0), "o": _static(100), "sk": _static(0), "sa": _static(0)}


def _shape(points: np.ndarray, closed: bool) -> dict:
    """A polyline as a Lottie bezier: vertices with zero tangents."""
    zeros = [[0, 0]] * len(points)
    return {"c": bool(closed), "v": np.round(points, _DIGITS).tolist(), "i": zeros,
            "o": zeros}


def _path_keyframes(px: np.ndarray, closed: bool, timeline: KeyframeTimeline) -> list[dict]:
    handles = timeline.bezier_handles()
    keys = []
    for j, (f, when) in enumerate(zip(timeline.frame.tolist(), timeline.time.tolist(),
                                      strict=True)):
        key = {"t": when, "s": [_shape(px[f], closed)]}
        if j < len(handles):
            if timeline.held[j]:
                key["h"] = 1
            else:
                x1, y1, x2, y2 = (round(float(v), 6) for v in handles[j])
                key["o"] = {"x": [x1], "y": [y1]}
                key["i"] = {"x": [x2], "y": [y2]}
        keys.append(key)
    return keys


def lottie_document(frames, *, closed: bool, size=(640, 480), fps: float = 25.0, times=None,
                    pingpong: bool = False, hold_end_s: float = 0.0,
                    transparent: bool = False, name: str = "morph") -> dict:
    """The Lottie animation of ``frames`` as a JSON-ready dict.

    Parameters
    ----------
    frames : (K, n, 2) array
        The exported frames (``res.path_at(schedule.t)``: eased, holds repeated).
    closed : bool
    size : (width, height)
        The canvas in pixels.
    fps : float
        Lottie's frame rate ``fr``: keyframe ``f`` is at ``f / fps`` seconds.
    times : (K,) array_like, optional
        Each frame's geodesic parameter ``t``: the easing of the intervals is read from
        it. Default uniform (linear).
    pingpong, hold_end_s
        Play forward then back; linger on the target (and the source) this long.
    transparent : bool
        Leave out the white background layer.
    name : str
        The animation's name (``nm``).

    Returns
    -------
    dict
    """
    arr = check_frames(frames, need_2d=True)
    k = arr.shape[0]
    width, height = check_size(size)
    timeline = keyframe_timeline(check_times(times, k), fps=fps, pingpong=pingpong,
                                 hold_end_s=hold_end_s)
    box = fit_view_box(arr, (width, height))
    px = np.stack([box.to_pixels(f) for f in arr])
    op = timeline.duration
    stroke = {"ty": "st", "nm": "stroke", "c": _static([*STROKE_COLOR, 1]),
              "o": _static(100), "w": _static(STROKE_WIDTH), "lc": 2, "lj": 2, "ml": 4}
    group = {"ty": "gr", "nm": "part 1",
             "it": [{"ty": "sh", "nm": "outline",
                     "ks": {"a": 1, "k": _path_keyframes(px, closed, timeline)}},
                    stroke, {"ty": "tr", **_transform()}]}
    layers = [{"ddd": 0, "ind": 1, "ty": 4, "nm": "part 1", "sr": 1, "ks": _transform(),
               "ao": 0, "shapes": [group], "ip": 0, "op": op, "st": 0, "bm": 0}]
    if not transparent:
        layers.append({"ddd": 0, "ind": 2, "ty": 1, "nm": "background", "sr": 1,
                       "ks": _transform(), "ao": 0, "sc": "#ffffff", "sw": width,
                       "sh": height, "ip": 0, "op": op, "st": 0, "bm": 0})
    return {"v": LOTTIE_VERSION, "nm": str(name), "fr": timeline.fps, "ip": 0, "op": op,
            "w": width, "h": height, "ddd": 0, "assets": [], "layers": layers}


def write_lottie(path, frames, *, closed: bool, size=(640, 480), fps: float = 25.0,
                 times=None, pingpong: bool = False, hold_end_s: float = 0.0,
                 transparent: bool = False, overwrite: bool = False) -> Path:
    """Write :func:`lottie_document` to ``path`` (``.json``), atomically.

    Parameters are those of :func:`lottie_document`; ``overwrite`` allows replacing an
    existing file.

    Returns
    -------
    Path
    """
    path = Path(path)
    if path.suffix.lower() != ".json":
        raise InputError(f"{path}: a Lottie animation is a .json file")
    check_output_file(path, overwrite=overwrite)  # before any work
    doc = lottie_document(frames, closed=closed, size=size, fps=fps, times=times,
                          pingpong=pingpong, hold_end_s=hold_end_s, transparent=transparent,
                          name=path.stem)
    atomic_write_text(path, json.dumps(doc, separators=(",", ":")) + "\n")
    return path
