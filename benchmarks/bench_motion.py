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

A second part compares rig families — CMU (31 joints, the moving root is the hips) and
Bandai-Namco (22 joints, six channels on every joint under a static reference root; the
CC BY-NC clips of ``tests/data/bandai_namco``, skipped when absent) — against classic
dynamic time warping (DTW: the optimal monotone frame pairing under the sum of squared
distances of all joints' local rotation matrices, the carrier's heading left out, as a
DTW on rotation matrices would be run): warp error on known warps and offset takes,
planted-foot skate without and with ``--lock-feet``, and the long-take case (a 6 000-frame
120 fps take against its warped copy: time and peak memory of the alignment, measured in a
child process).

Run: ``python benchmarks/bench_motion.py`` (prints markdown; ``--quick`` runs one repeat;
``--rigs`` prints only the second part).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine, median_time, table

from morph_app.motion import align_motions, blend_motions
from morph_app.motion.bvh import read_bvh
from morph_app.motion.contacts import detect_contacts
from morph_app.motion.make_clips import CLIPS, FIG5, clip_path
from morph_app.motion.metrics import (
    acceleration_report,
    net_displacement,
    pose_difference,
)
from morph_app.motion.pose import align_to, pose_track, retime, sample_quats
from morph_app.motion.skeleton import Motion
from morph_app.motion.walkgen import generate_walk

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


# -- rig families against DTW ----------------------------------------------------------

BANDAI = DATA / "bandai_namco"
RIGS = {"CMU (root = hips)": ["cmu_07_01_walk_30fps.bvh", "cmu_16_30_walk_turn_30fps.bvh",
                              "cmu_09_01_run_30fps.bvh"],
        "Bandai-Namco (static reference root, 6 channels everywhere)": [
            "bandai_namco/bn_walk_normal_001_100f.bvh",
            "bandai_namco/bn_walk_happy_002_100f.bvh", "bandai_namco/bn_run_active_001.bvh"]}


def _matrix_features(a: Motion, b: Motion) -> tuple[np.ndarray, np.ndarray]:
    """(F, 9J) local rotation matrices of every joint, the carrier's tilt for its own."""
    from morph_app.motion.rig import common_carrier
    from morph_app.motion.rotations import quat_to_matrix

    c = common_carrier(a, b)
    return tuple(quat_to_matrix(pose_track(m, c).with_tilt()).reshape(m.n_frames, -1)
                 for m in (a, b))


def dtw_path(fa: np.ndarray, fb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Classic DTW: the monotone, continuous pairing of frames (i, j) from (0, 0) to the
    ends with the least sum of squared feature distances; (i, j) index arrays."""
    d = np.sum((fa[:, None, :] - fb[None, :, :]) ** 2, axis=2)
    na, nb = d.shape
    acc = np.full((na + 1, nb + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(1, na + 1):
        row = acc[i]
        prev = acc[i - 1]
        for j in range(1, nb + 1):
            row[j] = d[i - 1, j - 1] + min(prev[j], row[j - 1], prev[j - 1])
    i, j, path = na, nb, []
    while i > 0 and j > 0:
        path.append((i - 1, j - 1))
        k = int(np.argmin([acc[i - 1, j - 1], acc[i - 1, j], acc[i, j - 1]]))
        i, j = (i - 1, j - 1) if k == 0 else ((i - 1, j) if k == 1 else (i, j - 1))
    p = np.array(path[::-1])
    return p[:, 0], p[:, 1]


def _dtw_frames(a: Motion, b: Motion, a_frames: np.ndarray) -> np.ndarray:
    fa, fb = _matrix_features(a, b)
    ia, ib = dtw_path(fa, fb)
    # the mean B frame paired with each A frame, then read at the given A frames
    mean_b = np.array([ib[ia == k].mean() for k in range(a.n_frames)])
    return np.interp(a_frames, np.arange(a.n_frames), mean_b)


def _planted_skate(motion: Motion, masks: dict) -> float:
    """Mean ground speed of the foot's slower point (ankle or toe) while planted."""
    from morph_app.motion.kinematics import forward_kinematics
    from morph_app.motion.rig import find_legs

    kin = forward_kinematics(motion)
    speeds = []
    for leg in find_legs(motion.skeleton):
        pts = [leg.foot] + ([leg.toe] if leg.toe is not None else [])
        step = np.min([np.linalg.norm(np.diff(kin.positions[:, j][:, [0, 2]], axis=0), axis=1)
                       for j in pts], axis=0)
        both = masks[leg.side][1:] & masks[leg.side][:-1]
        speeds.append(step[both] / motion.frame_time)
    return float(np.concatenate(speeds).mean())


def _carried_contacts(a: Motion, b: Motion, frames_a, frames_b, t: float
                      ) -> dict[str, np.ndarray]:
    """Contact masks for a blend's frames from the inputs' own: a foot is planted where
    the inputs, weighted by ``t``, more than half have it planted at the aligned frames
    (at t = 0.5 where both do)."""
    ca, cb = detect_contacts(a), detect_contacts(b)
    ia = np.clip(np.round(frames_a).astype(int), 0, a.n_frames - 1)
    ib = np.clip(np.round(frames_b).astype(int), 0, b.n_frames - 1)
    return {fa.side: (1 - t) * fa.mask[ia] + t * fb.mask[ib] > 0.5
            for fa, fb in zip(ca, cb, strict=True)}


def rig_rows(repeats: int):
    """Per rig family: warp errors (ours, DTW), skate without and with the lock (on the
    blend's own contacts, the ones the lock holds, and on the inputs' carried over)."""
    import warnings

    warp_rows, skate_rows = [], []
    for family, files in RIGS.items():
        if not all((DATA / f).exists() for f in files):
            continue
        walk, other, run = (read_bvh(DATA / f) for f in files)
        b, truth = _known_warp(walk)
        off = 15
        take_a, take_b = _segment(walk, 0, walk.n_frames - 10), _segment(walk, off, walk.n_frames)
        for label, a, bb, opts, tr in (
                ("known warp", walk, b, {}, truth),
                (f"offset takes ({off} frames)", take_a, take_b, {"free_ends": True},
                 lambda fa, off=off: fa - off)):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t_ours, al = median_time(lambda a=a, bb=bb, o=opts: align_motions(
                    a, bb, "features", **o), repeats)
            err = np.abs(al.frames_b() - tr(al.frames_a()))
            t_dtw, got = median_time(lambda a=a, bb=bb: _dtw_frames(
                a, bb, np.arange(a.n_frames, dtype=float)), 1)
            fa = np.arange(a.n_frames, dtype=float)
            inside = (tr(fa) >= 0) & (tr(fa) <= bb.n_frames - 1)
            err_dtw = np.abs(got - tr(fa))[inside]
            warp_rows.append([family, label, f"{np.median(err):.2f} / {err.max():.2f}",
                              f"{np.median(err_dtw):.2f} / {err_dtw.max():.2f}",
                              f"{t_ours:.3f}", f"{t_dtw:.3f}"])
        for label, bb in (("walk + other walk", other), ("walk + run", run)):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                loose = blend_motions(walk, bb, 0.5, "features")
                locked = blend_motions(walk, bb, 0.5, alignment=loose.alignment,
                                       lock_feet=True)
            own = {c.side: c.mask for c in loose.contacts}
            carried = _carried_contacts(walk, bb, loose.frames_a, loose.frames_b, 0.5)
            s0, s1 = _planted_skate(loose.motion, own), _planted_skate(locked.motion, own)
            c0, c1 = (_planted_skate(loose.motion, carried),
                      _planted_skate(locked.motion, carried))
            skate_rows.append([family, label, f"{s0:.2f}", f"{s1:.2f}",
                               f"{100 * (s1 / s0 - 1):+.0f} %",
                               f"{c0:.2f} / {c1:.2f}",
                               f"{loose.contacts.fraction:.2f} / {locked.contacts.fraction:.2f}",
                               f"{acceleration_report(loose.motion, walk, bb).ratio:.2f} / "
                               f"{acceleration_report(locked.motion, walk, bb).ratio:.2f}"])
    return warp_rows, skate_rows


_LONG_TAKE = r"""
import resource, sys, time
sys.path.insert(0, {tests!r})
import numpy as np
from test_motion_long_takes import long_take
from real_clips import time_warped
from morph_app.motion.alignment import align_motions
n = {n}
a = long_take(n)
gamma = lambda u: u + 0.02 * np.sin(2 * np.pi * u)
b = time_warped(a, gamma, n)
t0 = time.perf_counter()
al = align_motions(a, b, "reparam")
dt = time.perf_counter() - t0
u = np.linspace(0, 1, 20001)
err = np.abs(al.warp - np.interp(al.grid, gamma(u), u)) * (n - 1)
print(len(al.grid), np.median(err), np.percentile(err, 95), dt,
      resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
"""


def long_take_rows(sizes=(1064, 6000, 10000)):
    """The long-take case in a child process each (peak memory is the process's own)."""
    import subprocess

    rows = []
    if not BANDAI.exists():
        return rows
    tests = str(DATA.parent / "motion")
    for n in sizes:
        out = subprocess.run([sys.executable, "-c", _LONG_TAKE.format(tests=tests, n=n)],
                             capture_output=True, text=True, check=True,
                             cwd=str(DATA.parents[1])).stdout.split()
        grid, med, p95, dt, rss = (float(x) for x in out[-5:])
        rows.append([f"{n} frames at 120 fps", f"{int(grid)}", f"{med:.2f} / {p95:.2f}",
                     f"{dt:.1f}", f"{rss:.0f}"])
    return rows


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    repeats = 1 if "--quick" in argv else 3
    print(f"# Motion blends\n\n{machine()}\n")
    if "--rigs" not in argv:
        header = ["method", "warp err (med / max, frames)", "acc ratio", "drift °",
                  "displacement blend [inputs]", "contacts blend (inputs)", "align s",
                  "blend s"]
        for name, a, b, options, truth in cases():
            print(f"## {name}\n")
            print(table(header, measure(name, a, b, options, truth, repeats)))
            print()
    warp_rows, skate_rows = rig_rows(repeats)
    print("## Rig families: warp error against DTW (on rotation matrices)\n")
    print(table(["rig", "case", "features err (med / max, frames)",
                 "DTW err (med / max)", "features s", "DTW s"], warp_rows))
    print("\n## Rig families: planted-foot skate (units/s), without and with --lock-feet\n")
    print(table(["rig", "pair (t = 0.5, features)", "skate", "locked", "change",
                 "on carried contacts: skate / locked", "contacts / locked",
                 "acc ratio / locked"], skate_rows))
    print("\n## Long takes (default grid, reparam, against the known warp)\n")
    print(table(["take", "solver samples", "err med / p95 (frames)", "align s",
                 "peak RSS MB"], long_take_rows()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
