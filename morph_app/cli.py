"""The ``morph-app`` command: the GUI launcher and headless subcommands (DESIGN §4).

Exit codes: 0 success, 2 a user mistake (one line on stderr, no traceback), 1 an internal
error.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from .core.errors import InputError

SUBCOMMANDS = ("match", "examples", "motion")


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage mistake as one line and exit code 2."""

    def error(self, message):  # noqa: D401 - argparse hook
        raise InputError(f"{self.prog}: {message} (see --help)")


def _landmark(text: str) -> tuple[float, float]:
    try:
        a, b = text.split(":")
        return float(a), float(b)
    except ValueError:
        raise InputError(f"--landmark expects S0:S1 (two numbers), got {text!r}") from None


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = text.lower().split("x")
        return int(w), int(h)
    except ValueError:
        raise InputError(f"--size expects WxH in pixels, e.g. 640x480, got {text!r}") from None


def _match_parser(sub) -> None:
    p = sub.add_parser("match", help="match two curves headless and report or export")
    p.add_argument("source", help="source curve file (.csv .txt .npy .json .svg)")
    p.add_argument("target", help="target curve file")
    p.add_argument("--closed", action="store_true", help="treat both curves as closed")
    p.add_argument("--method", default="dp", help="dp | gradient | dp+gradient")
    p.add_argument("--lam", type=float, default=None,
                   help="landmark weight λ (default 0, or 10 when landmarks are given)")
    p.add_argument("--landmark", action="append", default=[], metavar="S0:S1",
                   help="a landmark pair in reference parameters; repeat for more")
    p.add_argument("--hard", action="store_true", help="honour the landmarks exactly")
    p.add_argument("--samples", type=int, default=200, help="grid size per curve")
    p.add_argument("--neighborhood", type=int, default=7, help="largest DP step")
    p.add_argument("--no-rotation", action="store_true",
                   help="closed curves: do not factor out rotation")
    p.add_argument("--reversal", action="store_true", help="also try the reversed target")
    p.add_argument("--max-iter", type=int, default=200, help="gradient descent iterations")
    p.add_argument("--tol", type=float, default=1e-6, help="gradient descent tolerance")
    p.add_argument("--json", metavar="OUT|-", help="write the result as JSON ('-' = stdout)")
    p.add_argument("--frames", metavar="OUT", help="export the geodesic (folder or file)")
    p.add_argument("--n-frames", type=int, default=30, help="number of frames to export")
    p.add_argument("--format", default="png", help="png | gif | mp4 | svg | npy | csv")
    p.add_argument("--fps", type=float, default=25.0)
    p.add_argument("--size", type=_size, default=(640, 480), metavar="WxH")
    p.add_argument("--transparent", action="store_true")
    p.add_argument("--pingpong", action="store_true")
    p.add_argument("--overwrite", action="store_true")


def _run_match(args) -> int:
    import numpy as np

    from . import io as mio
    from .core.curve import Curve
    from .core.match import match

    if args.frames:
        from .export import check_export_options

        # a typo in the export options must not cost a solve (nor leave a --json behind)
        if args.n_frames < 2:
            raise InputError(f"--n-frames must be at least 2, got {args.n_frames}")
        check_export_options(args.frames, fmt=args.format, fps=args.fps, size=args.size,
                             overwrite=args.overwrite)
    if args.json and args.json != "-":
        from .io.atomic import check_output_file

        check_output_file(args.json, overwrite=True)
    src = mio.load_curve(args.source)
    tgt = mio.load_curve(args.target)
    if args.closed:
        src = src if src.closed else Curve(src.points, closed=True)
        tgt = tgt if tgt.closed else Curve(tgt.points, closed=True)
    landmarks = [_landmark(t) for t in args.landmark]
    lam = args.lam if args.lam is not None else (10.0 if landmarks else 0.0)
    res = match(src, tgt, landmarks=landmarks, lam=lam, method=args.method,
                landmark_mode="hard" if args.hard else "soft", n_samples=args.samples,
                neighborhood=args.neighborhood,
                rotation=False if args.no_rotation else None,
                allow_reversal=args.reversal, max_iter=args.max_iter, tol=args.tol)
    summary = res.as_dict()
    if args.json == "-":
        json.dump(summary, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        if args.json:
            from .io.atomic import atomic_write_text

            atomic_write_text(args.json, json.dumps(summary, indent=1))
        print(f"energy {res.energy:.6g} (elastic {res.elastic_energy:.6g} + landmark "
              f"{res.landmark_energy:.6g}), distance {res.distance:.6g}, "
              f"{res.seconds * 1000:.1f} ms, method {res.method}"
              + (", closed" if res.closed else "") + (", reversed" if res.reversed else ""))
    if args.frames:
        from .export import export_geodesic

        frames = res.path(args.n_frames)
        written = export_geodesic(
            frames, args.frames, fmt=args.format, params=res.frame_params, closed=res.closed,
            landmark_params=tuple(np.asarray(res.landmarks)[:, 0]) if len(res.landmarks) else (),
            fps=args.fps, size=args.size, transparent=args.transparent,
            pingpong=args.pingpong, overwrite=args.overwrite)
        # with --json - stdout carries only the JSON
        print(f"wrote {len(written)} file(s) to {args.frames}",
              file=sys.stderr if args.json == "-" else sys.stdout)
    return 0


def _run_examples(args) -> int:
    from .examples import list_examples

    for ex in list_examples():
        print(f"{ex.name}\t{ex.description}")
    return 0


def _build_sub_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="morph-app", description="Landmark-guided elastic morphing.")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    _match_parser(sub)
    sub.add_parser("examples", help="list the bundled examples")
    from .motion.command import add_motion_parser

    add_motion_parser(sub)
    return parser


def _build_app_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="morph-app",
        description="Landmark-guided elastic morphing of curves. Opens the app; "
                    "subcommands: match, examples, motion (morph-app match --help).")
    parser.add_argument("files", nargs="*", help="curve files (source, target) or a project")
    parser.add_argument("--example", metavar="NAME", help="open a bundled example")
    parser.add_argument("--screenshot", metavar="PNG",
                        help="solve, render the window to PNG and exit")
    return parser


def _dispatch(argv: list[str]) -> int:
    if argv and argv[0] in SUBCOMMANDS:
        args = _build_sub_parser().parse_args(argv)
        if args.command == "match":
            return _run_match(args)
        if args.command == "examples":
            return _run_examples(args)
        from .motion.command import run_motion

        return run_motion(args)
    args = _build_app_parser().parse_args(argv)
    for f in args.files:
        if not Path(f).exists():
            raise InputError(f"no such file: {f}")
    from .gui.app import run_app

    return run_app(args.files, args.example, args.screenshot)


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    # a warning for the user (a resampled huge file, an SVG subpath skipped) is one line
    print(f"morph-app: warning: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    import warnings

    warnings.showwarning = _one_line_warning
    try:
        return _dispatch(argv)
    except InputError as exc:
        print(f"morph-app: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("morph-app: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of our output went away (e.g. `| head`): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as exc:  # an internal error: say so in one line, details on request
        if os.environ.get("MORPH_APP_DEBUG"):
            raise
        print(f"morph-app: internal error: {type(exc).__name__}: {exc} "
              "(set MORPH_APP_DEBUG=1 for the traceback)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
