"""Small shared look-and-feel helpers for the pyqtgraph views."""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QColor, QFontMetrics
from PySide6.QtWidgets import QApplication, QProxyStyle, QStyle, QStyleFactory

__all__ = ["qcolor", "pen", "configure_pyqtgraph", "make_plot", "plain_axes", "plain_axes_in",
           "FittingAxis", "use_jumping_sliders"]


def qcolor(rgba, alpha: float | None = None) -> QColor:
    """A QColor from RGB(A) floats in [0, 1]."""
    r, g, b, a = (list(np.clip(np.asarray(rgba, dtype=float), 0.0, 1.0)) + [1.0])[:4]
    return QColor.fromRgbF(float(r), float(g), float(b), float(a if alpha is None else alpha))


def pen(rgba, width: float = 2.0, alpha: float | None = None, dash: bool = False):
    p = pg.mkPen(qcolor(rgba, alpha), width=width)
    if dash:
        p.setStyle(Qt.PenStyle.DashLine)
    p.setCosmetic(True)
    return p


def configure_pyqtgraph() -> None:
    """White plots with dark axes, antialiased (readable in screenshots and on paper)."""
    pg.setConfigOptions(background="w", foreground="k", antialias=True)


LEFT_AXIS_PX = 44  # room for tick labels like -0.125 or 1e+04


class FittingAxis(pg.AxisItem):
    """A value axis of fixed width that widens (never narrows) when its tick labels need
    more room.

    pyqtgraph leaves out every label that does not fit the axis: with coordinates around
    1e-3 ("-0.0005") a fixed 44-pixel axis showed only "0". The width stays fixed
    otherwise, so results whose labels change (0.8 → 0.105) never re-lay the plot out.
    """

    def tickStrings(self, values, scale, spacing):  # pyqtgraph's name
        strings = super().tickStrings(values, scale, spacing)
        if strings and self.orientation in ("left", "right"):
            font = self.style.get("tickFont") or self.font()
            metrics = QFontMetrics(font)
            text = max(metrics.horizontalAdvance(t) for t in strings)
            need = text + max(0, self.style["tickLength"]) + self.style["tickTextOffset"][0] \
                + 4 + (self.label.boundingRect().height() if self.label.isVisible() else 0)
            if need > self.width() + 0.5:
                # not while painting: the plot re-lays itself out once, then draws them all
                QTimer.singleShot(0, self, lambda: self._widen(need))
        return strings

    def _widen(self, need: float) -> None:
        if need > self.width() + 0.5:
            self.setWidth(int(need + 1))


class _SlidersJump(QProxyStyle):
    """The app's style with one slider behaviour: a left click on a groove moves the handle
    there (and goes on as a drag), as the morph view's time slider always did; Qt's
    default pages towards the click, which on a 0…1000 slider reads as "nothing"."""

    def styleHint(self, hint, option=None, widget=None, returnData=None):
        if hint == QStyle.StyleHint.SH_Slider_AbsoluteSetButtons:
            return int(Qt.MouseButton.LeftButton.value)
        return super().styleHint(hint, option, widget, returnData)


def use_jumping_sliders(app: QApplication) -> None:
    """Give every slider of ``app`` the same click behaviour (see :class:`_SlidersJump`)."""
    if isinstance(app.style(), _SlidersJump):
        return
    base = QStyleFactory.create(app.style().name())
    if base is None:
        return  # a platform style that cannot be made again: keep Qt's behaviour
    app.setStyle(_SlidersJump(base))


def make_plot(view_box=None, aspect: bool = True) -> pg.PlotWidget:
    """A PlotWidget with our defaults: equal axes for shapes, light grid, no context menu."""
    configure_pyqtgraph()
    w = pg.PlotWidget(viewBox=view_box, axisItems={"left": FittingAxis("left")})
    w.setBackground("w")
    item = w.getPlotItem()
    item.showGrid(x=True, y=True, alpha=0.15)
    item.setMenuEnabled(False)
    plain_axes(item)
    # a fixed width for the value axis: otherwise a result whose tick labels are wider
    # (0.8 → 0.105) re-lays the whole plot out and repaints it, the longest UI blocks
    item.getAxis("left").setWidth(LEFT_AXIS_PX)
    if aspect:
        item.getViewBox().setAspectLocked(True)
    return w


def plain_axes(plot_item) -> None:
    """Plain tick labels on every axis of ``plot_item``: no ×0.001 SI-prefix rescaling.

    pyqtgraph rescales an axis by an SI prefix when its values are small or large, which
    turns parameters in [0, 1] into ticks 0…1000 with a stray "0.001" by the label.
    """
    for name in ("left", "bottom", "right", "top"):
        axis = plot_item.getAxis(name)
        if axis is not None:
            axis.enableAutoSIPrefix(False)


def plain_axes_in(widget) -> int:
    """:func:`plain_axes` on every plot inside ``widget`` (plots made without make_plot).

    Returns how many plots it found.
    """
    plots = widget.findChildren(pg.PlotWidget)
    for w in plots:
        plain_axes(w.getPlotItem())
    return len(plots)
