"""Regenerate the bundled motion clips in ``resources/motion/`` (deterministic).

Run ``python -m morph_app.motion.make_clips`` from the repository root. Fig. 5's pair: two
walks with different step counts, rhythm and arm swing, the second starting after a delay.
Fig. 6's pair: walks stepping over a low and a high obstacle.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .bvh import write_bvh
from .walkgen import WalkParams, generate_walk

__all__ = ["CLIPS", "make_clips", "clip_path"]

CLIPS: dict[str, WalkParams] = {
    # Fig. 5: 7 steps at 100 steps/min vs 9 quicker, shorter steps after a 1 s delay
    "walk_a": WalkParams(n_steps=7, cadence=100, step_length=68, arm_swing=15, seed=1),
    "walk_b_delayed": WalkParams(n_steps=9, cadence=124, step_length=52, arm_swing=30,
                                 delay=1.0, seed=2),
    # Fig. 6: the same walk over a 12 cm and a 30 cm obstacle (the high one slows the steps)
    "obstacle_low": WalkParams(n_steps=8, cadence=110, step_length=60, arm_swing=18,
                               obstacle_height=12, obstacle_step=4, seed=3),
    "obstacle_high": WalkParams(n_steps=8, cadence=100, step_length=64, arm_swing=24,
                                obstacle_height=30, obstacle_step=4, delay=0.4, seed=4),
}

FIG5 = ("walk_a", "walk_b_delayed")
FIG6 = ("obstacle_low", "obstacle_high")


def _resources() -> Path:
    from ..resources import resource_dir

    return resource_dir("motion")


def clip_path(name: str) -> Path:
    """Path of a bundled clip, e.g. ``clip_path("walk_a")``."""
    return _resources() / f"{name}.bvh"


def make_clips(folder: str | Path | None = None) -> list[Path]:
    """Write every clip of :data:`CLIPS` as BVH into ``folder`` (default: the resources)."""
    out = Path(folder) if folder is not None else _resources()
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, params in CLIPS.items():
        path = out / f"{name}.bvh"
        write_bvh(path, generate_walk(params).motion)
        paths.append(path)
    return paths


if __name__ == "__main__":
    for p in make_clips(sys.argv[1] if len(sys.argv) > 1 else None):
        print(p, f"{p.stat().st_size / 1024:.0f} KB")
