"""The ``morph-app`` command: the GUI launcher and headless subcommands (docs/design.md §4).

Exit codes: 0 success, 2 a user mistake (one line on stderr, no traceback), 1 an internal
error (one line; the traceback with ``--debug`` or ``MORPH_APP_DEBUG=1``).

Subcommands are pluggable: a :class:`Subcommand` names a module and its ``add_parser(sub)``
and ``run(args)`` functions, and the module is imported only when that subcommand runs.
So ``morph-app --help``, ``morph-app examples``, ``morph-app match --help`` and every
argument error print without importing numba or scipy.

Every subcommand checks its arguments, then its inputs, then its outputs, and only then
does the heavy work. Outputs follow :mod:`morph_app.io.atomic`: an existing file is
replaced only with ``--overwrite``, never when it is one of the command's inputs.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import os
import sys
import traceback
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from . import _module_available
from .core.errors import InputError, InternalError

__all__ = ["main", "Subcommand", "register_subcommand", "available_subcommands"]

DEBUG_FLAG = "--debug"
DEBUG_ENV = "MORPH_APP_DEBUG"


@dataclass(frozen=True)
class Subcommand:
    """A subcommand supplied by a module, looked up lazily.

    Attributes
    ----------
    name : str
        The word after ``morph-app``.
    module : str
        Absolute module name; imported only when the subcommand is used.
    add_parser : str
        Name of the module's ``add_parser(subparsers) -> ArgumentParser`` function.
    run : str
        Name of its ``run(args) -> int`` function (``InputError`` means exit 2).
    help : str
        One line for ``morph-app --help``.
    """

    name: str
    module: str
    add_parser: str
    run: str
    help: str = ""

    def available(self) -> bool:
        """Whether the module is installed (found without importing it or its parents)."""
        return _module_available(self.module)

    def function(self, attr: str):
        return getattr(importlib.import_module(self.module), attr)


_REGISTRY: dict[str, Subcommand] = {}


def register_subcommand(command: Subcommand) -> None:
    """Add (or replace) a subcommand; its module is imported only when it runs."""
    if not isinstance(command, Subcommand):
        raise InternalError(f"register_subcommand needs a Subcommand, got {command!r}")
    _REGISTRY[command.name] = command


def available_subcommands() -> list[Subcommand]:
    """The registered subcommands whose modules exist, in registration order."""
    return [c for c in _REGISTRY.values() if c.available()]


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage mistake as one line and exit code 2."""

    def error(self, message):  # noqa: D401 - argparse hook
        # the line is printed after "morph-app: error: ": name only the subcommand
        command = self.prog.removeprefix("morph-app").strip()
        raise InputError(f"{command + ': ' if command else ''}{message} (see --help)")


# -- match ---------------------------------------------------------------------------------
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
    from .cli_options import add_descent_arguments, add_solver_arguments
    from .core.options import MAX_LANDMARKS
    from .io.frame_geometry import MAX_SIZE, MIN_SIZE
    from .io.sequence import MAX_FPS, MAX_FRAME_PIXELS, MAX_FRAMES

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
    from .core.timing import Timing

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
    from .io.outputs import check_outputs

    files = {"--json": args.json}
    folders = {}
    if args.frames:
        from .gui.export import FOLDER_FORMATS, check_export_options
        from .io.atomic import check_name_length
        from .io.sequence import check_n_frames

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


def run_match(args) -> int:
    """Run ``morph-app match``: arguments, inputs, outputs, then the solve and the writes."""
    from .cli_options import solve_options_from_args
    from .core.landmarks import as_landmark_array
    from .core.options import MAX_LANDMARKS

    if len(args.landmark) > MAX_LANDMARKS:
        raise InputError(f"at most {MAX_LANDMARKS} landmark pairs, got {len(args.landmark)}")
    # I@S0:J@S1 names parts of drawings of several parts (cli_shapes.py reads them)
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

    from .cli_shapes import is_shape_match, run_shape_match

    if is_shape_match(args.source, args.target):  # several parts, or a chain (issue 31)
        return run_shape_match(args, landmarks, options, timing, _check_outputs)
    if part_rows:
        raise InputError("--landmark I@S0:J@S1 names parts of drawings of several parts; "
                         "for two curves give S0:S1")
    args.target = args.target[0]
    from . import io as mio
    from .core.curve import Curve

    src = mio.load_curve(args.source)
    tgt = mio.load_curve(args.target)
    _check_outputs(args, inputs=(args.source, args.target))
    if args.closed:
        src = src if src.closed else Curve(src.points, closed=True)
        tgt = tgt if tgt.closed else Curve(tgt.points, closed=True)

    from .core.match import match

    res = match(src, tgt, landmarks=landmarks, options=options)
    summary = res.as_dict()
    audit = None
    if args.audit:
        from .core.audit import audit_landmarks

        audit = audit_landmarks(src, tgt, landmarks, options=options)
        summary["audit"] = audit.as_dict()
    from .io.strict_json import strict_json_text

    if args.json == "-":
        sys.stdout.write(strict_json_text(summary))
    else:
        if args.json:
            from .io.atomic import atomic_write_text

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

        from .gui.export import export_geodesic

        schedule = timing.schedule(args.n_frames, args.fps)
        frames = res.path_at(schedule.t)
        written = export_geodesic(
            frames, args.frames, fmt=args.format, params=res.frame_params, closed=res.closed,
            landmark_params=tuple(np.asarray(res.landmarks)[:, 0]) if len(res.landmarks) else (),
            fps=args.fps, size=args.size, transparent=args.transparent,
            pingpong=args.pingpong, overwrite=args.overwrite, times=schedule.t,
            correspondence_step=args.lines, loop=args.loop)
        # with --json - stdout carries only the JSON
        print(f"wrote {len(written)} file(s) to {args.frames}",
              file=sys.stderr if args.json == "-" else sys.stdout)
    return 0


# -- examples ------------------------------------------------------------------------------
def add_examples_parser(sub) -> argparse.ArgumentParser:
    return sub.add_parser("examples", help="list the bundled examples",
                          description="List the bundled example projects (open one with "
                                      "morph-app --example NAME).")


def run_examples(args) -> int:
    from .examples import list_examples

    for ex in list_examples():
        print(f"{ex.name}\t{ex.description}")
    return 0


register_subcommand(Subcommand("match", __name__, "add_match_parser", "run_match",
                               "match two curves headless and report or export"))
register_subcommand(Subcommand("examples", __name__, "add_examples_parser", "run_examples",
                               "list the bundled examples"))
register_subcommand(Subcommand("motion", "morph_app.motion.command", "add_motion_parser",
                               "run_motion", "blend two BVH motions"))
register_subcommand(Subcommand("distances", "morph_app.collections.command",
                               "add_distances_parser", "run_distances",
                               "elastic distances between many curves"))
register_subcommand(Subcommand("nearest", "morph_app.collections.command",
                               "add_nearest_parser", "run_nearest",
                               "the curves of a collection nearest to a query"))
register_subcommand(Subcommand("mean", "morph_app.collections.command",
                               "add_mean_parser", "run_mean",
                               "the elastic (Karcher) mean of a collection of curves"))


# -- dispatch ------------------------------------------------------------------------------
def _build_sub_parser(command: Subcommand) -> argparse.ArgumentParser:
    """A parser holding only ``command`` (so no other subcommand's module is imported)."""
    parser = _Parser(prog="morph-app", description="Landmark-guided elastic morphing.")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    p = command.function(command.add_parser)(sub)
    if not isinstance(p, argparse.ArgumentParser):
        p = sub.choices[command.name]
    p.add_argument(DEBUG_FLAG, action="store_true",
                   help=f"show the traceback of an internal error (or set {DEBUG_ENV}=1)")
    return parser


def _build_app_parser(commands: list[Subcommand]) -> argparse.ArgumentParser:
    listing = "; ".join(f"{c.name} ({c.help})" if c.help else c.name for c in commands)
    parser = _Parser(
        prog="morph-app",
        description="Landmark-guided elastic morphing of curves. Opens the app; "
                    f"subcommands: {listing}. See morph-app SUBCOMMAND --help.")
    parser.add_argument("files", nargs="*",
                        help="curve files (source, target), a project, two BVH clips (Motion "
                             "mode), or a folder of curve files (Collection mode)")
    parser.add_argument("--example", metavar="NAME", help="open a bundled example")
    parser.add_argument("--screenshot", metavar="PNG",
                        help="solve (or blend, or compute a folder's map and mean), render the "
                             "window to PNG and exit")
    parser.add_argument(DEBUG_FLAG, action="store_true",
                        help=f"show the traceback of an internal error (or set {DEBUG_ENV}=1)")
    return parser


def _dispatch(argv: list[str]) -> int:
    commands = {c.name: c for c in available_subcommands()}
    if argv and argv[0] in commands:
        command = commands[argv[0]]
        args = _build_sub_parser(command).parse_args(argv)
        with _terminate_as_interrupt():
            return command.function(command.run)(args)
    args = _build_app_parser(list(commands.values())).parse_args(argv)
    for f in args.files:
        if not Path(f).exists():
            raise InputError(f"no such file: {f}")
    from .gui.app import run_app

    return run_app(args.files, args.example, args.screenshot)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread: unwinds like Ctrl-C (workers ended, caches
    saved) and exits 143."""


@contextmanager
def _terminate_as_interrupt():
    """While a subcommand runs, SIGTERM stops it the way Ctrl-C does."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Terminated()

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _debug_requested(argv: list[str]) -> bool:
    options = argv[: argv.index("--")] if "--" in argv else argv
    return DEBUG_FLAG in options or os.environ.get(DEBUG_ENV, "") not in ("", "0")


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    # a warning for the user (a resampled huge file, an SVG subpath skipped) is one line
    print(f"morph-app: warning: {message}", file=sys.stderr)


def _one_line(exc: BaseException, most: int = 400) -> str:
    # one line, and not a screenful (argparse quotes a 5000-digit argument in full)
    text = " ".join(str(exc).split())
    return text if len(text) <= most else text[: most - 1] + "…"


def _internal(exc: BaseException, debug: bool) -> int:
    if debug:
        traceback.print_exception(exc)
    else:
        print(f"morph-app: internal error: {type(exc).__name__}: {_one_line(exc)} (run with "
              f"{DEBUG_FLAG} or {DEBUG_ENV}=1 for the traceback)", file=sys.stderr)
    return 1


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code (0, 1 internal error, 2 user mistake)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = _debug_requested(argv)
    import warnings

    warnings.showwarning = _one_line_warning
    try:
        code = _dispatch(argv)
        sys.stdout.flush()  # a full disk or closed pipe on stdout shows up here, not at exit
        return code
    except InputError as exc:
        print(f"morph-app: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except SystemExit as exc:  # argparse's --help
        return exc.code if isinstance(exc.code, int) else 0
    except Terminated:
        print("morph-app: terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("morph-app: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of our output went away (e.g. `| head`): not an error of ours
        _silence_stdout()
        return 0
    except OSError as exc:
        if exc.errno not in _ENVIRONMENT_ERRNOS:
            return _internal(exc, debug)
        # a full disk, a quota or an I/O error: the machine's state, not a bug of ours
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"morph-app: error: {where or 'the output: '}cannot write ({exc.strerror or exc})",
              file=sys.stderr)
        _silence_stdout()
        return 2
    except Exception as exc:  # noqa: BLE001 - the one place every other failure becomes exit 1
        return _internal(exc, debug)


_ENVIRONMENT_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EFBIG, errno.EROFS,
                       errno.ENAMETOOLONG}


def _silence_stdout() -> None:
    # the interpreter flushes stdout at exit: after a failed write that would fail again
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):  # stdout is not a real file (tests capture it)
        pass


if __name__ == "__main__":
    sys.exit(main())
