"""What Motion mode's views draw, as plain arrays (Qt-free): figures, contacts, time warps.

A :class:`ClipFigure` is one clip's joint positions, hierarchy, frame rate and foot
contacts (``(start_frame, end_frame, foot)`` triples, frames inclusive), with its colour and
time map: the one type the skeleton views and timelines take, validated once.
:class:`PlaybackTimes` says, for every frame of a blend, which instant of clip A and of
clip B it blends: the maps from the shared playhead (the blend's clock) to each clip's own
time, and the time warp the timelines plot.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ...core.errors import InputError

__all__ = ["Contact", "contact_intervals", "frame_at", "ClipFigure", "clip_figure",
           "figure_joints", "contact_triples", "PlaybackTimes",
           "playback_times", "WarpCurve", "warp_curve"]


class Contact(NamedTuple):
    """A foot on the ground from frame ``start`` through frame ``end`` (inclusive)."""

    start: int
    end: int
    foot: str


def contact_intervals(contacts: Sequence, n_frames: int) -> list[Contact]:
    """Validated contacts from plain ``(start_frame, end_frame, foot_name)`` triples.

    Parameters
    ----------
    contacts : sequence of (int, int, str) or of Contact
        Frames are inclusive, ``0 <= start <= end < n_frames``.
    n_frames : int
        Frames of the clip.

    Returns
    -------
    list of Contact
    """
    out = []
    for item in contacts:
        try:
            start, end, foot = item
        except (TypeError, ValueError):
            raise InputError(f"a contact is (start_frame, end_frame, foot), got {item!r}"
                             ) from None
        if int(start) != start or int(end) != end:
            raise InputError(f"contact frames must be whole numbers, got {item!r}")
        if not 0 <= start <= end < n_frames:
            raise InputError(f"contact {item!r} is not within frames 0..{n_frames - 1} "
                             "(start <= end, both inclusive)")
        out.append(Contact(int(start), int(end), str(foot)))
    return out


def frame_at(time: float, fps: float, n_frames: int) -> int:
    """The frame shown at ``time`` seconds of a clip: the last frame that has started.

    Frame ``k`` starts at ``k / fps``; times before 0 show frame 0 and times past the end
    the last frame. A tiny tolerance keeps ``k / fps`` itself on frame ``k`` despite
    rounding.

    >>> frame_at(0.1, 30.0, 100), frame_at(99.0, 30.0, 100), frame_at(-1.0, 30.0, 100)
    (3, 99, 0)
    """
    if n_frames < 1:
        raise InputError("a clip needs at least one frame")
    if not fps > 0:
        raise InputError(f"fps must be > 0, got {fps}")
    k = int(np.floor(float(time) * fps + 1e-6))
    return min(max(k, 0), n_frames - 1)


@dataclass(frozen=True, eq=False)
class ClipFigure:
    """One clip as the views draw it (the skeleton views, the timelines), as plain arrays.

    Parameters
    ----------
    name : str
        Shown next to the figure, e.g. ``"A"``, ``"B"``, ``"blend"``.
    positions : (F, J, 3) array
        World joint positions per frame, BVH axes (y up, z forward), the body's carrier
        first (joints above it, a static reference root, are not drawn:
        :func:`figure_joints`).
    parents : (J,) int array
        Parent of each joint, ``-1`` for the root(s); parents come before children.
    fps : float
        Frames per second.
    contacts : sequence of (start_frame, end_frame, foot_name)
        Foot contacts, frames inclusive; empty where the rig's feet are not known. Stored
        as a tuple of :class:`Contact`.
    feet : mapping of str to int
        The joint that marks each foot named in ``contacts`` (the ankle), e.g.
        ``{"L": joint, "R": joint}``; empty without feet.
    color : (3,) or (4,) RGB(A) floats in [0, 1]
        Stored as RGBA.
    time_map : callable, optional
        Playhead time to this clip's time (identity when omitted), e.g. a
        :class:`~morph_app.gui.motion.playhead.TimeMap`.
    contact_note : str
        Why there are no contacts (empty when there are).
    """

    name: str
    positions: np.ndarray
    parents: np.ndarray
    fps: float
    contacts: Sequence = ()
    feet: Mapping[str, int] = field(default_factory=dict)
    color: tuple = (0.25, 0.25, 0.30, 1.0)
    time_map: Callable[[float], float] | None = None
    contact_note: str = ""

    def __post_init__(self):
        pos = np.asarray(self.positions, dtype=float)
        if pos.ndim != 3 or pos.shape[2] != 3 or pos.shape[0] < 1 or pos.shape[1] < 1:
            raise InputError(f"clip {self.name!r}: positions must be (frames, joints, 3), "
                             f"got shape {pos.shape}")
        if not np.all(np.isfinite(pos)):
            raise InputError(f"clip {self.name!r}: positions must be finite")
        par = np.asarray(self.parents)
        n_j = pos.shape[1]
        if par.shape != (n_j,) or not np.issubdtype(par.dtype, np.integer):
            raise InputError(f"clip {self.name!r}: parents must be {n_j} integers, "
                             f"got {par.shape} {par.dtype}")
        if np.any((par >= np.arange(n_j)) | (par < -1)):
            raise InputError(f"clip {self.name!r}: each parent must be -1 or an earlier joint")
        if not (np.isfinite(self.fps) and self.fps > 0):
            raise InputError(f"clip {self.name!r}: fps must be > 0, got {self.fps}")
        contacts = contact_intervals(self.contacts, pos.shape[0])
        feet = {str(k): int(v) for k, v in dict(self.feet or {}).items()}
        for c in contacts:
            if c.foot not in feet:
                raise InputError(f"clip {self.name!r}: contact foot {c.foot!r} has no joint "
                                 f"in feet {sorted(feet)}")
        for foot, j in feet.items():
            if not 0 <= j < n_j:
                raise InputError(f"clip {self.name!r}: foot {foot!r} joint {j} is not one of "
                                 f"the {n_j} joints")
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "parents", par.astype(int))
        object.__setattr__(self, "fps", float(self.fps))
        object.__setattr__(self, "contacts", tuple(contacts))
        object.__setattr__(self, "feet", feet)
        color = np.asarray(self.color, dtype=float).reshape(-1)
        if len(color) not in (3, 4) or np.any((color < 0) | (color > 1)):
            raise InputError(f"clip {self.name!r}: color must be RGB or RGBA floats in "
                             f"[0, 1], got {self.color!r}")
        object.__setattr__(self, "color", tuple(np.append(color, 1.0)[:4].tolist()))

    @property
    def n_frames(self) -> int:
        return self.positions.shape[0]

    @property
    def duration(self) -> float:
        return (self.n_frames - 1) / self.fps

    def frame_at(self, time: float) -> int:
        """The frame shown at playhead ``time`` (seconds)."""
        local = time if self.time_map is None else self.time_map(time)
        return frame_at(local, self.fps, self.n_frames)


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
                      triples, feet_joints, contact_note=note)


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
