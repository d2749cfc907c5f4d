"""Fixtures of real capture for the motion tests (helpers in ``real_clips.py``)."""

import pytest
from real_clips import CLIPS, CMU_WALK, RealClip

from morph_app.motion.bvh import read_bvh
from morph_app.motion.skeleton import Motion


@pytest.fixture(scope="session")
def cmu_walk() -> Motion:
    return read_bvh(CMU_WALK)


@pytest.fixture(scope="session")
def real_motions() -> dict[str, Motion]:
    """Every shipped clip, read once, by :data:`real_clips.CLIPS` name."""
    return {name: read_bvh(c.path) for name, c in CLIPS.items()}


@pytest.fixture(scope="session", params=list(CLIPS), ids=list(CLIPS))
def real_clip(request, real_motions) -> tuple[RealClip, Motion]:
    """Each shipped clip in turn: its description and its motion."""
    return CLIPS[request.param], real_motions[request.param]
