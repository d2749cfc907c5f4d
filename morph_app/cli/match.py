"""``morph-app match SOURCE TARGET... [options]``: match two curves headless, report, export.

The parser quotes the bounds the library enforces; :func:`run_match` checks the arguments,
then the input files, then every output (:func:`morph_app.io.outputs.check_outputs`), and
only then solves and writes. Building the parser imports neither numba nor scipy.

``morph-app match b.svg 8.svg`` where a file holds several parts (subpaths or paths: an
outline and its holes, an icon's pieces) pairs the parts and morphs them all
(:func:`~morph_app.core.parts.match_shapes`); ``morph-app match a.svg b.svg c.svg ...``
morphs through every file in turn with one correspondence
(:func:`~morph_app.core.chain.match_chain`; files of several parts:
:func:`~morph_app.core.shape_chain.match_shape_chain`). Frames (``--frames``) draw every
part, holes as holes. :func:`run_match` hands over to :func:`run_shape_match` when
:func:`is_shape_match` says so.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from ..core.errors import InputError

if TYPE_CHECKING:
    from ..core.chain import ChainMatch
    from ..core.parts import ShapeMatch
    from ..core.shape_chain import ShapeChain

__all__ = ["add_match_parser", "run_match", "frame_renderer", "is_shape_match",
           "run_shape_match", "part_landmark"]


def _landmark(text: str) -> tuple[float, float]:
    try:
        a, b = text.split(":")
        return float(a), float(b)
    except ValueError:
        raise InputError(f"--landmark expects S0:S1 (two numbers), got {text!r:.60}") from None


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = text.lower().split("x")
        return int(w), int(h)
    except ValueError:
        # argparse words this as "argument --size: ..."
        raise argparse.ArgumentTypeError(
            f"expects WxH in pixels, e.g. 640x480, got {text!r:.60}") from None


def add_match_parser(sub) -> argparse.ArgumentParser:
    """Add ``match SOURCE TARGET [options]``; the bounds in the help are those enforced."""
    from ..core.options import MAX_LANDMARKS
    from ..io.frame_geometry import MAX_SIZE, MIN_SIZE
    from ..io.sequence import MAX_FPS, MAX_FRAME_PIXELS, MAX_FRAMES
    from .options import add_descent_arguments, add_solver_arguments

    p = sub.add_parser(
        "match", help="match two curves headless and report or export",
        description="Match two curves (landmark-guided elastic matching) and report the "
                    "energies, optionally writing the result as JSON and the geodesic as "
                    "frames. Arguments are checked first, then the input files, then the "
                    "outputs, before any solving.")
    p.add_argument("source", help="source curve file (.csv .txt .npy .json .svg)")
    p.add_argument("target", nargs="+", help="target curve file; more files: a keyframe chain "
                   "(an SVG of several paths or subpaths morphs every part)")
    add_solver_arguments(p)
    p.add_argument("--landmark", action="append", default=[], metavar="S0:S1",
                   help=f"a landmark pair in reference parameters; repeat for more "
                        f"(at most {MAX_LANDMARKS}); for drawings of several parts "
                        f"I@S0:J@S1 (source part I at S0 to target part J at S1)")
    add_descent_arguments(p)
    p.add_argument("--json", metavar="OUT|-", help="write the result as JSON ('-' = stdout)")
    p.add_argument("--frames", metavar="OUT", help="export the geodesic (folder or file)")
    p.add_argument("--n-frames", type=int, default=30,
                   help=f"number of frames to export (2-{MAX_FRAMES}; images: at most "
                        f"{MAX_FRAME_PIXELS // 2**20} Mpixel in all; default 30)")
    p.add_argument("--format", default="png",
                   help="png | gif | mp4 | svg | npy | csv | lottie (one .json Lottie "
                        "animation) | animated-svg (one .svg that plays in a browser)")
    p.add_argument("--fps", type=float, default=25.0,
                   help=f"frames per second (at most {MAX_FPS:g}, default 25)")
    p.add_argument("--size", type=_size, default=(640, 480), metavar="WxH",
                   help=f"image size, {MIN_SIZE}-{MAX_SIZE} pixels a side (default 640x480)")
    p.add_argument("--transparent", action="store_true")
    p.add_argument("--pingpong", action="store_true")
    p.add_argument("--loop", action="store_true",
                   help="an animated SVG repeats forever (Lottie players loop by their own "
                        "setting)")
    p.add_argument("--easing", default="linear",
                   help="the morph's timing in --frames: linear | ease-in | ease-out | "
                        "ease-in-out (frames.json records each frame's t and time_s)")
    p.add_argument("--hold-start", type=int, default=0, metavar="K",
                   help="K frames of the source before the morph (frames in all: see --n-frames)")
    p.add_argument("--hold-end", type=int, default=0, metavar="K",
                   help="K frames of the target after the morph")
    p.add_argument("--lines", type=int, default=0, metavar="K",
                   help="draw correspondence lines through every K-th point in image exports")
    p.add_argument("--audit", action="store_true",
                   help="audit the landmarks (what each pair costs, which contradict): "
                        "printed, and added to --json as 'audit'")
    p.add_argument("--overwrite", action="store_true",
                   help="replace existing output files (never an input)")
    return p


def _timing(args):
    """The --easing/--hold-* settings as a Timing (checked before any solve)."""
    from ..animation.timing import Timing

    if args.easing == "custom":
        raise InputError("--easing custom needs control points: edit it in the app")
    try:
        return Timing(args.easing, args.hold_start, args.hold_end)
    except InputError as exc:
        text = str(exc).replace("hold_start", "--hold-start").replace("hold_end", "--hold-end")
        raise InputError(text.replace("unknown easing", "unknown --easing")) from None


def _check_outputs(args, inputs) -> None:
    """The export's format and size options, then every output (``--json``, ``--frames``)
    under the one rule of :func:`morph_app.io.outputs.check_outputs`, before any solve."""
    from ..io.outputs import check_outputs

    files = {"--json": args.json}
    folders = {}
    if args.frames:
        from ..export import FOLDER_FORMATS, check_export_options
        from ..io.atomic import check_name_length
        from ..io.sequence import check_n_frames

        check_name_length(args.frames)
        fmt, out, _, size = check_export_options(args.frames, fmt=args.format, fps=args.fps,
                                                 size=args.size, overwrite=args.overwrite)
        check_n_frames(args.n_frames)
        total = args.n_frames + max(args.hold_start, 0) + max(args.hold_end, 0)  # holds
        check_n_frames(total, image_size=size if fmt in ("png", "gif", "mp4") else None)
        if fmt in FOLDER_FORMATS:
            folders["--frames"] = (out, f".{fmt}")
        else:
            files["--frames"] = out
    check_outputs(files, overwrite=args.overwrite, inputs=inputs, folders=folders)


def frame_renderer(fmt: str):
    """The app's offscreen renderer for an image format (png, gif, mp4), else ``None``.

    The one place the headless commands import the gui: to draw pixels (Qt loads here).
    """
    from ..export import IMAGE_FORMATS

    if str(fmt).lower().lstrip(".") not in IMAGE_FORMATS:
        return None
    from ..gui.render import render_frames

    return render_frames


def run_match(args) -> int:
    """Run ``morph-app match``: arguments, inputs, outputs, then the solve and the writes."""
    from ..core.landmarks import as_landmark_array
    from ..core.options import MAX_LANDMARKS
    from .options import solve_options_from_args

    if len(args.landmark) > MAX_LANDMARKS:
        raise InputError(f"at most {MAX_LANDMARKS} landmark pairs, got {len(args.landmark)}")
    # I@S0:J@S1 names parts of drawings of several parts (run_shape_match reads them)
    part_rows = any("@" in t for t in args.landmark)
    landmarks = [] if part_rows else [_landmark(t) for t in args.landmark]
    as_landmark_array(landmarks)  # finite, in [0, 1]
    options = solve_options_from_args(args, bool(args.landmark), max_iter=args.max_iter,
                                      tol=args.tol)
    timing = _timing(args)
    if not 0 <= args.lines <= 1000:
        raise InputError(f"--lines must be between 0 and 1000, got {args.lines}")
    if args.audit and not args.landmark:
        raise InputError("--audit needs landmarks (--landmark S0:S1, or I@S0:J@S1 for "
                         "parts)")

    if is_shape_match(args.source, args.target):  # several parts, or a chain (issue 31)
        return run_shape_match(args, landmarks, options, timing, _check_outputs)
    if part_rows:
        raise InputError("--landmark I@S0:J@S1 names parts of drawings of several parts; "
                         "for two curves give S0:S1")
    args.target = args.target[0]
    from .. import io as mio
    from ..core.curve import Curve

    src = mio.load_curve(args.source)
    tgt = mio.load_curve(args.target)
    _check_outputs(args, inputs=(args.source, args.target))
    if args.closed:
        src = src if src.closed else Curve(src.points, closed=True)
        tgt = tgt if tgt.closed else Curve(tgt.points, closed=True)

    from ..core.match import match

    res = match(src, tgt, landmarks=landmarks, options=options)
    summary = res.as_dict()
    audit = None
    if args.audit:
        from ..core.audit import audit_landmarks

        audit = audit_landmarks(src, tgt, landmarks, options=options)
        summary["audit"] = audit.as_dict()
    from ..io.strict_json import strict_json_text

    if args.json == "-":
        sys.stdout.write(strict_json_text(summary))
    else:
        if args.json:
            from ..io.atomic import atomic_write_text

            atomic_write_text(args.json, strict_json_text(summary))
        print(f"energy {res.energy:.6g} (elastic {res.elastic_energy:.6g} + landmark "
              f"{res.landmark_energy:.6g}), distance {res.distance:.6g}, "
              f"{res.seconds * 1000:.1f} ms, method {res.method}"
              + (", closed" if res.closed else "") + (", reversed" if res.reversed else ""))
    if audit is not None:
        # with --json - stdout carries only the JSON
        print(audit.table(), file=sys.stderr if args.json == "-" else sys.stdout)
    if args.frames:
        import numpy as np

        from ..export import export_geodesic

        schedule = timing.schedule(args.n_frames, args.fps)
        frames = res.path_at(schedule.t)
        written = export_geodesic(
            frames, args.frames, fmt=args.format, params=res.frame_params, closed=res.closed,
            landmark_params=tuple(np.asarray(res.landmarks)[:, 0]) if len(res.landmarks) else (),
            fps=args.fps, size=args.size, transparent=args.transparent,
            pingpong=args.pingpong, overwrite=args.overwrite, times=schedule.t,
            correspondence_step=args.lines, loop=args.loop,
            renderer=frame_renderer(args.format))
        # with --json - stdout carries only the JSON
        print(f"wrote {len(written)} file(s) to {args.frames}",
              file=sys.stderr if args.json == "-" else sys.stdout)
    return 0


# -- drawings of several parts and keyframe chains (issue 31) ------------------------------
def is_shape_match(source: str, targets: list[str]) -> bool:
    """Whether the files call for a shape match: more than two, or an SVG of several parts."""
    if len(targets) > 1:
        return True
    from ..io.shape_files import load_shape

    return any(str(p).lower().endswith(".svg") and len(load_shape(p)) > 1
               for p in (source, *targets))


def part_landmark(text: str) -> tuple:
    """``"I@S0:J@S1"`` as ``((I, S0), (J, S1))``: source part I at S0 to target part J at
    S1 (part numbers as ``morph-app match`` prints the pairs)."""
    try:
        a, b = text.split(":")
        (i, s0), (j, s1) = (side.split("@") for side in (a, b))
        return (int(i), float(s0)), (int(j), float(s1))
    except ValueError:
        raise InputError(f"--landmark expects I@S0:J@S1 for parts (part numbers and "
                         f"parameters), got {text!r:.60}") from None


def _refuse_curve_only_options(args, landmarks, several_files: bool) -> None:
    """Settings that name points of one curve pair have no meaning across parts or keys."""
    if landmarks:
        raise InputError("--landmark S0:S1 pairs one curve with another; for drawings of "
                         "several parts name the parts, I@S0:J@S1")
    if several_files and args.landmark:
        raise InputError("--landmark I@S0:J@S1 pairs parts of two drawings; a chain takes "
                         "landmarks in the library (ma.match_chain)")
    if several_files and args.audit:
        raise InputError("--audit needs two drawings with part landmarks (I@S0:J@S1)")
    if args.lines:
        raise InputError("--lines draws one curve's correspondence; not for several parts")


def run_shape_match(args, landmarks, options, timing, check_outputs) -> int:
    """Load every file's parts, check the outputs, solve, report and export.

    ``check_outputs(args, inputs)`` is the match command's output check.
    """
    from ..core.curve import Curve
    from ..io.shape_files import load_shape
    from ..io.shape_frames import SHAPE_FORMATS

    files = [args.source, *args.target]
    _refuse_curve_only_options(args, landmarks, len(files) > 2)
    rows = [part_landmark(t) for t in args.landmark]
    shapes = [load_shape(p) for p in files]
    several = any(len(s) > 1 for s in shapes)
    if args.frames and several and args.format.lower() not in SHAPE_FORMATS:
        raise InputError(f"--format {args.format}: a morph of several parts exports as "
                         f"{', '.join(SHAPE_FORMATS)}")
    check_outputs(args, inputs=files)
    parts = [[Curve(c.points, closed=True) if args.closed and not c.closed else c
              for c in s.parts] for s in shapes]

    res: ShapeMatch | ShapeChain | ChainMatch
    closed: list[bool]
    if len(files) == 2:
        from ..core.parts import match_shapes

        res = match_shapes(parts[0], parts[1], rows or None, options=options)
        closed = [(parts[0][i] if i is not None else parts[1][j]).closed for i, j in res.pairs]
        words = ", ".join(_pair_words(p) for p in res.pairs)
        line = (f"{len(res.pairs)} pairs ({words}), energy {res.energy:.6g}, distance "
                f"{res.distance:.6g}")
    elif several:
        from ..core.shape_chain import match_shape_chain

        res = chain = match_shape_chain(parts, options=options)
        closed = list(chain.track_closed)
        line = (f"chain of {len(files)} keys, {len(chain.tracks)} part tracks, "
                f"energy {res.energy:.6g}")
    else:
        from ..core.chain import match_chain

        res = keys = match_chain([p[0] for p in parts], options=options)
        closed = [keys.keys[0].closed]
        line = f"chain of {len(files)} keys, energy {res.energy:.6g}"
    summary = res.as_dict()
    audit = None
    if args.audit:
        from ..core.parts_audit import audit_shape_landmarks

        audit = audit_shape_landmarks(parts[0], parts[1], rows, options=options)
        summary["audit"] = audit.as_dict()
    _report(args, summary, line)
    if audit is not None:  # per pair of parts; with --json - stdout carries only the JSON
        print(audit.table(), file=sys.stderr if args.json == "-" else sys.stdout)
    if args.frames:
        schedule = timing.schedule(args.n_frames, args.fps)
        written = _export(args, res, closed, schedule.t, several)
        print(f"wrote {len(written)} file(s) to {args.frames}",
              file=sys.stderr if args.json == "-" else sys.stdout)
    return 0


def _pair_words(pair) -> str:
    i, j = pair
    if j is None:
        return f"{i} vanishes"
    if i is None:
        return f"{j} appears"
    return f"{i}->{j}"


def _report(args, summary: dict, line: str) -> None:
    from ..io.strict_json import strict_json_text

    if args.json == "-":
        sys.stdout.write(strict_json_text(summary))
        return
    if args.json:
        from ..io.atomic import atomic_write_text

        atomic_write_text(args.json, strict_json_text(summary))
    print(line)


def _export(args, res, closed, times, several: bool) -> list:
    frames = res.path_at(times)
    if several:
        from ..io.shape_frames import export_shapes

        return export_shapes(frames, args.frames, fmt=args.format, closed=closed,
                             fps=args.fps, size=args.size, transparent=args.transparent,
                             pingpong=args.pingpong, overwrite=args.overwrite, times=times)
    from ..export import export_geodesic

    return export_geodesic(frames, args.frames, fmt=args.format, params=res.frame_params,
                           closed=closed[0], fps=args.fps, size=args.size,
                           transparent=args.transparent, pingpong=args.pingpong,
                           overwrite=args.overwrite, times=times, loop=args.loop,
                           renderer=frame_renderer(args.format))
