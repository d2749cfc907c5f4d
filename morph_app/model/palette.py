"""Colours shared by the morph view, the offscreen renderer and SVG export (numpy, no Qt).

Parametrization colouring maps the reference parameter to a hue on a circle of constant
lightness and chroma in OKLab (Ottosson 2020), so equal steps in parameter look like equal
steps in colour and no part of the curve stands out by brightness. Closed curves use the
whole hue circle (parameter 1 ≡ 0 gets the same colour: the wrap is seamless); open curves
use 85 % of it, so their two ends are told apart.
"""

from __future__ import annotations

import numpy as np

from ..core.display import parameter_rgb
from ..core.landmarks import landmark_label

__all__ = [
    "parameter_colors", "color_bins", "segment_params", "label_for", "to_hex",
    "SOURCE_COLOR", "TARGET_COLOR", "LANDMARK_COLOR", "LANDMARK_EDGE",
]

SOURCE_COLOR = (0.16, 0.44, 0.80, 1.0)   # blue
TARGET_COLOR = (0.85, 0.33, 0.10, 1.0)   # orange
LANDMARK_COLOR = (1.0, 1.0, 1.0, 1.0)
LANDMARK_EDGE = (0.10, 0.10, 0.10, 1.0)


def parameter_colors(params, closed: bool = False) -> np.ndarray:
    """RGBA colour of each reference parameter.

    Parameters
    ----------
    params : (n,) array_like
        Reference parameters in [0, 1].
    closed : bool
        Closed curves wrap the full hue circle (seamless at 1 ≡ 0).

    Returns
    -------
    (n, 4) float array
        RGBA in [0, 1], alpha 1.
    """
    rgb = parameter_rgb(params, closed)  # the one OKLCh circle (core/display.py)
    return np.concatenate([rgb, np.ones((len(rgb), 1))], axis=1)


def segment_params(params, closed: bool = False) -> np.ndarray:
    """Midpoint parameter of each segment: ``n - 1`` for open curves, ``n`` for closed.

    Segment ``j`` joins point ``j`` to ``j + 1``; a closed curve's segment ``n - 1`` joins
    the last point back to the first (ending at parameter 1).
    """
    t = np.asarray(params, dtype=float).reshape(-1)
    ends = np.append(t[1:], 1.0) if closed else t[1:]
    return 0.5 * (t[: len(ends)] + ends)


def color_bins(params, n_bins: int = 24, closed: bool = False) -> list[tuple[np.ndarray,
                                                                             np.ndarray]]:
    """Segments grouped by colour, so a view can draw one item per colour.

    pyqtgraph (and an SVG path) has one colour per item; grouping the segments into
    ``n_bins`` equal parameter bins keeps the item count small.

    Returns
    -------
    list of (color, segments)
        ``color`` a (4,) RGBA float array (the bin centre's colour), ``segments`` the
        int array of segment indices in that bin (see :func:`segment_params`); empty
        bins are left out.
    """
    n_bins = max(int(n_bins), 1)
    mids = segment_params(params, closed)
    which = np.clip((mids * n_bins).astype(int), 0, n_bins - 1)
    centres = parameter_colors((np.arange(n_bins) + 0.5) / n_bins, closed)
    return [(centres[b], np.flatnonzero(which == b)) for b in range(n_bins)
            if np.any(which == b)]


# the audit's table names the pairs the same way
label_for = landmark_label


def to_hex(color) -> str:
    """``#rrggbb`` of an RGB(A) float colour in [0, 1]."""
    c = np.clip(np.asarray(color, dtype=float)[:3], 0.0, 1.0)
    return "#" + "".join(f"{int(round(v * 255)):02x}" for v in c)
