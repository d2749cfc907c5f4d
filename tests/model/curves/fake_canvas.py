"""A fake canvas for the model's mouse and edit tests (no Qt), and a test curve."""

import numpy as np

from morph_app import Curve

__all__ = ["FakeCanvas", "line"]


class FakeCanvas:
    """A fake canvas: edits go straight to the document, reports are collected."""

    def __init__(self, doc):
        self.doc = doc
        self.tool = "edit"
        self.role = "source"
        self.closed = False
        self.n_points = 80
        self.smoothing = 0.0
        self.pick_radius = 0.05
        self.selected_landmark = None
        self.pushed = []
        self.previews = []
        self.reports = []

    def push(self, edit):
        self.pushed.append(edit)
        self.doc.apply(edit.changes)

    def preview(self, pts):
        self.previews.append(None if pts is None else list(pts))

    def hit_marker(self, pos):
        for i in range(len(self.doc.landmarks)):
            s0, s1 = self.doc.pair_params(i)
            for side, (c, s) in enumerate(((self.doc.source, s0), (self.doc.target, s1))):
                if c is not None and np.linalg.norm(c.sample([s])[0] - pos) < self.pick_radius:
                    return i, side
        return None

    def report(self, msg):
        self.reports.append(msg)


def line(y=0.0, n=50):
    """A straight open curve along x at height ``y``, ``n`` points."""
    x = np.linspace(0, 1, n)
    return Curve(np.stack([x, np.full(n, y)], axis=1))
