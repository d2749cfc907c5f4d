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

The package sits on top of every layer (docs/design.md "Layers") and is the only place
argparse is used: this launcher, :mod:`.match` (drawings of several parts and keyframe chains
included), :mod:`.motion`, :mod:`.collections` (``distances``, ``nearest``,
``mean``) and :mod:`.options`, the solver argument groups every subcommand shares.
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

from .. import _module_available
from ..core.errors import InputError, InternalError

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

    def error(self, message):  # argparse hook
        # the line is printed after "morph-app: error: ": name only the subcommand
        command = self.prog.removeprefix("morph-app").strip()
        raise InputError(f"{command + ': ' if command else ''}{message} (see --help)")


# -- examples ------------------------------------------------------------------------------
def add_examples_parser(sub) -> argparse.ArgumentParser:
    return sub.add_parser("examples", help="list the bundled examples",
                          description="List the bundled example projects (open one with "
                                      "morph-app --example NAME).")


def run_examples(args) -> int:
    from ..examples import list_examples

    for ex in list_examples():
        print(f"{ex.name}\t{ex.description}")
    return 0


register_subcommand(Subcommand("match", "morph_app.cli.match", "add_match_parser", "run_match",
                               "match two curves headless and report or export"))
register_subcommand(Subcommand("examples", __name__, "add_examples_parser", "run_examples",
                               "list the bundled examples"))
register_subcommand(Subcommand("motion", "morph_app.cli.motion", "add_motion_parser",
                               "run_motion", "blend two BVH motions"))
register_subcommand(Subcommand("distances", "morph_app.cli.collections",
                               "add_distances_parser", "run_distances",
                               "elastic distances between many curves"))
register_subcommand(Subcommand("nearest", "morph_app.cli.collections",
                               "add_nearest_parser", "run_nearest",
                               "the curves of a collection nearest to a query"))
register_subcommand(Subcommand("mean", "morph_app.cli.collections",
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
    from ..gui.app import run_app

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
    except Exception as exc:  # the one place every other failure becomes exit 1
        return _internal(exc, debug)


_ENVIRONMENT_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EFBIG, errno.EROFS,
                       errno.ENAMETOOLONG}


def _silence_stdout() -> None:
    # the interpreter flushes stdout at exit: after a failed write that would fail again
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):  # stdout is not a real file (tests capture it)
        pass

