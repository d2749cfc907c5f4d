"""Side-view frames of a motion (Pillow, no Qt): the skeleton and its foot trajectories.

Used by the CLI's ``motion --frames``; the app draws its own view with pyqtgraph.
"""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

from ..core.errors import InputError
from .analysis import foot_tracks
from .kinematics import forward_kinematics
from .skeleton import Motion

__all__ = ["render_side_frames"]

FOOT_COLORS = {"L": (31, 119, 180), "R": (255, 127, 14)}  # the paper's blue and orange


def render_side_frames(motion: Motion, size: tuple[int, int] = (640, 360),
                       margin: float = 0.06) -> list[np.ndarray]:
    """(H, W, 3) uint8 images, one per frame: forward (Z) to the right, up (Y) up.

    Each frame shows the skeleton's bones and the feet's trajectories so far.
    """
    w, h = size
    kin = forward_kinematics(motion)
    pos = kin.positions
    try:
        tracks = foot_tracks(motion, kin)
    except InputError:
        tracks = {}  # a rig whose feet are not known is drawn without foot trajectories
    z, y = pos[..., 2], pos[..., 1]
    zmin, zmax, ymin, ymax = z.min(), z.max(), min(y.min(), 0.0), y.max()
    scale = min((1 - 2 * margin) * w / max(zmax - zmin, 1e-9),
                (1 - 2 * margin) * h / max(ymax - ymin, 1e-9))
    ox = (w - scale * (zmax - zmin)) / 2 - scale * zmin
    oy = (h + scale * (ymax - ymin)) / 2 + scale * ymin

    def px(zz, yy):
        return ox + scale * zz, oy - scale * yy

    parents = [j.parent for j in motion.skeleton.joints]
    ground = px(np.array([zmin, zmax]), np.zeros(2))
    frames = []
    for f in range(motion.n_frames):
        im = Image.new("RGB", (w, h), (255, 255, 255))
        d = ImageDraw.Draw(im)
        d.line([(ground[0][0], ground[1][0]), (ground[0][1], ground[1][1])],
               fill=(180, 180, 180), width=1)
        for foot, tr in tracks.items():
            xs, ys = px(tr.ankle[: f + 1, 2], tr.ankle[: f + 1, 1])
            if f > 0:
                d.line(list(zip(xs.tolist(), ys.tolist(), strict=True)),
                       fill=FOOT_COLORS[foot], width=2)
        xs, ys = px(z[f], y[f])
        for k, p in enumerate(parents):
            if p >= 0:
                d.line([(xs[p], ys[p]), (xs[k], ys[k])], fill=(40, 40, 40), width=3)
        frames.append(np.asarray(im))
    return frames
