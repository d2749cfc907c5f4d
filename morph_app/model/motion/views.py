"""What Motion mode's views draw, as plain arrays (Qt-free): figures, contacts, time warps.

A :class:`ClipFigure` is one clip's joint positions, hierarchy, frame rate and foot
contacts (``(start_frame, end_frame, foot)`` triples, frames inclusive), the shape the
skeleton views and timelines take. :class:`PlaybackTimes` says, for every frame of a
blend, which instant of clip A and of clip B it blends: the maps from the shared
playhead (the blend's clock) to each clip's own time, and the time warp the timelines
plot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.errors import InputError

__all__ = ["ClipFigure", "clip_figure", "figure_joints", "contact_triples", "PlaybackTimes",
           "playback_times", "WarpCurve", "warp_curve"]


@dataclass(frozen=True, eq=False)
class ClipFigure:
    """One clip as the views draw it.

    Attributes
    ----------
    name : str
    positions : (F, J, 3) array
        World joint positions, BVH axes (y up), the body's carrier first (joints above it,
        a static reference root, are not drawn: :func:`figure_joints`).
    parents : (J,) int array
    fps : float
    contacts : tuple of (int, int, str)
        Foot contacts, frames inclusive; empty where the rig's feet are not known.
    feet : dict
        ``{"L": joint, "R": joint}``, the ankle of each foot (empty without feet).
    contact_note : str
        Why there are no contacts (empty when there are).
    """

    name: str
    positions: np.ndarray
    parents: np.ndarray
    fps: float
    contacts: tuple = ()
    feet: dict | None = None
    contact_note: str = ""

    @property
    def n_frames(self) -> int:
        return self.positions.shape[0]

    @property
    def duration(self) -> float:
        return (self.n_frames - 1) / self.fps


def contact_triples(contacts) -> tuple[tuple[int, int, str], ...]:
    """``Contacts`` (both feet's masks) as ``(start, end, side)`` triples, frames inclusive."""
    from ...motion.contacts import intervals

    return tuple((int(a), int(b), c.side) for c in contacts for a, b in intervals(c.mask))


def clip_figure(name: str, motion, feet=None, contacts=None) -> ClipFigure:
    """The figure of ``motion`` (a :class:`~morph_app.motion.Motion`).

    Parameters
    ----------
    name : str
    motion : Motion
    feet : (left, right) joint names, optional
        For rigs whose feet are not named like ``LeftFoot``.
    contacts : Contacts, optional
        Already detected (a blend's); detected here otherwise.
    """
    from ...motion import detect_contacts, find_legs, forward_kinematics

    kin = forward_kinematics(motion)
    order, parents = figure_joints(motion, feet)
    where = {k: i for i, k in enumerate(order)}
    note, feet_joints = "", {}
    triples: tuple[tuple[int, int, str], ...] = ()
    try:
        legs = find_legs(motion.skeleton, feet)
        if contacts is None and motion.n_frames >= 2:
            contacts = detect_contacts(motion, legs=legs, kin=kin)
        if contacts is not None:
            triples = contact_triples(contacts)
        feet_joints = {leg.side: where[leg.foot] for leg in legs if leg.foot in where}
    except InputError as exc:  # a rig without recognisable feet still plays
        note = str(exc)
    return ClipFigure(name, kin.positions[:, order], parents, 1.0 / motion.frame_time,
                      triples, feet_joints, note)


def figure_joints(motion, feet=None) -> tuple[list[int], np.ndarray]:
    """Which joints a figure draws, the body's carrier first, and their parents.

    A static reference root above the hips (:func:`~morph_app.motion.rig.find_carrier`)
    is no part of the body: it and the other joints above the carrier are left out (a
    bone from the floor's origin to the walking hips is no bone), so the figure's first
    joint is the one that moves the body, which the views follow and centre.

    Returns
    -------
    order : list of int
        Skeleton joint indices in drawing order (parents first).
    parents : (len(order),) int array
        Each drawn joint's parent as an index into ``order``, ``-1`` for a figure root.
    """
    from ...motion.rig import find_carrier

    sk = motion.skeleton
    carrier = find_carrier(motion, feet)
    above = set()
    k = sk.joints[carrier].parent
    while k >= 0:
        above.add(k)
        k = sk.joints[k].parent
    order = [carrier] + [k for k in range(len(sk.joints)) if k != carrier and k not in above]
    where = {k: i for i, k in enumerate(order)}
    parents = np.array([where.get(sk.joints[k].parent, -1) if k != carrier else -1
                        for k in order], dtype=int)
    return order, parents


@dataclass(frozen=True, eq=False)
class PlaybackTimes:
    """Per blend frame: its time and the times of A and B it blends (all seconds).

    Attributes
    ----------
    shared : (F,) array
        The blend's frame times, strictly increasing (the playhead's clock).
    a, b : (F,) arrays
        Clip A's and clip B's time at each, nondecreasing; for loops unwrapped (they may
        pass the loop's end: take them modulo the period).
    period_a, period_b : float or None
        Each loop's period in seconds (cyclic alignments), else None.
    """

    shared: np.ndarray
    a: np.ndarray
    b: np.ndarray
    period_a: float | None = None
    period_b: float | None = None

    @property
    def duration(self) -> float:
        return float(self.shared[-1])


def playback_times(result) -> PlaybackTimes:
    """From a :class:`~morph_app.motion.BlendResult`: which instants of A and B each blend
    frame shows (its ``frames_a``, ``frames_b`` in seconds of each clip)."""
    al = result.alignment
    fa, fb = al.frame_times
    n = result.motion.n_frames
    shared = np.arange(n) * result.motion.frame_time
    a = np.maximum.accumulate(np.asarray(result.frames_a, float) * fa)
    b = np.maximum.accumulate(np.asarray(result.frames_b, float) * fb)
    if n < 2:  # one frame: a map needs two points
        shared = np.array([0.0, max(result.motion.frame_time, 1e-9)])
        a, b = np.repeat(a[:1], 2), np.repeat(b[:1], 2)
    if al.cyclic:
        na, nb = al.frames
        return PlaybackTimes(shared, a, b, na * fa, nb * fb)
    return PlaybackTimes(shared, a, b)


@dataclass(frozen=True, eq=False)
class WarpCurve:
    """The time warp φ of an alignment in seconds: ``b[i]`` of clip B matches ``a[i]`` of
    clip A ((n,) arrays, nondecreasing)."""

    a: np.ndarray
    b: np.ndarray


def warp_curve(alignment) -> WarpCurve:
    """An :class:`~morph_app.motion.Alignment`'s warp, in seconds of each clip."""
    fa, fb = alignment.frame_times
    return WarpCurve(alignment.frames_a() * fa, alignment.frames_b() * fb)
