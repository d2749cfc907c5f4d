"""
Motion blends: two walks halfway
================================

Two bundled walks differ in step count, rhythm and arm swing, and the second starts after
a delay. A halfway blend by linear interpolation of the joint angles mixes steps that are
out of phase: the feet double-step and slide. The elastic blend matches the two clips as
curves in joint space first (time warping), and with the *feature times* (the first times
the left knee passes the right knee) as landmarks the steps line up (the paper's Fig. 5).
The plots are the ankles' height over their forward position.
"""

# %%
import sys
from pathlib import Path

import matplotlib

if len(sys.argv) > 1:  # run as a script into a folder (the test suite): no window
    matplotlib.use("Agg")
import matplotlib.pyplot as plt

from morph_app import motion
from morph_app.motion.make_clips import clip_path

a = motion.read_bvh(clip_path("walk_a"))
b = motion.read_bvh(clip_path("walk_b_delayed"))
print("feature times A:", motion.detect_knee_crossings(a).times.round(3), "s")
print("feature times B:", motion.detect_knee_crossings(b).times.round(3), "s")

# %%
# Blend halfway with and without elastic matching, and draw the feet.
fig, axes = plt.subplots(1, 2, figsize=(10, 3.2), sharey=True)
for ax, method in zip(axes, ["linear", "features"], strict=True):
    blend = motion.blend_motions(a, b, t=0.5, method=method)
    gait = motion.analyze_gait(blend.motion)
    for foot, track in motion.foot_tracks(blend.motion).items():
        ax.plot(track.ankle[:, 2], track.ankle[:, 1], label=f"{foot} ankle",
                color="tab:blue" if foot == "L" else "tab:orange")
    ax.set_title(f"{method}: strikes {gait.sequence}, {gait.alternation_errors} double "
                 f"steps, sliding {gait.sliding:.1f} cm/s", fontsize=9)
    ax.set_xlabel("forward (cm)")
    print(f"{method:9s} strikes {gait.sequence:10s} alternation errors "
          f"{gait.alternation_errors}, sliding {gait.sliding:.1f} cm/s")
axes[0].set_ylabel("ankle height (cm)")
axes[1].legend(fontsize=8)
fig.tight_layout()

if len(sys.argv) > 1:
    fig.savefig(Path(sys.argv[1]) / "motion_blend.png", dpi=80)
