"""Fixtures of real capture for the motion tests (helpers in ``real_clips.py``)."""

import pytest
from real_clips import CMU_WALK

from morph_app.motion.bvh import read_bvh
from morph_app.motion.skeleton import Motion


@pytest.fixture(scope="session")
def cmu_walk() -> Motion:
    return read_bvh(CMU_WALK)
