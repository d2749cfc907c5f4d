"""Real capture for the motion tests, and honest ways to derive test pairs from it.

The clips in ``tests/data`` are CMU motion capture (see ``tests/data/NOTICE.md``): a walk
(07_01), a run (09_01), a walk with a 90° turn whose root passes gimbal lock (16_30) and
an actor getting up from a chair (111_10). Pairs are cut from them (two overlapping
segments of one recording, as an animator blends takes), resampled through a known time
warp, renamed (a namespace prefix), made into a loop, or taken from two different
recordings — the ground truth is then known exactly, or the bars of the issue apply.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from morph_app.motion.pose import channels_from_pose, pose_track, sample_quats, sample_rows
from morph_app.motion.skeleton import Joint, Motion

DATA = Path(__file__).resolve().parents[1] / "data"
CMU_WALK = DATA / "cmu_07_01_walk_30fps.bvh"


@dataclass(frozen=True)
class RealClip:
    """A shipped clip, what its file holds, and how the tests cut two takes from it.

    Attributes
    ----------
    name : str
        Test id.
    path : Path
    frames : int
        Frames in the file (the hierarchy is CMU's: 31 joints, 96 channels).
    take : int
        Take A is frames ``0 .. take − 1``.
    offset : int
        Take B is frames ``offset ..`` to the end: the takes overlap on A's frames
        ``offset .. take − 1`` (B's ``0 .. take − 1 − offset``).
    loop : (int, int) or None
        Frames ``first .. end − 1`` of one gait cycle (the frame ``end`` repeats the pose
        of ``first``), for the cyclic test; None for clips that do not repeat.
    """

    name: str
    path: Path
    frames: int
    take: int
    offset: int
    loop: tuple[int, int] | None = None


CLIPS = {c.name: c for c in (
    RealClip("walk_07_01", CMU_WALK, 79, 60, 15, (16, 49)),
    RealClip("run_09_01", DATA / "cmu_09_01_run_30fps.bvh", 36, 27, 8, (12, 34)),
    RealClip("turn_16_30", DATA / "cmu_16_30_walk_turn_30fps.bvh", 66, 50, 16),
    RealClip("stand_up_111_10", DATA / "cmu_111_10_stand_up_30fps.bvh", 55, 42, 13),
)}


def segment(m: Motion, lo: int, hi: int) -> Motion:
    """Frames ``lo`` to ``hi − 1`` of ``m``."""
    return Motion(m.skeleton, m.channels[lo:hi], m.frame_time)


def takes(m: Motion, clip: RealClip) -> tuple[Motion, Motion]:
    """The two overlapping takes of ``clip`` (see :class:`RealClip`)."""
    return segment(m, 0, clip.take), segment(m, clip.offset, m.n_frames)


def in_place_loop(m: Motion, clip: RealClip) -> Motion:
    """One gait cycle of ``clip`` walking on the spot (its forward drift removed), so that
    the last frame leads into the first."""
    first, end = clip.loop
    ch = m.channels[first:end].copy()
    step = (m.channels[end, [0, 2]] - m.channels[first, [0, 2]]) / (end - first)
    ch[:, [0, 2]] -= np.outer(np.arange(end - first), step)  # root X, Z: one period's travel
    return Motion(m.skeleton, ch, m.frame_time)


def time_warped(m: Motion, gamma, n_out: int, frame_time: float | None = None) -> Motion:
    """A clip whose frame k shows ``m`` at its parameter ``gamma(k / (n_out − 1))`` — the
    same poses (rotations slerped between frames) on a known time warp."""
    tr = pose_track(m)
    x = np.asarray(gamma(np.linspace(0.0, 1.0, n_out))) * (m.n_frames - 1)
    rot = sample_quats(tr.rotations, x)
    root = sample_rows(tr.root_position, x)
    rows = sample_rows(m.channels, x)
    ch = channels_from_pose(m.skeleton, rot, root, rows, reference=m.channels[0],
                            carrier=tr.carrier)
    return Motion(m.skeleton, ch, frame_time or m.frame_time)


def renamed(m: Motion, rename) -> Motion:
    """``m`` with every joint called ``rename(name)`` (same hierarchy and channels)."""
    sk = m.skeleton.with_joints(tuple(
        Joint(rename(j.name), j.parent, j.offset, j.channels, j.end_site)
        for j in m.skeleton.joints))
    return Motion(sk, m.channels, m.frame_time)
