"""Offscreen rendering of geodesic frames with QPainter on QImage (no window needed).

Works under ``QT_QPA_PLATFORM=offscreen`` (the CLI and the tests); a ``QGuiApplication``
is created when none exists, because text drawing needs the font database. All frames
share one view box fitted to the whole path, so the morph does not jump; the curve is drawn
as segments in parametrization colours (one stroke per colour bin, like the morph view),
the landmarks as labelled dots carried along at each landmark's source parameter, and the
source and target as faint overlays.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable

import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import (
    QBrush,
    QColor,
    QFont,
    QGuiApplication,
    QImage,
    QPainter,
    QPainterPath,
    QPen,
)

from ..io.frame_geometry import (
    ViewBox,
    check_frames,
    check_params,
    check_size,
    fit_view_box,
    landmark_points,
)
from ..model import palette

__all__ = ["render_frames", "ensure_gui_app"]

_OVERLAY_ALPHA = 0.28


def ensure_gui_app():
    """The running Qt application, or a new one when there is none.

    A ``QApplication`` (not just a ``QGuiApplication``): a window created later in the same
    process (the app after a headless export, the GUI tests after the export tests) needs one.
    """
    app = QGuiApplication.instance()
    if app is None:
        if sys.platform.startswith("linux") and not (
                os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            # headless (CLI export, CI, a server): no window is needed to draw frames
            os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
        from PySide6.QtWidgets import QApplication

        app = QApplication([])
    return app


def _qcolor(rgba, alpha: float | None = None) -> QColor:
    r, g, b, a = (list(np.clip(rgba, 0.0, 1.0)) + [1.0])[:4]
    return QColor.fromRgbF(float(r), float(g), float(b), float(a if alpha is None else alpha))


def _polyline(px: np.ndarray, closed: bool) -> QPainterPath:
    path = QPainterPath(QPointF(*px[0]))
    for x, y in px[1:]:
        path.lineTo(x, y)
    if closed:
        path.closeSubpath()
    return path


def render_frames(frames, *, params, closed: bool, landmark_params=(), size=(640, 480),
                  transparent: bool = False, background="white", overlay_source: bool = True,
                  overlay_target: bool = True, line_width: float = 3.0,
                  correspondence_step: int = 0, crossings=None, colour_bins=None,
                  progress: Callable[[int, int], None] | None = None) -> list[np.ndarray]:
    """Draw each frame of a path into an RGBA image.

    Parameters
    ----------
    frames : (K, n, 2) array
        ``MatchResult.path(K)``: frame 0 the source, the last the target.
    params : (n,) array
        ``MatchResult.frame_params``: the source parameter of point k of every frame.
    closed : bool
    landmark_params : sequence of float
        Source parameters ``s0`` of the landmarks (labelled a, b, c …).
    size : (width, height)
    transparent : bool
        A transparent background instead of ``background``.
    background : str or (4,) float
        A colour name or RGBA.
    correspondence_step : int
        Above 0: correspondence lines (thin grey, under the curve) join every ``k``-th
        material point of the source to the same point of the frame and on to the target.
    crossings : dict, optional
        Frame index → (m, 2) points where that frame crosses itself: drawn as red markers
        (see :func:`~morph_app.model.curves.frame_overlays.crossing_report`).
    colour_bins : list of (colour, segment indices), optional
        The curve's colours, segments grouped by colour; default by parameter
        (:func:`~morph_app.model.palette.color_bins`), or by stretch
        (:func:`~morph_app.model.curves.frame_overlays.stretch_bins`), as the morph view.
    progress : callable, optional
        ``progress(done, total)`` after each frame.

    Returns
    -------
    list of (height, width, 4) uint8 arrays
    """
    arr = check_frames(frames, need_2d=True)
    par = check_params(params, arr.shape[1])
    w, h = check_size(size)
    ensure_gui_app()
    box = fit_view_box(arr, (w, h))
    bins = palette.color_bins(par, closed=closed) if colour_bins is None else colour_bins
    bg = QColor(0, 0, 0, 0) if transparent else (
        QColor(background) if isinstance(background, str) else _qcolor(background))
    overlays = []
    if overlay_source:
        overlays.append((box.to_pixels(arr[0]), palette.SOURCE_COLOR))
    if overlay_target:
        overlays.append((box.to_pixels(arr[-1]), palette.TARGET_COLOR))
    if correspondence_step:
        from ..model.curves.frame_overlays import correspondence_segments
    crossings = crossings or {}
    out = []
    for k, frame in enumerate(arr):
        image = QImage(w, h, QImage.Format.Format_ARGB32_Premultiplied)
        image.fill(bg)
        painter = QPainter(image)
        try:
            painter.setRenderHint(QPainter.RenderHint.Antialiasing, True)
            painter.setRenderHint(QPainter.RenderHint.TextAntialiasing, True)
            for px, colour in overlays:
                pen = QPen(_qcolor(colour, _OVERLAY_ALPHA), max(line_width * 0.7, 1.0))
                pen.setCapStyle(Qt.PenCapStyle.RoundCap)
                pen.setJoinStyle(Qt.PenJoinStyle.RoundJoin)
                painter.setPen(pen)
                painter.drawPath(_polyline(px, closed))
            if correspondence_step:
                seg = correspondence_segments(np.stack([arr[0], frame, arr[-1]]),
                                              int(correspondence_step))
                _draw_lines(painter, box.to_pixels(seg), max(line_width / 3.0, 1.0))
            _draw_curve(painter, box.to_pixels(frame), bins, closed, line_width)
            if len(crossings.get(k, ())):
                _draw_crossings(painter, box.to_pixels(np.asarray(crossings[k], float)),
                                line_width)
            _draw_landmarks(painter, box, frame, par, landmark_params, closed)
        finally:
            painter.end()
        out.append(_to_array(image))
        if progress is not None:
            progress(k + 1, len(arr))
    return out


def _draw_curve(painter: QPainter, px: np.ndarray, bins, closed: bool, width: float) -> None:
    ends = np.vstack([px, px[:1]]) if closed else px
    for colour, segs in bins:
        pen = QPen(_qcolor(colour), width)
        pen.setCapStyle(Qt.PenCapStyle.RoundCap)
        pen.setJoinStyle(Qt.PenJoinStyle.RoundJoin)
        painter.setPen(pen)
        path = QPainterPath()
        # consecutive segments of a bin join into one subpath, so joins stay smooth
        breaks = np.flatnonzero(np.diff(segs) != 1) + 1
        for run in np.split(segs, breaks):
            path.moveTo(*ends[run[0]])
            for j in run:
                path.lineTo(*ends[j + 1])
        painter.drawPath(path)


def _draw_lines(painter: QPainter, pairs: np.ndarray, width: float) -> None:
    """Correspondence segments, end points interleaved ((2m, 2) pixels)."""
    pen = QPen(_qcolor((0.35, 0.35, 0.35, 1.0), 0.45), width)
    painter.setPen(pen)
    for (x0, y0), (x1, y1) in zip(pairs[0::2].tolist(), pairs[1::2].tolist(), strict=True):
        painter.drawLine(QPointF(x0, y0), QPointF(x1, y1))


def _draw_crossings(painter: QPainter, points: np.ndarray, width: float) -> None:
    """A red ring with a cross at each self-crossing of the frame."""
    r = max(6.0, 2.5 * width)
    pen = QPen(_qcolor((0.85, 0.05, 0.05, 1.0)), max(width * 0.7, 1.5))
    painter.setPen(pen)
    painter.setBrush(Qt.BrushStyle.NoBrush)
    for x, y in points.tolist():
        painter.drawEllipse(QPointF(x, y), r, r)
        painter.drawLine(QPointF(x - r, y - r), QPointF(x + r, y + r))
        painter.drawLine(QPointF(x - r, y + r), QPointF(x + r, y - r))


def _draw_landmarks(painter: QPainter, box: ViewBox, frame, params, landmark_params,
                    closed: bool) -> None:
    marks = box.to_pixels(landmark_points(frame, params, landmark_params, closed))
    if not len(marks):
        return
    font = QFont()
    font.setPixelSize(max(11, int(round(min(box.width, box.height) / 36))))
    font.setBold(True)
    painter.setFont(font)
    r = max(4.0, min(box.width, box.height) / 90)
    for i, (x, y) in enumerate(marks.tolist()):
        painter.setPen(QPen(_qcolor(palette.LANDMARK_EDGE), 1.5))
        painter.setBrush(QBrush(_qcolor(palette.LANDMARK_COLOR)))
        painter.drawEllipse(QPointF(x, y), r, r)
        painter.setBrush(Qt.BrushStyle.NoBrush)
        painter.drawText(QRectF(x + r + 1, y - 3 * r - 12, 60, 2 * r + 12),
                         Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignBottom,
                         palette.label_for(i))


def _to_array(image: QImage) -> np.ndarray:
    rgba = image.convertToFormat(QImage.Format.Format_RGBA8888)
    w, h, stride = rgba.width(), rgba.height(), rgba.bytesPerLine()
    buf = np.frombuffer(rgba.constBits(), dtype=np.uint8, count=stride * h)
    return buf.reshape(h, stride)[:, : 4 * w].reshape(h, w, 4).copy()
