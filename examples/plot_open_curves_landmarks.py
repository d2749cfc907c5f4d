"""
Open curves with landmarks
==========================

An open curve with three extrema morphs into one with two. Without landmarks the elastic
match decides by itself which extrema merge; landmark pairs ``(s0, s1)`` ask the warp to
send the source's parameter ``s0`` to the target's ``s1`` and so choose the merge (the
paper's Fig. 3). Every shape of a row is a point of the geodesic, coloured by the source's
parametrization, so the colours show where each piece of the curve travels; white dots
are the landmarks, carried along.
"""

# %%
# The bundled examples hold the curves, the landmark pairs and the settings.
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

NAMES = ["fig3-elastic", "fig3-merge-last", "fig3-first-and-last"]
N_SHAPES = 5


def draw_strobe(ax, result, k, row):
    """``k`` shapes of the morph side by side in row ``row``, in parametrization colours."""
    params = result.frame_params
    colors = parameter_rgb(0.5 * (params[:-1] + params[1:]), result.closed)
    frames = result.path(k)[..., :2]
    size = float(np.max(frames.max(axis=1) - frames.min(axis=1)))
    for m, frame in enumerate(frames / size):  # shapes of unit size, a cell apart
        xy = frame - 0.5 * (frame.min(axis=0) + frame.max(axis=0)) + [1.2 * m, -0.8 * row]
        segs = np.stack([xy[:-1], xy[1:]], axis=1)
        ax.add_collection(LineCollection(segs, colors=colors, linewidths=2.5))
        for s0, _ in result.landmarks:
            p = [np.interp(s0, params, xy[:, c]) for c in range(2)]
            ax.plot(*p, "o", mfc="white", mec="k", ms=6)


# %%
# Match each pair with its landmarks and draw the rows.
fig, ax = plt.subplots(figsize=(9, 5.5))
for row, name in enumerate(NAMES):
    project = load_example(name)
    result = ma.match(project.source, project.target, landmarks=project.landmarks or None,
                      **project.settings)
    draw_strobe(ax, result, N_SHAPES, row)
    ax.text(-0.7, -0.8 * row, f"{name}\nd = {result.distance:.3f}", ha="right",
            va="center", fontsize=9)
    print(f"{name:22s} {len(project.landmarks)} landmarks, distance {result.distance:.4f}")
ax.set_aspect("equal")
ax.autoscale_view()
ax.axis("off")
fig.tight_layout()

# %%
# In a notebook, ``result`` on its own shows its strobe (``_repr_html_``).
if len(sys.argv) > 1:
    fig.savefig(Path(sys.argv[1]) / "open_curves_landmarks.png", dpi=80)
