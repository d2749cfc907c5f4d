"""Clips in collections: joint-space distances after time alignment, and a mean walk."""

import numpy as np
import pytest

from morph_app import InputError
from morph_app.collections import distance_matrix, feature_landmarks, mean_clip, nearest
from morph_app.core.match import match
from morph_app.motion import generate_walk, to_joint_space

N = 60


@pytest.fixture(scope="module")
def walks():
    params = [dict(cadence=100.0), dict(cadence=120.0), dict(cadence=105.0, step_length=75.0),
              dict(cadence=110.0, delay=0.4)]
    return [generate_walk(n_steps=6, seed=k, **p).motion for k, p in enumerate(params)]


def test_clip_distances_are_joint_space_match_distances(walks):
    D = distance_matrix(walks, n_samples=N, jobs=1)
    curves = [to_joint_space(w).curve() for w in walks]
    for i in range(4):
        for j in range(i + 1, 4):
            assert D[i, j] == pytest.approx(match(curves[i], curves[j], n_samples=N).distance,
                                            rel=1e-12)
    hits = nearest(walks[0], walks[1:], k=1, n_samples=N, jobs=1)
    assert hits[0].index == int(np.argmin(D[0, 1:]))


def test_feature_times_guide_the_alignment(walks):
    labels = [feature_landmarks(w, count=2) for w in walks]
    assert all(set(lab) == {"step1", "step2"} for lab in labels)
    D = distance_matrix(walks[:2], landmarks=labels[:2], lam=50.0, n_samples=N, jobs=1)
    a, b = (to_joint_space(w).curve() for w in walks[:2])
    lm = [(labels[0][k], labels[1][k]) for k in ("step1", "step2")]
    assert D[0, 1] == pytest.approx(match(a, b, landmarks=lm, lam=50.0, n_samples=N).distance,
                                    rel=1e-12)


def test_clips_and_curves_do_not_mix(walks):
    with pytest.raises(InputError, match="mixes motion clips and curves"):
        distance_matrix([walks[0], np.eye(3)], jobs=1)


def test_mean_walk(walks):
    res = mean_clip(walks[:3], n_samples=N, jobs=1, tol=1e-3)
    clip = res.clip
    assert clip.duration == pytest.approx(np.mean([w.duration for w in walks[:3]]), rel=0.05)
    assert clip.skeleton.difference(walks[0].skeleton) is None
    assert np.all(np.diff(res.times) >= 0)
    # the mean walk is central: nearer the walks on average than they are to each other
    back = to_joint_space(clip).curve()
    curves = [to_joint_space(w).curve() for w in walks[:3]]
    to_mean = np.mean([match(back, c, n_samples=N).distance for c in curves])
    between = np.mean([match(curves[i], curves[j], n_samples=N).distance
                       for i in range(3) for j in range(i + 1, 3)])
    assert to_mean < between


def test_mean_of_one_walk_repeated_is_that_walk(walks):
    walk = walks[1]
    res = mean_clip([walk] * 3, n_samples=walk.n_frames, jobs=1)  # grid = the frames
    assert res.mean.converged and np.max(res.mean.distances) < 1e-6
    a = to_joint_space(walk).angles
    b = to_joint_space(res.clip).angles
    assert b.shape == a.shape
    assert np.max(np.abs(a - b)) < 1e-6  # radians
