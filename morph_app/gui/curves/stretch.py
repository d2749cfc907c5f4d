"""Stretch colouring of the morph view: |φ′| on a diverging scale centred on 1, a legend.

``|φ′| > 1``: the stretch of the target traversed against the source is above 1 there
(red); ``< 1`` compressed (blue); 1 a neutral grey. The colours are binned on a log₂ scale
(:func:`~morph_app.model.curves.frame_overlays.stretch_bins`), so ×2 and ÷2 look equally strong.
"""

from __future__ import annotations

import pyqtgraph as pg
from PySide6.QtWidgets import QComboBox

from ...model.curves.frame_overlays import legend_stops
from ..common.style import pen
from .morph_view import MorphView

__all__ = ["ColouringChoice", "COLOURINGS"]

COLOURINGS = (("parameter", "Parameter"), ("stretch", "Stretch |φ′|"))


def _fraction_text(v: float) -> str:
    return {0.25: "¼", 0.5: "½"}.get(v, f"{v:g}")


class ColouringChoice:
    """The "Colour by" box of the morph view and the stretch legend it shows."""

    def __init__(self, view: MorphView):
        self.view = view
        self.box = QComboBox()
        for key, words in COLOURINGS:
            self.box.addItem(words, key)
        self.box.setToolTip("Colour along the curve by parameter (equal colours are matched "
                            "points) or by stretch |φ′| (red stretched, blue compressed, grey "
                            "1: the target's parameter runs as fast as the source's)")
        view.options_bar.add_widget(self.box, "Colour by:")
        self.legend = pg.LegendItem(offset=(-10, 10), labelTextSize="8pt",
                                    brush=pg.mkBrush(255, 255, 255, 220))
        self.legend.setParentItem(view.plot.getPlotItem().getViewBox())
        self._samples = []
        for value, colour in reversed(legend_stops()):
            item = pg.PlotDataItem(pen=pen(colour, 4.0))
            self._samples.append(item)
            self.legend.addItem(item, f"|φ′| = {_fraction_text(value)}")
        self.legend.setVisible(False)
        self.box.currentIndexChanged.connect(self._on_choice)

    @property
    def mode(self) -> str:
        return self.box.currentData()

    def set_mode(self, mode: str) -> None:
        self.box.setCurrentIndex(self.box.findData(mode))

    def _on_choice(self, _index: int) -> None:
        self.view.set_colouring(self.mode)
        self.legend.setVisible(self.mode == "stretch")
