"""Skeletons and motions: the data a BVH file holds, as small immutable dataclasses."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from ..core.errors import InputError

__all__ = ["Joint", "Skeleton", "Motion", "ROTATION_CHANNELS", "POSITION_CHANNELS",
           "PositionChannels", "strip_namespace"]

ROTATION_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")
POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")


class PositionChannels(StrEnum):
    """What the position channels of a joint below the root mean.

    ``TRANSLATION`` (the default): they *are* the joint's local translation and replace its
    OFFSET, as MotionBuilder, bvhio and Bandai-Namco's exports read them (rigs that write 6
    channels on every joint store the bone vector there, equal to the OFFSET at rest).
    ``ADDED``: they are added to the OFFSET (a displacement from the rest pose), as some
    older readers do. The root's position channels are always added to its OFFSET (both
    readings agree for the usual zero root OFFSET).
    """

    TRANSLATION = "translation"
    ADDED = "added"


def strip_namespace(name: str) -> str:
    """A joint name without its namespace or path: ``"mixamorig:LeftFoot"`` → ``"LeftFoot"``.

    Exporters prefix names with a namespace (Mixamo's ``mixamorig:``, Maya's ``ns:``) or
    a DAG path (``Root|Hips``); two rigs that differ only in that prefix are the same rig.
    """
    for sep in (":", "|"):
        if sep in name:
            name = name.rsplit(sep, 1)[1]
    return name.strip() or name


@dataclass(frozen=True, eq=False)
class Joint:
    """One joint of a skeleton (a BVH ``ROOT`` or ``JOINT`` block).

    Parameters
    ----------
    name : str
    parent : int
        Index of the parent joint in :attr:`Skeleton.joints`, ``-1`` for the root.
    offset : (3,) array
        Offset from the parent joint in the parent's frame (rest pose).
    channels : tuple of str
        Channel names in file order, e.g. ``("Zrotation", "Yrotation", "Xrotation")``.
    end_site : (3,) array or None
        Offset of the ``End Site`` below this joint, if the file has one.
    """

    name: str
    parent: int
    offset: np.ndarray
    channels: tuple[str, ...]
    end_site: np.ndarray | None = None

    @property
    def rotation_order(self) -> str:
        """The rotation axes in channel order, e.g. ``"ZYX"`` (``""`` for none)."""
        return "".join(c[0] for c in self.channels if c in ROTATION_CHANNELS)


@dataclass(frozen=True, eq=False)
class Skeleton:
    """A joint hierarchy; joints are listed parents first (file order).

    Attributes
    ----------
    joints : tuple of Joint
    position_channels : PositionChannels
        How position channels below the root combine with the OFFSET (see
        :class:`PositionChannels`; irrelevant for rigs with position channels on the root
        only).
    channel_start : (J,) int array
        Column of each joint's first channel in a motion row.
    """

    joints: tuple[Joint, ...]
    position_channels: PositionChannels = PositionChannels.TRANSLATION
    channel_start: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        if not self.joints:
            raise InputError("a skeleton needs at least one joint")
        names = [j.name for j in self.joints]
        if len(set(names)) != len(names):
            dup = next(n for n in names if names.count(n) > 1)
            raise InputError(f"joint name {dup!r} appears twice in the skeleton")
        for k, j in enumerate(self.joints):
            if (k == 0) != (j.parent < 0) or j.parent >= k:
                raise InputError(f"joint {j.name!r}: parents must come before their children")
            for c in j.channels:
                if c not in ROTATION_CHANNELS + POSITION_CHANNELS:
                    raise InputError(f"joint {j.name!r}: unknown channel {c!r}")
        try:
            object.__setattr__(self, "position_channels",
                               PositionChannels(self.position_channels))
        except ValueError:
            names = ", ".join(m.value for m in PositionChannels)
            raise InputError(f"position channels must be read as one of {names}, "
                             f"got {self.position_channels!r}") from None
        counts = [len(j.channels) for j in self.joints]
        object.__setattr__(self, "channel_start", np.concatenate([[0], np.cumsum(counts)[:-1]]))

    # -- lookups ----------------------------------------------------------------------
    @property
    def names(self) -> list[str]:
        return [j.name for j in self.joints]

    @property
    def n_channels(self) -> int:
        return int(sum(len(j.channels) for j in self.joints))

    @property
    def plain_names(self) -> list[str]:
        """Joint names without namespace prefixes (see :func:`strip_namespace`)."""
        return [strip_namespace(j.name) for j in self.joints]

    def index(self, name: str) -> int:
        """Index of the joint called ``name``, exactly or without namespaces (``InputError``
        if there is none)."""
        for k, j in enumerate(self.joints):
            if j.name == name:
                return k
        plain = strip_namespace(name)
        for k, n in enumerate(self.plain_names):
            if n == plain:
                return k
        raise InputError(f"the skeleton has no joint called {name!r}")

    def find(self, *candidates: str) -> int:
        """Index of the first joint whose name, without namespace, is one of ``candidates``
        (case-insensitive)."""
        lower = {n.lower(): k for k, n in enumerate(self.plain_names)}
        for c in candidates:
            if strip_namespace(c).lower() in lower:
                return lower[strip_namespace(c).lower()]
        raise InputError(f"the skeleton has none of the joints {', '.join(candidates)}")

    @property
    def has_inner_positions(self) -> bool:
        """Whether a joint below the root has position channels."""
        return any(c in POSITION_CHANNELS for j in self.joints[1:] for c in j.channels)

    def with_joints(self, joints: tuple[Joint, ...]) -> Skeleton:
        """A skeleton of ``joints`` read with this one's position-channel convention."""
        return Skeleton(tuple(joints), self.position_channels)

    def channel_labels(self) -> list[tuple[str, str]]:
        """``(joint name, channel name)`` for every column of a motion row."""
        return [(j.name, c) for j in self.joints for c in j.channels]

    def columns(self, kind: str) -> np.ndarray:
        """Column indices of all ``"rotation"`` or all ``"position"`` channels."""
        names = ROTATION_CHANNELS if kind == "rotation" else POSITION_CHANNELS
        return np.array([k for k, (_, c) in enumerate(self.channel_labels()) if c in names],
                        dtype=int)

    def difference(self, other: Skeleton) -> str | None:
        """How ``other`` differs from this skeleton, in words; ``None`` if they match.

        Offsets (bone lengths) may differ, and names are compared without namespace
        prefixes (``mixamorig:Hips`` is ``Hips``); the joint set, the hierarchy and each
        joint's channels may not differ, since a blend pairs joints one by one.
        """
        a, b = self.plain_names, other.plain_names
        if len(a) != len(b):
            only_a = [n for n in a if n not in b]
            only_b = [n for n in b if n not in a]
            extra = []
            if only_a:
                extra.append(f"only in the first: {', '.join(only_a[:5])}")
            if only_b:
                extra.append(f"only in the second: {', '.join(only_b[:5])}")
            detail = f" ({'; '.join(extra)})" if extra else ""
            return f"the skeletons have {len(a)} and {len(b)} joints{detail}"
        if set(a) != set(b):
            only_a = [n for n in a if n not in b]
            only_b = [n for n in b if n not in a]
            return (f"joint names differ: only in the first: {', '.join(only_a[:5])}; "
                    f"only in the second: {', '.join(only_b[:5])}")
        if (self.has_inner_positions and other.has_inner_positions
                and self.position_channels is not other.position_channels):
            return (f"position channels are read as {self.position_channels.value} in the "
                    f"first and as {other.position_channels.value} in the second")
        for ja, jb, na, nb in zip(self.joints, other.joints, a, b, strict=True):
            if na != nb:
                return (f"joints are listed in a different order: {ja.name!r} in the first, "
                        f"{jb.name!r} in the second")
            if ja.parent != jb.parent:
                return f"joint {ja.name!r} has a different parent in the two skeletons"
            if ja.channels != jb.channels:
                return (f"channel layout of joint {ja.name!r} differs: "
                        f"{' '.join(ja.channels)} vs {' '.join(jb.channels)}")
        return None


@dataclass(frozen=True, eq=False)
class Motion:
    """An animation: one row of channel values (degrees, skeleton units) per frame.

    Parameters
    ----------
    skeleton : Skeleton
    channels : (F, C) array
        Channel values in file order; rotations in degrees.
    frame_time : float
        Seconds per frame.
    """

    skeleton: Skeleton
    channels: np.ndarray
    frame_time: float

    def __post_init__(self):
        ch = np.asarray(self.channels, dtype=float)
        if ch.ndim != 2 or ch.shape[1] != self.skeleton.n_channels:
            raise InputError(f"motion channels must be (frames, {self.skeleton.n_channels}); "
                             f"got shape {ch.shape}")
        if len(ch) < 1:
            raise InputError("a motion needs at least one frame")
        if not np.all(np.isfinite(ch)):
            raise InputError("motion channels contain NaN or infinity")
        if not (np.isfinite(self.frame_time) and self.frame_time > 0):
            raise InputError(f"frame time must be positive, got {self.frame_time}")
        ch.setflags(write=False)
        object.__setattr__(self, "channels", ch)
        object.__setattr__(self, "frame_time", float(self.frame_time))

    @property
    def n_frames(self) -> int:
        return len(self.channels)

    @property
    def duration(self) -> float:
        """Seconds from the first to the last frame."""
        return (self.n_frames - 1) * self.frame_time

    @property
    def times(self) -> np.ndarray:
        """(F,) time of each frame in seconds."""
        return np.arange(self.n_frames) * self.frame_time

    def channel(self, joint: str, name: str) -> np.ndarray:
        """(F,) values of one channel, e.g. ``motion.channel("Hips", "Yposition")``."""
        k = self.skeleton.index(joint)
        j = self.skeleton.joints[k]
        if name not in j.channels:
            raise InputError(f"joint {joint!r} has no channel {name!r}")
        return self.channels[:, self.skeleton.channel_start[k] + j.channels.index(name)]

    def with_channels(self, channels: np.ndarray, frame_time: float | None = None) -> Motion:
        """A motion on the same skeleton with new channel rows."""
        ft = self.frame_time if frame_time is None else frame_time
        return Motion(self.skeleton, channels, ft)
