"""The mean of motion clips: the Karcher mean of their joint-space curves, played back.

:func:`mean_clip` runs :func:`~morph_app.collections.elastic_mean` on the clips (as curves:
:func:`~morph_app.collections.motions.clip_curves`) and turns the mean curve back into a
clip on the first clip's skeleton, timed by the average of the aligned clips' times.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..core.curve import Curve
from ..core.errors import InputError

__all__ = ["MeanClip", "mean_clip"]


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
