"""A horizontal slider whose groove jumps to the click (the time slider of the morph view)."""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QSlider, QStyle, QStyleOptionSlider

__all__ = ["JumpSlider"]


class JumpSlider(QSlider):
    """A ``QSlider`` where a left click on the groove moves the handle under the mouse.

    Qt's default moves by one page towards the click, which on a 0…1000 time slider reads
    as "the click did nothing"; here the value jumps to the click and the press goes on
    as a drag of the handle. The keyboard pages by ``pageStep`` as usual.
    """

    def __init__(self, orientation=Qt.Orientation.Horizontal, parent=None):
        super().__init__(orientation, parent)

    def value_at(self, x: float, y: float) -> int:
        """The value under widget pixel ``(x, y)`` (on the groove's axis)."""
        opt = QStyleOptionSlider()
        self.initStyleOption(opt)
        style = self.style()
        groove = style.subControlRect(QStyle.ComplexControl.CC_Slider, opt,
                                      QStyle.SubControl.SC_SliderGroove, self)
        handle = style.subControlRect(QStyle.ComplexControl.CC_Slider, opt,
                                      QStyle.SubControl.SC_SliderHandle, self)
        if self.orientation() == Qt.Orientation.Horizontal:
            lo, span, pos = groove.x(), groove.width() - handle.width(), x - handle.width() / 2
        else:
            lo, span, pos = groove.y(), groove.height() - handle.height(), y - handle.height() / 2
        return QStyle.sliderValueFromPosition(self.minimum(), self.maximum(),
                                              round(pos - lo), max(span, 1),
                                              opt.upsideDown)

    def mousePressEvent(self, ev):  # Qt's name
        if ev.button() == Qt.MouseButton.LeftButton:
            opt = QStyleOptionSlider()
            self.initStyleOption(opt)
            hit = self.style().hitTestComplexControl(QStyle.ComplexControl.CC_Slider, opt,
                                                     ev.position().toPoint(), self)
            if hit != QStyle.SubControl.SC_SliderHandle:
                p = ev.position()
                self.setValue(self.value_at(p.x(), p.y()))
        # the handle is now under the mouse: the base class starts a drag from here
        super().mousePressEvent(ev)
