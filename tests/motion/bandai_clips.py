"""The Bandai-Namco clips (CC BY-NC 4.0, ``tests/data/bandai_namco/README.md``).

A second rig family: 22 joints under a static reference root, six channels on every
joint, the position channels holding each joint's local translation. The folder may be
left out of a commercial redistribution; the tests that need it are then skipped.
"""

from pathlib import Path

import pytest

from morph_app.motion.bvh import read_bvh

BANDAI = Path(__file__).resolve().parents[1] / "data" / "bandai_namco"
BN_WALK = BANDAI / "bn_walk_normal_001_100f.bvh"
BN_WALK_HAPPY = BANDAI / "bn_walk_happy_002_100f.bvh"
BN_RUN = BANDAI / "bn_run_active_001.bvh"

needs_bandai = pytest.mark.skipif(not BN_WALK.exists(),
                                  reason="tests/data/bandai_namco is not shipped here")


def bandai(path: Path, **kw):
    return read_bvh(path, **kw)
