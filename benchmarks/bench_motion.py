"""Blend quality and cost of the four methods, on real capture and on procedural walks.

For each case and method (t = 0.5) it reports:

- **warp error**: median and largest |φ − truth| in frames of B, where the truth is known
  (two offset takes of one recording; a clip against itself through a known time warp;
  for the Fig. 5 pair the generator's knee-crossing times); "-" for two different
  recordings (no truth);
- **acc ratio**: the blend's largest joint angular acceleration over the larger of the
  inputs' (``metrics.acceleration_report``; above 2 is a pop);
- **drift**: the blend's largest deviation (°) from the inputs where they agree within
  0.5° (above 1° is drift);
- **displacement**: the root's net horizontal (X, Z) travel of the blend and, in
  brackets, of the two inputs over the aligned span;
- **contacts**: share of foot-frames in contact, blend (inputs);
- **align / blend s**: median wall times (noisy on a shared machine: rerun on a quiet one).

The real clips are the four CMU recordings in ``tests/data`` (``NOTICE.md`` there): a walk
(07_01), a run (09_01), a walk with a 90° turn whose root passes gimbal lock (16_30) and
getting up from a chair (111_10); each gives two offset takes and a known warp, and the
walk is blended with the run and with the turn.

Run: ``python benchmarks/bench_motion.py`` (prints markdown; ``--quick`` runs one repeat).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine, median_time, table  # noqa: E402

from morph_app.motion import align_motions, blend_motions  # noqa: E402
from morph_app.motion.bvh import read_bvh  # noqa: E402
from morph_app.motion.contacts import detect_contacts  # noqa: E402
from morph_app.motion.make_clips import CLIPS, FIG5, clip_path  # noqa: E402
from morph_app.motion.metrics import (  # noqa: E402
    acceleration_report,
    net_displacement,
    pose_difference,
)
from morph_app.motion.pose import align_to, pose_track, retime, sample_quats  # noqa: E402
from morph_app.motion.skeleton import Motion  # noqa: E402
from morph_app.motion.walkgen import generate_walk  # noqa: E402

METHODS = ["linear", "elastic", "reparam", "features"]
DATA = Path(__file__).resolve().parents[1] / "tests" / "data"
# (label, file, take A's frames, take B's first frame): the takes of tests/motion/real_clips
REAL = [("CMU 07_01 walk", "cmu_07_01_walk_30fps.bvh", 60, 15),
        ("CMU 09_01 run", "cmu_09_01_run_30fps.bvh", 27, 8),
        ("CMU 16_30 walk, 90° turn", "cmu_16_30_walk_turn_30fps.bvh", 50, 16),
        ("CMU 111_10 getting up", "cmu_111_10_stand_up_30fps.bvh", 42, 13)]


def _segment(m: Motion, lo: int, hi: int) -> Motion:
    return Motion(m.skeleton, m.channels[lo:hi], m.frame_time)


def _gamma(u):
    return u + 0.07 * np.sin(2 * np.pi * u)


def _known_warp(m: Motion):
    """``m`` through the warp γ (14 % more frames), and truth(a_frames) → B frames."""
    n = int(round(1.14 * m.n_frames))
    u = np.linspace(0, 1, n)
    return retime(m, _gamma(u)), \
        lambda fa: np.interp(fa / (m.n_frames - 1), _gamma(u), u) * (n - 1)


def _unknown(fa):
    return np.full(np.shape(fa), np.nan)


def cases():
    """(name, a, b, options, truth) with truth(a_frames) → B frames (NaN: unknown)."""
    real = {}
    for label, name, take, offset in REAL:
        m = real[label] = read_bvh(DATA / name)
        seconds = offset * m.frame_time
        yield (f"real: offset takes ({label}, {seconds:.2g} s apart)", _segment(m, 0, take),
               _segment(m, offset, m.n_frames), {"free_ends": True},
               lambda fa, offset=offset: fa - offset)
        b, truth = _known_warp(m)
        yield f"real: known time warp ({label})", m, b, {}, truth
    walk, run, turn = (real[r[0]] for r in REAL[:3])
    yield "real: two recordings (CMU 07_01 walk, 09_01 run)", walk, run, {}, _unknown
    yield "real: two recordings (CMU 07_01 walk, 16_30 turn)", walk, turn, {}, _unknown

    walk = read_bvh(clip_path("walk_a"))
    ub = np.linspace(0, 1, 170)
    bw = retime(walk, _gamma(ub))
    inv_w = lambda fa: np.interp(fa / (walk.n_frames - 1), _gamma(ub), ub) * 169  # noqa: E731
    yield "procedural: known time warp (walk_a)", walk, bw, {}, inv_w

    a, b = (read_bvh(clip_path(n)) for n in FIG5)
    ka = generate_walk(CLIPS[FIG5[0]]).truth.knee_crossings
    kb = generate_walk(CLIPS[FIG5[1]]).truth.knee_crossings
    n = min(len(ka), len(kb))
    knees = (ka[:n] / a.frame_time, kb[:n] / b.frame_time)
    yield ("procedural: Fig. 5 pair (truth: knee crossings)", a, b, {},
           lambda fa: np.interp(fa, *knees, left=np.nan, right=np.nan))


def _aligned(res, a, b):
    qa = sample_quats(pose_track(a).rotations, res.frames_a)
    qb = sample_quats(align_to(pose_track(b).rotations, pose_track(a).rotations),
                      res.frames_b)
    return qa, qb


def measure(name, a, b, options, truth, repeats):
    rows = []
    for m in METHODS:
        opts = dict(options) if m != "linear" else {}
        t_align, al = median_time(lambda m=m, o=opts: align_motions(a, b, m, **o), repeats)
        t_blend, res = median_time(lambda al=al: blend_motions(a, b, 0.5, alignment=al),
                                   repeats)
        fa, fb = al.frames_a(), al.frames_b()
        err = np.abs(fb - truth(fa))  # NaN where the truth is not known
        err = err[np.isfinite(err)]
        qa, qb = _aligned(res, a, b)
        q = pose_track(res.motion).rotations
        agree = pose_difference(qa[:, 1:], qb[:, 1:]) < 0.5
        dev = np.maximum(pose_difference(q[:, 1:], qa[:, 1:]),
                         pose_difference(q[:, 1:], qb[:, 1:]))
        ia = np.clip(np.round(res.frames_a[[0, -1]]).astype(int), 0, a.n_frames - 1)
        ib = np.clip(np.round(res.frames_b[[0, -1]]).astype(int), 0, b.n_frames - 1)
        sa, sb = _segment(a, ia[0], ia[1] + 1), _segment(b, ib[0], ib[1] + 1)
        da, db, d = net_displacement(sa), net_displacement(sb), net_displacement(res.motion)
        ca, cb = detect_contacts(sa).fraction, detect_contacts(sb).fraction
        cont = res.contacts.fraction if res.contacts is not None else float("nan")
        rows.append([
            m,
            f"{np.median(err):.2f} / {err.max():.2f}" if err.size else "-",
            f"{acceleration_report(res.motion, a, b).ratio:.2f}",
            f"{dev[agree].max():.2f}" if agree.any() else "-",
            f"({d[0]:.1f}, {d[1]:.1f}) [({da[0]:.1f}, {da[1]:.1f}), ({db[0]:.1f}, {db[1]:.1f})]",
            f"{cont:.2f} ({ca:.2f}, {cb:.2f})",
            f"{t_align:.3f}", f"{t_blend:.3f}",
        ])
    return rows


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    repeats = 1 if "--quick" in argv else 3
    print(f"# Motion blends\n\n{machine()}\n")
    header = ["method", "warp err (med / max, frames)", "acc ratio", "drift °",
              "displacement blend [inputs]", "contacts blend (inputs)", "align s", "blend s"]
    for name, a, b, options, truth in cases():
        print(f"## {name}\n")
        print(table(header, measure(name, a, b, options, truth, repeats)))
        print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
