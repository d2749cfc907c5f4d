"""How a :class:`~morph_app.MatchResult` shows itself in Jupyter (issue 35).

``_repr_html_`` is a one-line summary over an inline SVG *strobe*: ``k`` shapes of the
morph side by side, source first, ``target ∘ φ`` last (the paper's Figs. 3–4 rows), every
segment in its parametrization colour, so how the warp slides points along the curve
shows as colours carried from shape to shape; landmarks are white dots. ``_repr_png_`` is
the same strobe as a PNG (Pillow), for front ends without HTML.

Pure numpy and strings (core may not import the app's layers): the colours are those of
``morph_app.model.palette.parameter_colors`` (a hue circle in OKLab at constant lightness;
a test keeps the two equal). Curves of more than two dimensions show their first two
coordinates.
"""

from __future__ import annotations

import io
from html import escape

import numpy as np

__all__ = ["parameter_rgb", "strobe_frames", "strobe_svg", "strobe_png", "result_html",
           "STROBE_SHAPES"]

#: shapes in a notebook strobe
STROBE_SHAPES = 6
_BINS = 24
_LANDMARK_FILL = "#ffffff"
_LANDMARK_EDGE = "#1a1a1a"

# the parametrization colours' OKLCh circle (model/palette.py builds on parameter_rgb)
_LIGHTNESS, _CHROMA, _OPEN_SPAN, _HUE0 = 0.68, 0.13, 0.85, 0.35
_OKLAB_TO_LMS = np.array([[1.0, 0.3963377774, 0.2158037573],
                          [1.0, -0.1055613458, -0.0638541728],
                          [1.0, -0.0894841775, -1.2914855480]])
_LMS_TO_RGB = np.array([[4.0767416621, -3.3077115913, 0.2309699292],
                        [-1.2684380046, 2.6097574011, -0.3413193965],
                        [-0.0041960863, -0.7034186147, 1.7076147010]])


def parameter_rgb(params, closed: bool) -> np.ndarray:
    """``(n, 3)`` sRGB in [0, 1] of reference parameters (the app's parametrization colours)."""
    t = np.asarray(params, dtype=float).reshape(-1)
    hue = _HUE0 + 2 * np.pi * (1.0 if closed else _OPEN_SPAN) * t
    lab = np.stack([np.full_like(hue, _LIGHTNESS), _CHROMA * np.cos(hue),
                    _CHROMA * np.sin(hue)], axis=-1)
    lin = np.clip((lab @ _OKLAB_TO_LMS.T) ** 3 @ _LMS_TO_RGB.T, 0.0, 1.0)
    return np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1 / 2.4) - 0.055)


def _hex(rgb) -> str:
    return "#" + "".join(f"{int(round(255 * float(v))):02x}" for v in rgb[:3])


class _Strobe:
    """The strobe's geometry: ``k`` frames laid out in one row, in pixels (y down)."""

    def __init__(self, result, k: int, height: int):
        frames = np.asarray(result.path(k), dtype=float)[..., :2]
        params = np.asarray(result.frame_params, dtype=float)
        self.closed = bool(result.closed)
        if self.closed:  # close the outline: the last segment returns to the first point
            frames = np.concatenate([frames, frames[:, :1]], axis=1)
            params = np.append(params, params[0] + 1.0)
        extent = frames.max(axis=1) - frames.min(axis=1)
        cell = 1.15 * max(float(extent.max()), 1e-12)
        self.scale = (height - 8) / cell
        self.width = int(np.ceil(k * cell * self.scale)) + 8
        self.height = int(height)
        pix = []
        for m, f in enumerate(frames):
            centre = 0.5 * (f.min(axis=0) + f.max(axis=0))
            xy = (f - centre) * self.scale
            xy[:, 1] *= -1.0
            pix.append(xy + [4 + (m + 0.5) * cell * self.scale, 0.5 * self.height])
        self.frames = pix
        mids = 0.5 * (params[:-1] + params[1:])
        self.colors = parameter_rgb(np.mod(mids, 1.0) if self.closed else mids, self.closed)
        which = np.clip((np.mod(mids, 1.0) * _BINS).astype(int), 0, _BINS - 1)
        self.bins = [(parameter_rgb([(b + 0.5) / _BINS], self.closed)[0],
                      np.flatnonzero(which == b)) for b in range(_BINS) if np.any(which == b)]
        s0 = np.asarray(result.landmarks, dtype=float).reshape(-1, 2)[:, 0]
        self.landmarks = [self._at(f, params, s0) for f in pix]

    def _at(self, frame, params, s):
        if len(s) == 0:
            return np.zeros((0, 2))
        s = np.mod(s - params[0], 1.0) + params[0] if self.closed else s
        return np.stack([np.interp(s, params, frame[:, c]) for c in range(2)], axis=1)


def strobe_frames(result, k: int = STROBE_SHAPES) -> list[np.ndarray]:
    """The ``k`` shapes of the strobe, ``(n, 2)`` each (the first two coordinates)."""
    return [np.asarray(f, dtype=float)[:, :2] for f in result.path(k)]


def strobe_svg(result, k: int = STROBE_SHAPES, height: int = 160) -> str:
    """The strobe as an SVG document (a string): one ``<path>`` per colour bin and shape."""
    s = _Strobe(result, k, height)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{s.width}" height="{s.height}" '
           f'viewBox="0 0 {s.width} {s.height}">',
           f'<rect width="{s.width}" height="{s.height}" fill="#ffffff"/>']
    for f in s.frames:
        for rgb, segs in s.bins:
            d = " ".join(f"M{f[j, 0]:.1f},{f[j, 1]:.1f}L{f[j + 1, 0]:.1f},{f[j + 1, 1]:.1f}"
                         for j in segs)
            out.append(f'<path d="{d}" stroke="{_hex(rgb)}" stroke-width="2.5" fill="none" '
                       'stroke-linecap="round"/>')
    for pts in s.landmarks:
        for x, y in pts:
            out.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="3.5" fill="{_LANDMARK_FILL}" '
                       f'stroke="{_LANDMARK_EDGE}" stroke-width="1.2"/>')
    out.append("</svg>")
    return "\n".join(out)


def strobe_png(result, k: int = STROBE_SHAPES, height: int = 160, supersample: int = 3
               ) -> bytes:
    """The strobe as PNG bytes (drawn ``supersample`` times larger, then reduced: smooth)."""
    from PIL import Image, ImageDraw

    s = _Strobe(result, k, height * supersample)
    img = Image.new("RGB", (s.width, s.height), "white")
    draw = ImageDraw.Draw(img)
    width = max(1, int(round(2.5 * supersample)))
    for f in s.frames:
        for j in range(len(f) - 1):
            rgb = tuple(int(round(255 * v)) for v in s.colors[j])
            draw.line([tuple(f[j]), tuple(f[j + 1])], fill=rgb, width=width)
    r = 3.5 * supersample
    for pts in s.landmarks:
        for x, y in pts:
            draw.ellipse([x - r, y - r, x + r, y + r], fill=_LANDMARK_FILL,
                         outline=_LANDMARK_EDGE, width=max(1, supersample))
    img = img.resize((max(1, s.width // supersample), height), Image.Resampling.LANCZOS)
    buf = io.BytesIO()
    img.save(buf, format="PNG")
    return buf.getvalue()


def summary(result) -> str:
    """One line: kind, distance, energies, method, landmarks, time."""
    kind = "closed" if result.closed else "open"
    n_lm = len(np.asarray(result.landmarks).reshape(-1, 2))
    lm = f", {n_lm} landmark{'s' if n_lm != 1 else ''}" if n_lm else ""
    rev = ", reversed target" if result.reversed else ""
    return (f"MatchResult ({kind} curves{lm}{rev}): distance {result.distance:.4g}, energy "
            f"{result.energy:.4g} (elastic {result.elastic_energy:.4g}, landmarks "
            f"{result.landmark_energy:.3g}), method {result.method}, {result.seconds:.2f} s")


def result_html(result, k: int = STROBE_SHAPES) -> str:
    """``_repr_html_``: the summary line over the strobe."""
    return (f'<div><div style="font-family: monospace; margin-bottom: 4px">'
            f"{escape(summary(result))}</div>{strobe_svg(result, k)}</div>")
