"""The ``morph-app motion`` subcommand: blend two BVH clips headless.

Building the parser and checking arguments needs only argparse and the standard library;
reading the clips needs numpy; the solver (numba) and scipy load inside :func:`run_motion`
only once a blend really runs. So ``--help``, a bad option, a missing file and two clips
with different skeletons are all reported at once. Inputs are checked before outputs
(a missing clip is named before an existing ``--out``), outputs never replace an existing
file without ``--overwrite``, and an output that is one of the inputs is always refused.
"""

from __future__ import annotations

import argparse
import math

from ..motion.methods import BlendMethod

__all__ = ["add_motion_parser", "run_motion"]


def _number_in(lo: float, hi: float, who: str = ""):
    """An argparse ``type``: a finite number in [lo, hi]; ``who`` starts its messages."""
    span = f"[{lo:g}, {hi:g}]"

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{who}expects a number in {span}, got {text!r}") \
                from None
        if not (math.isfinite(v) and lo <= v <= hi):
            raise argparse.ArgumentTypeError(f"{who}must be in {span}, got {v:g}")
        return v

    return parse


_unit = _number_in(0.0, 1.0, "--t ")
_fraction = _number_in(0.05, 1.0)


def add_motion_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``motion A.bvh B.bvh [options]`` to ``subparsers``."""
    p = subparsers.add_parser(
        "motion", help="blend two BVH motions (time-aligned with feature times)",
        description="Interpolate two BVH motions at blend weight t (paper §4.2), joint "
                    "rotations on SO(3), root motion in the heading frame. Methods: linear "
                    "(frame by frame on normalized time), elastic (identity alignment, "
                    "elastic energy reported), reparam (DP time alignment), features (DP "
                    "with feature times as landmarks: by default the first three times the "
                    "left knee passes the right knee; without them, reparam).")
    p.add_argument("a", help="first clip (.bvh); t = 0")
    p.add_argument("b", help="second clip (.bvh); t = 1")
    p.add_argument("--t", type=_unit, default=0.5, help="blend weight in [0, 1] (default 0.5)")
    p.add_argument("--method", default="features",
                   choices=[m.value for m in BlendMethod], help="default: features")
    p.add_argument("--features", default="auto", metavar="auto|T,T,T:T,T,T",
                   help="feature times in seconds, clip A then clip B (default: auto-detect)")
    p.add_argument("--feet", metavar="LEFT,RIGHT",
                   help="the ankle joints, when the rig's feet are not named like LeftFoot")
    p.add_argument("--lam", type=float, default=10.0,
                   help="landmark weight with --soft (default 10)")
    p.add_argument("--soft", action="store_true",
                   help="weigh the feature times with --lam instead of forcing them")
    p.add_argument("--neighborhood", type=int, default=7,
                   help="largest DP step: slopes up to it are reachable (default 7)")
    p.add_argument("--samples", type=int, default=None,
                   help="solver grid size (default: one sample per frame up to 240 "
                        "frames; longer takes 32 samples per step, at most 2400)")
    p.add_argument("--free-ends", action="store_true",
                   help="partial overlap: the alignment may start and end inside the "
                        "other clip")
    p.add_argument("--min-overlap", type=_fraction, default=0.5, metavar="F",
                   help="with --free-ends: least overlap, a fraction of the shorter clip "
                        "(default 0.5)")
    p.add_argument("--cyclic", action="store_true",
                   help="both clips are loops: align them as closed curves")
    p.add_argument("--fps", type=_number_in(0.1, 10000.0, "--fps "), default=None,
                   help="frame rate of the blend (default: clip A's)")
    p.add_argument("--position-channels", default="auto",
                   choices=["auto", "translation", "added"],
                   help="how position channels below the root are read: the joint's "
                        "local translation (MotionBuilder, bvhio), added to its OFFSET, or "
                        "auto (default: whichever the data fits)")
    p.add_argument("--lock-feet", action="store_true",
                   help="hold each foot the blend plants still on the ground (two-bone IK "
                        "of the leg, the heel lifting about the toe at toe-off)")
    p.add_argument("--report", action="store_true",
                   help="print the foot-strike report of the blend")
    p.add_argument("--out", metavar="BLEND.bvh", help="write the blend as BVH")
    p.add_argument("--json", metavar="FILE",
                   help="write the time warp, feature times, contacts and energy as JSON")
    p.add_argument("--frames", metavar="DIR", help="write side-view PNG frames into DIR")
    p.add_argument("--overwrite", action="store_true",
                   help="replace existing output files (never an input)")
    return p


def _check_options(args) -> None:
    """Solver settings through ``SolveOptions`` (bounds and messages defined once there)."""
    from ..core.options import SolveOptions

    settings = {"lam": args.lam, "neighborhood": args.neighborhood}
    if args.samples is not None:
        settings["n_samples"] = args.samples
    SolveOptions(**settings)
    if args.free_ends and args.cyclic:
        from ..core.errors import InputError

        raise InputError("--free-ends and --cyclic exclude each other")
    if args.feet is not None:
        from ..motion.rig import parse_feet_spec

        parse_feet_spec(args.feet)


def _check_outputs(args) -> None:
    # the one output rule (morph_app.io.outputs.check_outputs): the clips are never replaced
    from ..io.outputs import check_outputs

    check_outputs({"--out": args.out, "--json": args.json}, overwrite=args.overwrite,
                  inputs=[args.a, args.b], folders={"--frames": (args.frames, ".png")})


def _report(motion, feet) -> str:
    from ..core.errors import InputError
    from ..motion.analysis import analyze_gait

    try:
        gait = analyze_gait(motion, feet=feet)
    except InputError as exc:
        return f"foot-strike report unavailable: {exc}"
    return (f"foot strikes {gait.sequence or '-'}: {gait.alternation_errors} alternation "
            f"errors, sliding {gait.sliding:.2f} units/s")


def run_motion(args) -> int:
    """Run the subcommand; ``InputError`` propagates (the CLI makes it exit 2)."""
    _check_options(args)
    from ..motion.alignment import check_compatible
    from ..motion.bvh import read_bvh

    a = read_bvh(args.a, args.position_channels)  # inputs first ...
    b = read_bvh(args.b, args.position_channels)
    check_compatible(a, b)
    if args.feet is not None:
        from ..motion.rig import find_legs

        find_legs(a.skeleton, args.feet)
    _check_outputs(args)                        # ... then outputs, all before solving

    from ..motion.blend import blend_motions  # the solver and scipy load from here on

    res = blend_motions(a, b, args.t, args.method, args.features, feet=args.feet,
                        lam=args.lam, landmark_mode="soft" if args.soft else "hard",
                        n_samples=args.samples, neighborhood=args.neighborhood,
                        free_ends=args.free_ends, min_overlap=args.min_overlap,
                        cyclic=args.cyclic, lock_feet=args.lock_feet,
                        frame_time=None if args.fps is None else 1.0 / args.fps)
    al = res.alignment
    energy = "" if al.energy is None else f", energy {al.energy:.4g}"
    print(f"method {res.method.value}, t = {res.t:g}: {res.motion.n_frames} frames at "
          f"{1.0 / res.motion.frame_time:.4g} fps, "
          f"{res.motion.duration:.3f} s (A {a.duration:.3f} s, B {b.duration:.3f} s); "
          f"solve {al.seconds:.3f} s{energy}")
    if al.features is not None:
        fa, fb = al.features
        print("feature times A: " + ", ".join(f"{x:.3f}" for x in fa.times)
              + " s; B: " + ", ".join(f"{x:.3f}" for x in fb.times) + " s")
    if args.free_ends:
        ov = al.as_dict()["overlap"]
        print("overlap A {:.3f}–{:.3f} s, B {:.3f}–{:.3f} s".format(*ov["a_seconds"],
                                                                    *ov["b_seconds"]))
    if res.contacts is not None:
        print(f"feet in contact {100 * res.contacts.fraction:.0f} % of the time")
    if args.report:
        print(_report(res.motion, args.feet))
    if args.out:
        from ..motion.bvh import write_bvh

        write_bvh(args.out, res.motion)
        print(f"wrote {args.out}")
    if args.json:
        from ..io.atomic import atomic_write_text, os_errors
        from ..io.strict_json import strict_json_text

        with os_errors(args.json):
            atomic_write_text(args.json, strict_json_text(res.as_dict()))
        print(f"wrote {args.json}")
    if args.frames:
        from ..io.encoders import write_png_sequence
        from ..motion.render import render_side_frames

        files = write_png_sequence(args.frames, render_side_frames(res.motion),
                                   fps=1.0 / res.motion.frame_time, overwrite=args.overwrite,
                                   inputs=[args.a, args.b])
        print(f"wrote {len(files) - 1} frames to {args.frames}")
    return 0
