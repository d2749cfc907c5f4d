"""The solver settings as command-line arguments, shared by every subcommand.

:func:`add_solver_arguments` (and :func:`add_descent_arguments`) put the options on a parser,
their help quoting the bounds ``SolveOptions`` enforces; :func:`solve_options_from_args`
turns the parsed values into a :class:`~morph_app.core.options.SolveOptions`, and
:func:`cli_solve_options` rewords its messages with the option the user typed. Only
argparse and ``core.options`` load here, so building a parser imports neither numba nor
scipy (tests/test_imports.py).

It sits in ``morph_app/cli/``, on top of the layers (docs/design.md §1): every command —
``match`` and the collection and motion subcommands — reads the same solver arguments, and
argparse has no place below the command line.
"""

from __future__ import annotations

import argparse

from ..core.errors import InputError
from ..core.options import BOUNDS, SolveOptions

__all__ = ["OPTION_NAMES", "LANDMARK_LAM", "add_solver_arguments", "add_descent_arguments",
           "solve_options_from_args", "cli_solve_options"]

# SolveOptions names its fields in its messages; the user typed the option
OPTION_NAMES = {"n_samples": "--samples", "neighborhood": "--neighborhood",
                "max_iter": "--max-iter", "lam": "--lam", "tol": "--tol"}
# --lam when it is not given but landmarks are: they should count
LANDMARK_LAM = 10.0


def _bounds(name: str) -> str:
    return "{}-{}".format(*BOUNDS[name])


def add_solver_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--closed --method --lam --hard --samples --neighborhood --no-rotation --reversal``.

    Read back with :func:`solve_options_from_args`.
    """
    parser.add_argument("--closed", action="store_true", help="treat the curves as closed")
    parser.add_argument("--method", default="auto",
                        help="auto | dp | gradient | dp+gradient (default auto: the DP and, "
                             "for open curves, a gradient polish kept where lower)")
    parser.add_argument("--lam", type=float, default=None,
                        help=f"landmark weight λ >= 0 (default 0, or {LANDMARK_LAM:g} when "
                             "landmarks are given)")
    parser.add_argument("--hard", action="store_true", help="honour the landmarks exactly")
    parser.add_argument("--samples", type=int, default=200,
                        help=f"grid size per curve ({_bounds('n_samples')}, default 200)")
    parser.add_argument("--neighborhood", type=int, default=7,
                        help=f"largest DP step ({_bounds('neighborhood')}, default 7)")
    parser.add_argument("--no-rotation", action="store_true",
                        help="closed curves: do not factor out rotation")
    parser.add_argument("--reversal", action="store_true",
                        help="also try the reversed target")


def add_descent_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the gradient descent's ``--max-iter`` and ``--tol``."""
    parser.add_argument("--max-iter", type=int, default=200,
                        help=f"gradient descent iterations ({_bounds('max_iter')}, "
                             "default 200)")
    parser.add_argument("--tol", type=float, default=1e-6,
                        help="gradient descent tolerance >= 0 (default 1e-6)")


def solve_options_from_args(args: argparse.Namespace, has_landmarks: bool,
                            **settings) -> SolveOptions:
    """The options of :func:`add_solver_arguments` (and any further ``settings``), checked.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed by a parser that :func:`add_solver_arguments` filled.
    has_landmarks : bool
        Whether landmarks were given: an unset ``--lam`` is then ``LANDMARK_LAM``, else 0.
    **settings
        More ``SolveOptions`` fields (``max_iter=args.max_iter``).
    """
    lam = args.lam if args.lam is not None else (LANDMARK_LAM if has_landmarks else 0.0)
    return cli_solve_options(dict(method=args.method, lam=lam,
                                  landmark_mode="hard" if args.hard else "soft",
                                  n_samples=args.samples, neighborhood=args.neighborhood,
                                  rotation=False if args.no_rotation else None,
                                  allow_reversal=args.reversal, **settings))


def cli_solve_options(settings: dict) -> SolveOptions:
    """``SolveOptions(**settings)``; a refused value is named by its option (``--samples``)."""
    try:
        return SolveOptions(**settings)
    except InputError as exc:
        text = str(exc)
        field = text.split(" ", 1)[0]
        if field in OPTION_NAMES:
            text = OPTION_NAMES[field] + text[len(field):]
        raise InputError(text) from None
