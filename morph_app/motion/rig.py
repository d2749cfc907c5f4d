"""Finding the legs of any rig: feet by name pattern or by hand, knees and hips by hierarchy.

CMU (``LeftFoot``), Mixamo (``mixamorig:LeftFoot``), MotionBuilder, Blender (``foot.L``,
``Foot_L``), 3ds Max Biped (``Bip01 L Foot``) and mocap exports (``LeftAnkle``, ``l_ankle``)
all name the feet differently; what they share is the chain hip → knee → foot, so only the
feet are looked up by name (or given, e.g. ``--feet LeftFoot,RightFoot``) and the knee and
hip are the foot's parent and grandparent.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError
from .skeleton import Motion, Skeleton, strip_namespace

__all__ = ["Leg", "Legs", "find_legs", "parse_feet_spec", "find_carrier", "common_carrier",
           "STATIC_TOLERANCE"]

STATIC_TOLERANCE = 1e-6  # a channel that varies less than this over a clip is static

_FOOT_WORDS = ("foot", "ankle")
_TOE_WORDS = ("toe", "toes", "toebase", "ball", "toe base")


@dataclass(frozen=True)
class Leg:
    """One leg as joint indices.

    Attributes
    ----------
    side : str
        ``"L"`` or ``"R"``.
    hip, knee, foot : int
        The thigh's joint, the knee (shin) joint and the ankle (foot) joint.
    toe : int or None
        A child of the foot named like a toe, if any (for foot heights).
    """

    side: str
    hip: int
    knee: int
    foot: int
    toe: int | None


@dataclass(frozen=True)
class Legs:
    """Both legs of a skeleton (``left``, ``right``)."""

    left: Leg
    right: Leg

    def __iter__(self):
        return iter((self.left, self.right))


def _words(name: str) -> str:
    """Lower case, namespace removed, camel case and separators split into spaces."""
    plain = strip_namespace(name)
    spaced = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", " ", plain)
    return " ".join(re.split(r"[^a-z0-9]+", spaced.lower())).strip()


def _side_of(words: str, part_words: tuple[str, ...]) -> str | None:
    """``"L"``/``"R"`` if ``words`` names a left/right ``part`` (e.g. foot), else None."""
    tokens = words.split()
    joined = "".join(tokens)
    if not any(p in tokens or joined.endswith(p) or joined.startswith(p) for p in part_words):
        return None
    for side, names in (("L", ("left", "l", "lft")), ("R", ("right", "r", "rt", "rgt"))):
        if any(t in names for t in tokens):
            return side
        for p in part_words:
            if joined in (names[0] + p, names[1] + p, p + names[1], p + names[0]):
                return side
    return None


def _is_part(words: str, part_words: tuple[str, ...]) -> bool:
    tokens = words.split()
    joined = "".join(tokens)
    return any(p in tokens or p in joined for p in part_words)


def parse_feet_spec(spec: str) -> tuple[str, str]:
    """``"LEFT,RIGHT"`` (two joint names) → ``(left, right)``."""
    parts = [p.strip() for p in str(spec).split(",")]
    if len(parts) != 2 or not all(parts):
        raise InputError(f"--feet expects two joint names LEFT,RIGHT, got {spec!r}")
    return parts[0], parts[1]


def _leg(sk: Skeleton, side: str, foot: int) -> Leg:
    knee = sk.joints[foot].parent
    hip = sk.joints[knee].parent if knee >= 0 else -1
    if knee < 0 or hip < 0:
        raise InputError(f"foot joint {sk.joints[foot].name!r} needs a knee and a hip above "
                         "it (two parent joints)")
    toe = next((k for k, j in enumerate(sk.joints)
                if j.parent == foot and _is_part(_words(j.name), _TOE_WORDS)), None)
    if toe is None:  # a single child of the foot is its toe whatever it is called
        kids = [k for k, j in enumerate(sk.joints) if j.parent == foot]
        toe = kids[0] if len(kids) == 1 else None
    return Leg(side, hip, knee, foot, toe)


def find_legs(skeleton: Skeleton, feet: tuple[str, str] | str | None = None) -> Legs:
    """Both legs of ``skeleton``.

    Parameters
    ----------
    skeleton : Skeleton
    feet : (left, right) joint names, ``"LEFT,RIGHT"`` or None
        The ankle joints; by default found by name (``LeftFoot``, ``mixamorig:LeftFoot``,
        ``foot.L``, ``Bip01 L Foot``, ``l_ankle``, …).

    Raises
    ------
    InputError
        Naming the joints that are missing or ambiguous, and how to give them.
    """
    sk = skeleton
    if feet is not None:
        left, right = parse_feet_spec(feet) if isinstance(feet, str) else feet
        found = {}
        for side, name in (("L", left), ("R", right)):
            try:
                found[side] = sk.index(name)
            except InputError:
                found[side] = sk.find(name)
    else:
        found = {}
        for side in ("L", "R"):
            hits = [k for k, j in enumerate(sk.joints)
                    if _side_of(_words(j.name), _FOOT_WORDS) == side]
            if not hits:
                raise InputError("cannot tell which joints are the feet (no joint is named "
                                 "like LeftFoot/RightFoot); name them with --feet LEFT,RIGHT")
            # of nested matches (Foot above Foot_End), the one nearest the root is the ankle
            found[side] = min(hits)
    if found["L"] == found["R"]:
        raise InputError("the left and right foot are the same joint")
    return Legs(_leg(sk, "L", found["L"]), _leg(sk, "R", found["R"]))


def _ancestors(sk: Skeleton, k: int) -> set[int]:
    """``k`` and every joint above it."""
    out = set()
    while k >= 0:
        out.add(k)
        k = sk.joints[k].parent
    return out


def _is_static(motion: Motion, k: int) -> bool:
    sk = motion.skeleton
    start = sk.channel_start[k]
    cols = motion.channels[:, start:start + len(sk.joints[k].channels)]
    return cols.size == 0 or float(np.ptp(cols, axis=0).max()) <= STATIC_TOLERANCE


def find_carrier(motion: Motion, feet=None) -> int:
    """The joint that moves the body: the root, unless the root is a static reference.

    Game and MotionBuilder rigs often put a reference joint (``joint_Root``,
    ``Reference``) above the hips that never moves; heading and root motion must then be
    read from the joint below it that does. Going down from the root while the joint's
    channels are constant over the clip, the next joint is the child whose subtree holds
    both legs (or, for a rig without recognisable legs, the child with the most joints
    below it); the first joint that moves is the carrier.

    Parameters
    ----------
    motion : Motion
    feet : (left, right) or "LEFT,RIGHT", optional
        Ankle joints, for rigs whose feet are not recognised by name.

    Returns
    -------
    int
        The carrier's joint index (0, the root, when nothing moves).
    """
    sk = motion.skeleton
    children: dict[int, list[int]] = {k: [] for k in range(len(sk.joints))}
    for k, j in enumerate(sk.joints):
        if j.parent >= 0:
            children[j.parent].append(k)
    try:
        legs = find_legs(sk, feet)
        above_hips = _ancestors(sk, legs.left.hip) & _ancestors(sk, legs.right.hip)
    except InputError:
        above_hips = None
    size = np.ones(len(sk.joints), int)
    for k in range(len(sk.joints) - 1, 0, -1):
        size[sk.joints[k].parent] += size[k]
    k = 0
    while _is_static(motion, k):
        kids = children[k]
        if above_hips is not None:
            kids = [c for c in kids if c in above_hips]
        if not kids:
            return 0
        k = max(kids, key=lambda c: size[c])
    return k


def common_carrier(a: Motion, b: Motion, feet=None) -> int:
    """The carrier both clips are blended on: the clips' own when they agree, else the
    one above the other (where one clip's reference root moves, the root carries both)."""
    ca, cb = find_carrier(a, feet), find_carrier(b, feet)
    if ca == cb:
        return ca
    sk = a.skeleton
    if ca in _ancestors(sk, cb):
        return ca
    if cb in _ancestors(sk, ca):
        return cb
    return 0
