"""Motion clips in a collection: their joint-space curves (paper §4, Remark 9).

The distance between two clips is the elastic distance of their joint-space curves
(``morph_app.motion.to_joint_space``: unwrapped joint angles in radians, parameter = time
over duration) after time alignment, which is what ``match`` solves for; feature times
given as landmarks (label → time parameter) guide that alignment. The representation is
translation invariant (the SRV), so the whole-turn branch shift that ``align_motions``
applies to one clip of a pair changes no distance and is not needed here. The mean of
clips is :mod:`.clip_mean`.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..core.curve import Curve
from ..core.errors import InputError

__all__ = ["clip_curves", "feature_landmarks"]


def clip_curves(clips: Sequence, names: Sequence[str]) -> list[Curve]:
    """Joint-space curves of ``clips`` (open, ``d`` = rotation channels), one skeleton.

    Raises
    ------
    InputError
        Clips on different skeletons (named, with the difference), or a clip that cannot
        be a curve (fewer than 2 frames, no rotation channels).
    """
    from ..motion.representation import to_joint_space

    first = clips[0]
    curves = []
    for clip, name in zip(clips, names, strict=True):
        diff = first.skeleton.difference(clip.skeleton)
        if diff is not None:
            raise InputError(f"{name} has another skeleton than {names[0]}: {diff}")
        try:
            curves.append(to_joint_space(clip).curve())
        except InputError as exc:
            raise InputError(f"{name}: {exc}") from None
    return curves


def feature_landmarks(clip, count: int = 3, prefix: str = "step") -> dict[str, float]:
    """Knee-crossing feature times of a walk as collection landmarks.

    Returns ``{"step1": p1, "step2": p2, …}`` with ``p`` the time parameters in [0, 1]
    (``morph_app.motion.detect_knee_crossings``): the k-th step of every clip shares a
    label, so a pair of clips is aligned step to step.
    """
    from ..motion.features import detect_knee_crossings

    feats = detect_knee_crossings(clip, count)
    return {f"{prefix}{k + 1}": float(p) for k, p in enumerate(feats.params)}
