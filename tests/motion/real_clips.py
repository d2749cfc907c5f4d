"""Real capture for the motion tests, and honest ways to derive test pairs from it.

``tests/data/cmu_07_01_walk_30fps.bvh`` is CMU subject 7 trial 1 (see
``tests/data/NOTICE.md``). Pairs are cut from it (two overlapping segments of one
recording, as an animator blends takes), resampled through a known time warp, renamed
(a namespace prefix), or made into a loop — the ground truth is then known exactly.
"""

from pathlib import Path

import numpy as np

from morph_app.motion.pose import channels_from_pose, pose_track, sample_quats, sample_rows
from morph_app.motion.skeleton import Joint, Motion, Skeleton

DATA = Path(__file__).resolve().parents[1] / "data"
CMU_WALK = DATA / "cmu_07_01_walk_30fps.bvh"


def segment(m: Motion, lo: int, hi: int) -> Motion:
    """Frames ``lo`` to ``hi − 1`` of ``m``."""
    return Motion(m.skeleton, m.channels[lo:hi], m.frame_time)


def time_warped(m: Motion, gamma, n_out: int, frame_time: float | None = None) -> Motion:
    """A clip whose frame k shows ``m`` at its parameter ``gamma(k / (n_out − 1))`` — the
    same poses (rotations slerped between frames) on a known time warp."""
    tr = pose_track(m)
    x = np.asarray(gamma(np.linspace(0.0, 1.0, n_out))) * (m.n_frames - 1)
    rot = sample_quats(tr.rotations, x)
    root = sample_rows(tr.root_position, x)
    rows = sample_rows(m.channels, x)
    ch = channels_from_pose(m.skeleton, rot, root, rows, reference=m.channels[0])
    return Motion(m.skeleton, ch, frame_time or m.frame_time)


def renamed(m: Motion, rename) -> Motion:
    """``m`` with every joint called ``rename(name)`` (same hierarchy and channels)."""
    sk = Skeleton(tuple(Joint(rename(j.name), j.parent, j.offset, j.channels, j.end_site)
                        for j in m.skeleton.joints))
    return Motion(sk, m.channels, m.frame_time)
