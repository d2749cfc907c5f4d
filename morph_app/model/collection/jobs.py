"""Collection mode's jobs: the distances solved row by row, and the Karcher mean with its
principal modes; the bodies the app's worker runs, on immutable requests (Qt-free).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ...core.options import Method, SolveOptions

if TYPE_CHECKING:  # the collections package loads numba: only where a job runs
    from ...collections.mean import ElasticMean
    from ...collections.modes import ShapeModes

__all__ = ["MAX_MODES", "MEAN_STEPS", "MEAN_TOL", "row_pairs", "PairDistance",
           "DistanceRequest", "DistanceOutput", "solve_pair", "run_distances", "MeanRequest",
           "MeanOutput", "run_mean"]

#: most principal modes shown
MAX_MODES = 3
#: the mean's iteration limit and gradient tolerance (radians) in the app
MEAN_STEPS = 30
MEAN_TOL = 1e-3


def row_pairs(n: int) -> list[list[tuple[int, int]]]:
    """Rows of pairs in the order they are solved: row ``k`` is ``[(0, k), …, (k-1, k)]``."""
    return [[(i, k) for i in range(k)] for k in range(1, n)]


# -- the distance job ---------------------------------------------------------------------
@dataclass(frozen=True)
class PairDistance:
    """One solved entry: ``match(curves[i], curves[j]).distance`` with ``i < j``."""

    i: int
    j: int
    distance: float


@dataclass(frozen=True)
class DistanceRequest:
    """A snapshot of what to solve (immutable: the worker reads it freely).

    Attributes
    ----------
    curves : tuple of Curve
    labels : tuple of dict
    options : SolveOptions
    pairs : tuple of (i, j)
        The pairs still to solve, ``i < j``, in row order.
    """

    curves: tuple
    labels: tuple
    options: SolveOptions
    pairs: tuple


@dataclass(frozen=True)
class DistanceOutput:
    """Every pair the job solved."""

    pairs: tuple


def solve_pair(request: DistanceRequest, i: int, j: int, cancel=None) -> float:
    """``match(curves[i], curves[j]).distance`` with the labels both carry; for shapes of
    several parts (:class:`~morph_app.collections.inputs.PartsItem`),
    ``match_shapes(...).distance``."""
    from ...collections.inputs import PartsItem, pair_landmarks
    from ...core.match import match

    a, b = request.curves[i], request.curves[j]
    if isinstance(a, PartsItem):
        from ...core.parts import match_shapes

        return float(match_shapes(a.parts, b.parts, options=request.options,
                                  cancel=cancel).distance)

    lm = pair_landmarks(request.labels[i], request.labels[j])
    return float(match(request.curves[i], request.curves[j], landmarks=lm,
                       options=request.options, cancel=cancel).distance)


def run_distances(request: DistanceRequest, progress: Callable[[PairDistance], None] | None
                  = None, cancel=None) -> DistanceOutput:
    """The job body: solve ``request.pairs`` in order, reporting each as it finishes.

    Raises :class:`~morph_app.Cancelled` (from ``match``) once ``cancel`` is set.
    """
    from ...core.errors import Cancelled

    done = []
    for i, j in request.pairs:
        if cancel is not None and cancel.is_set():
            raise Cancelled("cancelled")
        item = PairDistance(i, j, solve_pair(request, i, j, cancel))
        done.append(item)
        if progress is not None:
            progress(item)
    return DistanceOutput(pairs=tuple(done))


# -- the mean job -----------------------------------------------------------------------------
@dataclass(frozen=True)
class MeanRequest:
    """What the mean job needs (immutable)."""

    curves: tuple
    labels: tuple
    options: SolveOptions
    max_steps: int = MEAN_STEPS
    tol: float = MEAN_TOL


@dataclass(frozen=True)
class MeanOutput:
    """The Karcher mean and its principal modes.

    Attributes
    ----------
    mean : morph_app.collections.ElasticMean
    modes : morph_app.collections.ShapeModes
    dropped : tuple of str
        Labels left out of the mean because some shape lacks them.
    """

    mean: ElasticMean
    modes: ShapeModes
    dropped: tuple = ()


def run_mean(request: MeanRequest, progress: Callable | None = None,
             cancel=None) -> MeanOutput:
    """The job body: ``elastic_mean`` then ``shape_modes`` (serial, in the job's thread).

    ``progress(evaluations, F)`` after each pass of alignments.
    """
    from ...collections.mean import elastic_mean
    from ...collections.modes import shape_modes

    # the mean carries the labels every shape has; the others are said, not warned about
    common = set.intersection(*(set(lab) for lab in request.labels))
    dropped = tuple(sorted(set().union(*request.labels) - common))
    labels = ([{k: v for k, v in lab.items() if k in common} for lab in request.labels]
              if common else None)
    # not converging is said in the result's message (the panel shows it) and warned as a
    # MeanNotConverged; catch_warnings is not used: it changes global state from a thread
    # the mean aligns with the plain DP ("auto"'s polish stalls its line search: mean.py)
    options = request.options
    if options.method.value == "auto":
        options = dataclasses.replace(options, method=Method.DP)
    mean = elastic_mean(list(request.curves), landmarks=labels, tol=request.tol,
                        max_steps=request.max_steps, jobs=1, progress=progress,
                        cancel=cancel, options=options)
    k = min(MAX_MODES, len(request.curves) - 1)
    modes = shape_modes(mean=mean, k=k, jobs=1, cancel=cancel)
    return MeanOutput(mean=mean, modes=modes, dropped=dropped)
