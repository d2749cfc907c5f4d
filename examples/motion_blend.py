"""Blending two walks with four methods: foot trajectories (paper Fig. 5)."""

# Two bundled walks differ in step count, rhythm and arm swing, and the second starts after
# a delay. We blend them halfway with linear Euler-angle interpolation, elastic matching
# without and with reparametrization, and elastic matching with the feature times (the first
# three times the left knee passes the right knee), then draw the feet's trajectories.
# Run: ``python examples/motion_blend.py`` (writes ``examples/figures/fig5_motion.png``;
#   a folder given as the first argument replaces `examples/figures`).

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from morph_app import motion
from morph_app.motion.make_clips import clip_path

a = motion.read_bvh(clip_path("walk_a"))
b = motion.read_bvh(clip_path("walk_b_delayed"))
print("feature times A:", motion.detect_knee_crossings(a).times.round(3), "s")
print("feature times B:", motion.detect_knee_crossings(b).times.round(3), "s")

fig, axes = plt.subplots(2, 2, figsize=(10, 5.5), sharex=True, sharey=True)
for ax, method in zip(axes.flat, ["linear", "elastic", "reparam", "features"], strict=True):
    blend = motion.blend_motions(a, b, t=0.5, method=method)
    gait = motion.analyze_gait(blend.motion)
    for foot, track in motion.foot_tracks(blend.motion).items():
        ax.plot(track.ankle[:, 2], track.ankle[:, 1],
                color="tab:blue" if foot == "L" else "tab:orange")
    ax.set_title(f"{method}: strikes {gait.sequence}, "
                 f"{gait.alternation_errors} double steps", fontsize=9)
    print(f"{method:9s} strikes {gait.sequence:10s} alternation errors "
          f"{gait.alternation_errors}, sliding {gait.sliding:.1f} cm/s")
for ax in axes[-1]:
    ax.set_xlabel("forward (cm)")
for ax in axes[:, 0]:
    ax.set_ylabel("ankle height (cm)")
fig.tight_layout()
# an output folder may be given (the test suite runs every example into a temporary one)
folder = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent / "figures"
out = folder / "fig5_motion.png"
out.parent.mkdir(parents=True, exist_ok=True)
fig.savefig(out, dpi=100)
print("saved", out.resolve())
