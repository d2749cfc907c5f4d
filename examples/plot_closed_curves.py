"""
Closed curves: hands, seed and rotation
=======================================

Two hand outlines (the paper's Fig. 4). For closed curves the match also searches the
seed (which point of the target is parameter 0) and the rotation, and the geodesic is
found by path straightening in the space of closed curves. With the right fingertips as
landmarks the morph stays a hand; with the thumb sent between two fingers a finger grows
out of the palm. The last column is ``target ∘ φ``, the target in the source's
parametrization: equal colours mark corresponding points.
"""

# %%
import sys
from pathlib import Path

import matplotlib

if len(sys.argv) > 1:  # run as a script into a folder (the test suite): no window
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection

import morph_app as ma
from morph_app.core.display import parameter_rgb
from morph_app.examples import load_example

NAMES = ["hands-elastic", "hands-fingertips", "hands-wrong"]
N_SHAPES = 6


def draw_strobe(ax, result, k, row):
    """``k`` closed shapes of the morph side by side in row ``row``."""
    params = np.append(result.frame_params, result.frame_params[0] + 1.0)
    colors = parameter_rgb(np.mod(0.5 * (params[:-1] + params[1:]), 1.0), closed=True)
    frames = result.path(k)[..., :2]
    size = float(np.max(frames.max(axis=1) - frames.min(axis=1)))
    for m, frame in enumerate(frames / size):  # shapes of unit size, a cell apart
        xy = np.vstack([frame, frame[:1]])
        xy = xy - 0.5 * (xy.min(axis=0) + xy.max(axis=0)) + [1.15 * m, -1.15 * row]
        ax.add_collection(LineCollection(np.stack([xy[:-1], xy[1:]], axis=1),
                                         colors=colors, linewidths=2.0))
        for s0, _ in result.landmarks:
            s = np.mod(s0 - params[0], 1.0) + params[0]
            ax.plot(*[np.interp(s, params, xy[:, c]) for c in range(2)], "o",
                    mfc="white", mec="k", ms=5)


fig, ax = plt.subplots(figsize=(9, 5.5))
for row, name in enumerate(NAMES):
    project = load_example(name)
    result = ma.match(project.source, project.target, landmarks=project.landmarks or None,
                      **project.settings)
    draw_strobe(ax, result, N_SHAPES, row)
    angle = np.degrees(np.arctan2(result.rotation[1, 0], result.rotation[0, 0]))
    ax.text(-0.65, -1.15 * row, f"{name}\nd = {result.distance:.3f}", ha="right",
            va="center", fontsize=9)
    print(f"{name:17s} distance {result.distance:.4f}, rotation {angle:+.1f}°, "
          f"landmark energy {result.landmark_energy:.2e}")
ax.set_aspect("equal")
ax.autoscale_view()
ax.axis("off")
fig.tight_layout()

if len(sys.argv) > 1:
    fig.savefig(Path(sys.argv[1]) / "closed_curves.png", dpi=80)
