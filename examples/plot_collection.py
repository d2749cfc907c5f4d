"""
A collection: map, clusters, outliers, mean and modes
=====================================================

Twelve closed outlines from three families (a hand, the letter T and a blob, each
deformed smoothly and turned at random) and one odd shape, the letter Y. The elastic
distance matrix (every pair matched with seed and rotation search) is labelled by the
shapes' names; classical MDS lays it out as a map and k-medoids finds the families. The
elastic depth is about one population: among the hands and the Y, the Y is the least deep.
The Karcher mean of the hands, with their first principal mode, shows what the family has
in common and how it varies.
"""

# %%
import sys
from pathlib import Path

import matplotlib

if len(sys.argv) > 1:  # run as a script into a folder (the test suite): no window
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import morph_app as ma
from morph_app.collections import depth_from_distances, distance_matrix, shape_modes
from morph_app.examples import load_example
from morph_app.model.collection.map import classical_mds

rng = np.random.default_rng(1)
N = 32  # grid of the matches: enough to tell these shapes apart


def outline(curve, n=120):
    """``n`` points evenly spaced in arc length around a closed Curve, unit size."""
    pts = curve.sample(np.linspace(0, 1, n, endpoint=False))
    pts = pts - pts.mean(axis=0)
    return pts / np.max(np.ptp(pts, axis=0))


def deformed(base):
    """``base`` bent by a smooth random field, turned and shifted."""
    t = np.linspace(0, 2 * np.pi, len(base), endpoint=False)
    bump = sum(rng.normal(scale=0.02, size=(2, 1)) * [np.cos(k * t + rng.uniform(0, 6))]
               for k in range(1, 4)).T
    a = rng.uniform(-0.4, 0.4)
    turn = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return (base + bump) @ turn.T + rng.normal(scale=0.1, size=2)


bases = {"hand": outline(load_example("hands-elastic").source),
         "T": outline(load_example("glyphs-T-Y").source),
         "blob": outline(load_example("blob-seed-rotation").source)}
shapes, names, family = [], [], []
for f, (fam, base) in enumerate(bases.items()):
    for k in range(4):
        shapes.append(deformed(base))
        names.append(f"{fam}{k}")
        family.append(f)
# the odd one: the letter Y
shapes.append(outline(load_example("glyphs-T-Y").target))
names.append("Y")
family.append(3)

# %%
# The labelled distance matrix, its map and its clusters.
D = distance_matrix(shapes, closed=True, names=names, n_samples=N, jobs=1)
print(repr(D.subset(["hand0", "hand1", "T0", "Y"])))
clusters = ma.cluster(D, 4, method="kmedoids")
population = [n for n, f in zip(names, family, strict=True) if f in (0, 3)]
depth = depth_from_distances(D.subset(population))  # the hands and the Y
print("clusters:", [clusters.member_names(c) for c in range(clusters.k)])
print("medoids:", [names[m] for m in clusters.medoids],
      f"mean silhouette {clusters.mean_silhouette:.2f}")
print("least deep among the hands and the Y:",
      [population[i] for i in depth.least_deep(2)], "outliers:", depth.outlier_names())
xy = classical_mds(D).coords

colors = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]
fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.5), width_ratios=[1, 1.4])
size = 0.09 * float(np.max(np.ptp(xy, axis=0)))
for i, pts in enumerate(shapes):
    p = (pts - pts.mean(axis=0)) / np.max(np.ptp(pts, axis=0)) * size + xy[i]
    p = np.vstack([p, p[:1]])
    ax.plot(p[:, 0], p[:, 1], color=colors[clusters.labels[i]], lw=1.5)
    if names[i] in depth.outlier_names():
        ax.add_patch(plt.Circle(xy[i], 0.8 * size, fill=False, ls="--", color="red"))
        ax.annotate(names[i], xy[i], xytext=(0, -0.9 * size), textcoords="offset points",
                    ha="center", va="top", fontsize=8, color="red")
ax.set_aspect("equal")
ax.set_title(f"MDS map, {clusters.k} k-medoids clusters; ringed: the outlier of the "
             "hands", fontsize=10)
ax.axis("off")

# %%
# The Karcher mean of the hands and their first principal mode (±2 σ).
hands = [shapes[i] for i in range(len(shapes)) if family[i] == 0]
modes = shape_modes(hands, k=1, closed=True, n_samples=N, jobs=1, max_steps=15, tol=1e-3)
mean = modes.mean
print(mean.message)
along = [shape.nodes()[0] for shape in modes.shapes[0]]
cell = 1.2 * max(float(np.max(np.ptp(p, axis=0))) for p in along)
for c, (sigma, pts) in enumerate(zip(modes.sigmas, along, strict=True)):
    bx.plot(pts[:, 0] + cell * c, pts[:, 1], color="k" if sigma == 0 else "0.45",
            lw=2.0 if sigma == 0 else 1.2)
    bx.text(cell * c, -0.6 * cell, f"{sigma:+g} σ" if sigma else "mean", ha="center",
            fontsize=9)
bx.set_aspect("equal")
bx.set_title(f"hands: mean and mode 1 ({100 * modes.explained[0]:.0f}% of variance)",
             fontsize=10)
bx.axis("off")
fig.tight_layout()

if len(sys.argv) > 1:
    fig.savefig(Path(sys.argv[1]) / "collection.png", dpi=80)
