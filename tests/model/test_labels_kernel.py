"""Issue 33 (F8): label placement of many labels is a compiled kernel, exactly the greedy
rule (as the plain-Python placement of a few labels is).

The kernel is checked against a naive reference (every spot against every box, in plain
Python) on random, dense and real-sized layouts, and keeps its guarantee: no label overlaps
a marker or another label.
"""

from __future__ import annotations

import numpy as np
import pytest
from reference.labels import reference_labels

from morph_app.model.labels import (
    _CANDIDATES,
    _place_kernel,
    _place_python,
    boxes_overlap,
    place_labels,
)


@pytest.mark.parametrize("seed, m, spread", [(0, 5, 200), (1, 60, 300), (2, 200, 150),
                                             (3, 300, 40), (4, 40, 1e6)])
def test_the_kernel_is_the_greedy_rule(seed, m, spread):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, spread, (m, 2))
    sizes = rng.uniform(4, 30, (m, 2))
    others = rng.uniform(0, spread, (3, 2))
    expected = reference_labels(pts, sizes, 4.0, others=others)
    markers = np.vstack([pts, others])
    # both ways place_labels takes (plain Python for a few labels, the kernel for many)
    np.testing.assert_array_equal(
        _place_kernel(pts.copy(), sizes, markers, 4.0, 2.0, _CANDIDATES), expected)
    np.testing.assert_array_equal(_place_python(pts, sizes, markers, 4.0, 2.0), expected)
    np.testing.assert_array_equal(place_labels(pts, sizes, 4.0, other_markers=others),
                                  expected)


def test_a_thousand_landmarks_never_overlap():
    t = np.linspace(0, 1, 1000, endpoint=False)
    pts = np.c_[400 + 250 * np.cos(2 * np.pi * t), 300 + 200 * np.sin(2 * np.pi * t)]
    sizes = np.tile([22.0, 13.0], (1000, 1))
    r = 4.0
    corners = place_labels(pts, sizes, r)
    boxes = [(x, y, w, h) for (x, y), (w, h) in zip(corners, sizes, strict=True)]
    lefts = np.array([b[0] for b in boxes])
    order = np.argsort(lefts)
    # no two labels overlap (a sweep over x keeps this quadratic check short)
    for a_i, i in enumerate(order):
        for j in order[a_i + 1:]:
            if lefts[j] >= boxes[i][0] + boxes[i][2]:
                break
            assert not boxes_overlap(boxes[i], boxes[j])
    for b in boxes:
        near = np.abs(pts[:, 0] - b[0]) < 60
        for p in pts[near]:
            assert not boxes_overlap(b, (p[0] - r, p[1] - r, 2 * r, 2 * r))


def test_the_input_is_not_changed():
    pts = np.array([[10.0, 10.0], [12.0, 10.0]])
    before = pts.copy()
    place_labels(pts, [[5.0, 5.0], [5.0, 5.0]], 2.0)
    np.testing.assert_array_equal(pts, before)
