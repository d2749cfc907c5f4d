"""Label placement by the plain rule, every spot against every box in plain Python: the
reference of :mod:`morph_app.model.labels`' compiled kernel (test_labels_kernel.py)."""

from __future__ import annotations

import math

import numpy as np

from morph_app.model.labels import _ANGLES, _RINGS, boxes_overlap

__all__ = ["reference_labels"]


def reference_labels(points, sizes, r, gap=2.0, others=None):
    """The greedy label placement by the plain rule: for each label in turn, the first ring
    and angle whose box meets no marker and no label placed so far (else right of all)."""
    pts = np.asarray(points, float).reshape(-1, 2)
    sz = np.asarray(sizes, float).reshape(-1, 2)
    others = np.zeros((0, 2)) if others is None else np.asarray(others, float).reshape(-1, 2)
    boxes = [(x - r - gap / 2, y - r - gap / 2, 2 * r + gap, 2 * r + gap)
             for x, y in np.vstack([pts, others]).tolist()]
    right = max((b[0] + b[2] for b in boxes), default=-math.inf)
    out = np.zeros_like(pts)
    for i, ((px, py), (w, h)) in enumerate(zip(pts.tolist(), sz.tolist(), strict=True)):
        spot = None
        for ring in range(_RINGS):
            d = r + gap + ring * (h + gap)
            for deg in _ANGLES:
                a = math.radians(deg)
                ux, uy = math.cos(a), -math.sin(a)
                sx = 0.0 if abs(ux) < 1e-9 else math.copysign(1.0, ux)
                sy = 0.0 if abs(uy) < 1e-9 else math.copysign(1.0, uy)
                x = px + ux * d + sx * w / 2 - w / 2
                y = py + uy * d + sy * h / 2 - h / 2
                if not any(boxes_overlap((x, y, w, h), b) for b in boxes):
                    spot = (x, y)
                    break
            if spot is not None:
                break
        if spot is None:
            spot = (right + gap, py - h / 2)
        box = (spot[0] - gap / 2, spot[1] - gap / 2, w + gap, h + gap)
        boxes.append(box)
        right = max(right, box[0] + box[2])
        out[i] = spot
    return out
