"""The ``morph-app motion`` subcommand: blend two BVH clips headless."""

from __future__ import annotations

import argparse

from .analysis import analyze_gait
from .blend import BlendMethod, blend_motions
from .bvh import read_bvh, write_bvh

__all__ = ["add_motion_parser", "run_motion"]


def _unit(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--t expects a number in [0, 1], got {text!r}") \
            from None
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"--t must be in [0, 1], got {v:g}")
    return v


def add_motion_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``motion A.bvh B.bvh [--t T] [--method M] [--features F] [--out] [--frames]``."""
    p = subparsers.add_parser(
        "motion", help="blend two BVH motions (time-aligned with feature times)",
        description="Interpolate two BVH motions at blend weight t (paper §4.2). Methods: "
                    "linear (Euler angles frame by frame), elastic (SRV geodesic, no "
                    "reparametrization), reparam (with DP time alignment), features (DP "
                    "with feature times as landmarks: by default the first three times the "
                    "left knee passes the right knee).")
    p.add_argument("a", help="first clip (.bvh); t = 0")
    p.add_argument("b", help="second clip (.bvh); t = 1")
    p.add_argument("--t", type=_unit, default=0.5, help="blend weight in [0, 1] (default 0.5)")
    p.add_argument("--method", default="features",
                   choices=[m.value for m in BlendMethod], help="default: features")
    p.add_argument("--features", default="auto", metavar="auto|T,T,T:T,T,T",
                   help="feature times in seconds, clip A then clip B (default: auto-detect)")
    p.add_argument("--lam", type=float, default=10.0,
                   help="landmark weight with --soft (default 10)")
    p.add_argument("--soft", action="store_true",
                   help="weigh the feature times with --lam instead of forcing them")
    p.add_argument("--out", metavar="BLEND.bvh", help="write the blend as BVH")
    p.add_argument("--frames", metavar="DIR", help="write side-view PNG frames into DIR")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --out file or earlier frames in DIR")
    return p


def run_motion(args) -> int:
    """Run the subcommand; ``InputError`` propagates (the CLI makes it exit 2)."""
    if args.out:
        from ..io.atomic import check_output_file

        # refuse before solving: never replace a file (an input clip, say) unasked
        check_output_file(args.out, overwrite=args.overwrite)
    a, b = read_bvh(args.a), read_bvh(args.b)
    res = blend_motions(a, b, args.t, args.method, args.features, lam=args.lam,
                        landmark_mode="soft" if args.soft else "hard")
    gait = analyze_gait(res.motion)
    al = res.alignment
    print(f"method {res.method.value}, t = {res.t:g}: {res.motion.n_frames} frames, "
          f"{res.motion.duration:.3f} s (A {a.duration:.3f} s, B {b.duration:.3f} s); "
          f"solve {al.seconds:.3f} s")
    if al.features is not None:
        fa, fb = al.features
        print("feature times A: " + ", ".join(f"{x:.3f}" for x in fa.times)
              + " s; B: " + ", ".join(f"{x:.3f}" for x in fb.times) + " s")
    print(f"foot strikes {gait.sequence or '-'}: {gait.alternation_errors} alternation "
          f"errors, sliding {gait.sliding:.2f} units/s")
    if args.out:
        write_bvh(args.out, res.motion)
        print(f"wrote {args.out}")
    if args.frames:
        from ..io.encoders import write_png_sequence
        from .render import render_side_frames

        files = write_png_sequence(args.frames, render_side_frames(res.motion),
                                   fps=1.0 / res.motion.frame_time, overwrite=args.overwrite)
        print(f"wrote {len(files) - 1} frames to {args.frames}")
    return 0
