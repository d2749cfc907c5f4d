"""Hand-built multi-part letters and icons for the multi-part tests (``match_shapes``).

Outlines run counter-clockwise, holes clockwise (as the SVG loader hands them over).
Coordinates are y-up.
"""

from __future__ import annotations

import numpy as np


def _arc(cx, cy, r, a0, a1, n):
    a = np.linspace(a0, a1, n)
    return np.c_[cx + r * np.cos(a), cy + r * np.sin(a)]


def _oriented(points, ccw: bool) -> np.ndarray:
    x, y = points[:, 0], points[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    return points if (area > 0) == ccw else points[::-1]


def letter_b(x=0.0, y=0.0, scale=1.0) -> list[np.ndarray]:
    """'B': an outline (stem and two bowls) and its two holes, upper one first."""
    up, down = np.pi / 2, -np.pi / 2
    outline = np.vstack([[[0.0, 0.0], [0.0, 2.0]], _arc(0.6, 1.5, 0.5, up, down, 24)[:-1],
                         _arc(0.6, 0.5, 0.5, up, down, 24)])
    holes = []
    for cy in (1.5, 0.5):
        holes.append(np.vstack([[[0.25, cy - 0.25]], _arc(0.6, cy, 0.25, down, up, 16),
                                [[0.25, cy + 0.25]]]))
    parts = [_oriented(outline, True)] + [_oriented(h, False) for h in holes]
    return [p * scale + [x, y] for p in parts]


def _star_union(discs, n=96):
    """Boundary of a union of discs that all contain the origin (it is star-shaped)."""
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    u = np.c_[np.cos(th), np.sin(th)]
    r = np.zeros(n)
    for (cx, cy), rad in discs:
        c = np.array([cx, cy])
        b = u @ c
        r = np.maximum(r, b + np.sqrt(b * b - c @ c + rad * rad))
    return u * r[:, None]


def digit_8(x=0.0, y=0.0, scale=1.0) -> list[np.ndarray]:
    """'8': a waisted outline and two round holes, upper one first."""
    outline = _star_union([((0.0, 0.5), 0.55), ((0.0, -0.5), 0.55)]) + [0.5, 1.0]
    holes = [_arc(0.5, 1.0 + dy, 0.28, 0, -2 * np.pi, 40)[:-1] for dy in (0.5, -0.5)]
    parts = [_oriented(outline, True)] + [_oriented(h, False) for h in holes]
    return [p * scale + [x, y] for p in parts]


def letter_o(x=0.0, y=0.0, scale=1.0) -> list[np.ndarray]:
    """'O': an oval outline and one oval hole."""
    outline = _arc(0.5, 1.0, 1.0, 0, 2 * np.pi, 80)[:-1] * [0.55, 1.0] + [0.225, 0.0]
    hole = (_arc(0.5, 1.0, 1.0, 0, -2 * np.pi, 60)[:-1] - [0.5, 1.0]) * [0.3, 0.7] + [0.5, 1.0]
    return [p * scale + [x, y] for p in (_oriented(outline, True), _oriented(hole, False))]


def letter_i(x=0.0, y=0.0, scale=1.0) -> list[np.ndarray]:
    """'i': a stem (a thin rectangle) and a dot above it, stem first."""
    stem = np.array([[0.4, 0.0], [0.6, 0.0], [0.6, 1.3], [0.4, 1.3]])
    dot = _arc(0.5, 1.75, 0.15, 0, 2 * np.pi, 30)[:-1]
    return [p * scale + [x, y] for p in (_oriented(stem, True), _oriented(dot, True))]
