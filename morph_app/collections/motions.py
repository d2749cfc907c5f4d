"""Motion clips in a collection: their joint-space curves (paper §4, Remark 9).

The distance between two clips is the elastic distance of their joint-space curves
(``morph_app.motion.to_joint_space``: unwrapped joint angles in radians, parameter = time
over duration) after time alignment, which is what ``match`` solves for; feature times
given as landmarks (label → time parameter) guide that alignment. The representation is
translation invariant (the SRV), so the whole-turn branch shift that ``align_motions``
applies to one clip of a pair changes no distance and is not needed here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..core.curve import Curve
from ..core.errors import InputError

__all__ = ["clip_curves", "feature_landmarks", "MeanClip", "mean_clip"]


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


@dataclass(frozen=True)
class MeanClip:
    """A mean motion: the Karcher mean of the clips' joint-space curves, played back.

    Attributes
    ----------
    clip : Motion
        On the first clip's skeleton, at the mean frame time and mean duration.
    mean : ElasticMean
        The shape-space mean of the joint-space curves (``mean.warps[i]`` maps the mean's
        time parameter to clip ``i``'s).
    times : (M + 1,) array
        When each grid point of the mean plays (seconds): the average of the clips' times
        at the aligned instants.
    """

    clip: object
    mean: object
    times: np.ndarray


def _branch_shift(reference: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """``angles`` shifted by whole turns per channel onto the reference's branch."""
    turns = np.round((reference.mean(axis=0) - angles.mean(axis=0)) / (2 * np.pi))
    return angles + 2 * np.pi * turns


def mean_clip(clips: Sequence, *, landmarks=None, **kwargs) -> MeanClip:
    """The mean of aligned motion clips (issue 19, item 3).

    The shape is :func:`~morph_app.collections.elastic_mean` of the joint-space curves (time
    aligned, with feature times as landmarks where given); it is played at the clips'
    average joint-space length and centroid, its grid point ``s`` at the average of the
    times ``φ_i(s) · T_i`` the clips reach it, resampled at the average frame time. Position
    channels (root translation) are the average of the clips' at the aligned instants.

    Parameters
    ----------
    clips : sequence of Motion
        One skeleton (offsets may differ; the first clip's are used).
    landmarks, **kwargs
        As for :func:`~morph_app.collections.elastic_mean`.

    Returns
    -------
    MeanClip
    """
    from ..core.sampling import sample_for_matching
    from ..motion.representation import from_joint_space, to_joint_space
    from ..motion.skeleton import Motion
    from .mean import elastic_mean

    clips = list(clips)
    if not clips or not all(isinstance(c, Motion) for c in clips):
        raise InputError("mean_clip needs a non-empty list of motion clips")
    m = elastic_mean(clips, landmarks=landmarks, **kwargs)
    joints = [to_joint_space(c) for c in clips]
    ref = joints[0].angles
    grid = m.grid
    # the mean is unit length on its grid: scale by the clips' lengths on that grid
    lengths = [sample_for_matching(j.curve(), grid).scale for j in joints]
    centroids = [Curve(_branch_shift(ref, j.angles), params=j.params).centroid()
                 for j in joints]
    angles = np.mean(centroids, axis=0) + float(np.mean(lengths)) * m.mean.points
    times = np.mean([w(grid) * j.duration for w, j in zip(m.warps, joints, strict=True)],
                    axis=0)
    times = np.maximum.accumulate(times)
    trans = np.mean([_at(j.translations, w(grid)) for w, j in zip(m.warps, joints,
                                                                 strict=True)], axis=0)
    frame_time = float(np.mean([c.frame_time for c in clips]))
    n_steps = max(1, int(round(times[-1] / frame_time)))
    frame_time = times[-1] / n_steps if times[-1] > 0 else frame_time
    u = np.minimum(np.arange(n_steps + 1) * frame_time, times[-1])
    s_out = np.interp(u, times + 1e-12 * grid, grid)
    clip = from_joint_space(clips[0].skeleton, _at_grid(angles, grid, s_out),
                            _at_grid(trans, grid, s_out), frame_time)
    return MeanClip(clip=clip, mean=m, times=times)


def _at(values: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(F, k) frame rows at time parameters ``s`` (linear between frames)."""
    return _at_grid(values, np.linspace(0.0, 1.0, len(values)), s)


def _at_grid(values: np.ndarray, grid: np.ndarray, s: np.ndarray) -> np.ndarray:
    if values.shape[1] == 0:
        return np.zeros((len(s), 0))
    return np.stack([np.interp(s, grid, values[:, k]) for k in range(values.shape[1])],
                    axis=1)
