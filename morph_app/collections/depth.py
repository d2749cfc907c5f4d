"""Elastic depth of every item of a collection, and its outliers (issue 35).

After fdasrvf's ``curve_depth`` (Harris, Tucker, Li & Shand, *Elastic depths for detecting
shape anomalies in functional data*, Technometrics 2021): the depth of item ``i`` is

    depth_i = 1 / (1 + median_{j ≠ i} d(i, j)),

``d`` the elastic (shape, *amplitude*) distance of ``distance_matrix``. It lies in (0, 1]; a typical
member is close to most others (deep), an odd one is far from most (shallow). The median
makes it robust: a few outliers barely move anyone else's depth. The deepest item is the
collection's elastic median, a member (unlike the Karcher mean).

``kind="phase"`` measures timing instead: ``d`` is the phase distance (the warps' Fisher–Rao
distance from the identity, at most π/2), and as in fdasrvf the depth is rescaled from its
range ``[2 / (2 + π), 1]`` to ``[0, 1]``: ``(2 + π) / π · (depth − 2 / (2 + π))``.

Outliers are the items whose depth falls below the lower fence of the depths' box plot,
``Q1 − whisker · (Q3 − Q1)`` (Tukey's rule, ``whisker = 1.5``), as the depth-based box plots
of the paper flag them; ``ranking`` orders every item from least to most deep, so the
worst candidates can be inspected whether or not they pass the fence.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import InputError
from ..core.options import check_int, check_nonnegative, choose
from ..core.phase import DistanceKind
from .labelled import DistanceMatrix, check_distance_matrix, names_of

__all__ = ["ElasticDepth", "elastic_depth", "depth_from_distances", "WHISKER"]

#: Tukey's box-plot whisker: an item is an outlier below ``Q1 − WHISKER · IQR`` of the depths
WHISKER = 1.5


@dataclass(frozen=True)
class ElasticDepth:
    """The depth of every item in its collection and the outliers it flags.

    Attributes
    ----------
    depth : (n,) array
        ``1 / (1 + median_j d(i, j))`` in (0, 1]; larger is more central.
    median_distance : (n,) array
        ``median_{j ≠ i} d(i, j)``.
    ranking : (n,) int array
        Items from least to most deep (ties: lower index first).
    outliers : (m,) int array
        Items below ``fence``, least deep first (possibly none).
    fence : float
        ``Q1 − whisker · IQR`` of ``depth``.
    whisker : float
    distances : DistanceMatrix
        The elastic distances the depth was computed from (``names`` included).
    kind : {"amplitude", "phase"}
        Which distances (phase depths are rescaled to [0, 1], see the module).
    """

    depth: np.ndarray
    median_distance: np.ndarray = field(repr=False)
    ranking: np.ndarray = field(repr=False)
    outliers: np.ndarray
    fence: float
    whisker: float = field(repr=False)
    distances: DistanceMatrix = field(repr=False)
    kind: str = "amplitude"

    @property
    def names(self) -> tuple | None:
        return self.distances.names

    @property
    def median(self) -> int:
        """The deepest item: the collection's elastic median (a member; ties: lowest index)."""
        return int(np.argmax(self.depth))

    def least_deep(self, m: int = 1) -> np.ndarray:
        """The ``m`` least deep items, least deep first."""
        m = check_int("m", m, 1, len(self.depth))
        return self.ranking[:m].copy()

    def outlier_names(self) -> list[str]:
        names = self.names or ()  # the n × n matrix always has its names
        return [names[i] for i in self.outliers]


def depth_from_distances(D, whisker: float = WHISKER, kind: str | DistanceKind = "amplitude"
                         ) -> ElasticDepth:
    """Elastic depth and outliers from a distance matrix already computed.

    Parameters
    ----------
    D : (n, n) array_like or DistanceMatrix
        Elastic distances (``n ≥ 3``: the median of one distance is no depth).
    whisker : float
        Box-plot fence factor (``1.5``: Tukey).
    kind : {"amplitude", "phase"}
        What ``D`` holds (``distance_matrix(..., kind=...)``): phase depths are rescaled.

    Returns
    -------
    ElasticDepth

    Examples
    --------
    >>> import numpy as np
    >>> from morph_app.collections import depth_from_distances
    >>> x = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 3.0])
    >>> res = depth_from_distances(np.abs(x[:, None] - x[None]))
    >>> int(res.ranking[0]), res.outliers.tolist()
    (5, [5])
    """
    names = names_of(D)
    arr = check_distance_matrix(D)
    n = len(arr)
    if n < 3:
        raise InputError(f"elastic depth needs at least 3 items, got {n}")
    whisker = check_nonnegative("whisker", whisker)
    kind = choose(DistanceKind, kind, "distance kind")
    off = ~np.eye(n, dtype=bool)
    median = np.median(arr[off].reshape(n, n - 1), axis=1)
    depth = 1.0 / (1.0 + median)
    if kind is DistanceKind.PHASE:  # fdasrvf: from [2 / (2 + π), 1] onto [0, 1]
        depth = (2 + np.pi) / np.pi * (depth - 2 / (2 + np.pi))
    ranking = np.lexsort((np.arange(n), depth))  # by depth, ties by index
    q1, q3 = np.percentile(depth, [25.0, 75.0])
    fence = float(q1 - whisker * (q3 - q1))
    outliers = np.array([i for i in ranking if depth[i] < fence], dtype=int)
    return ElasticDepth(depth=depth, median_distance=median, ranking=ranking,
                        outliers=outliers, fence=fence, whisker=whisker,
                        distances=DistanceMatrix(arr, names), kind=kind.value)


def elastic_depth(curves, landmarks=None, *, closed: bool | None = None,
                  whisker: float = WHISKER, kind: str | DistanceKind = "amplitude", names=None,
                  jobs: int | None = None, client=None,
                  cache=None, progress: Callable | None = None, cancel=None,
                  **options) -> ElasticDepth:
    """The elastic depth of every curve (or clip) in its collection, and its outliers.

    Parameters
    ----------
    curves : sequence of Curve, (N, d) array_like or Motion
        At least 3, of one kind (as for :func:`~morph_app.collections.distance_matrix`).
    landmarks : sequence of mapping, optional
        Per curve ``{label: parameter}``; a pair uses the labels both carry.
    closed : bool, optional
        Closedness of array items.
    whisker : float
        Outliers lie below ``Q1 − whisker · IQR`` of the depths.
    kind : {"amplitude", "phase"}
        Depth in shape (default) or in timing (the phase distances of the warps).
    names, jobs, client, cache, progress, cancel, **options
        As for :func:`~morph_app.collections.distance_matrix` (``match``'s settings).

    Returns
    -------
    ElasticDepth
        ``depth``, ``ranking`` (least deep first), ``outliers`` and the ``distances``.

    See Also
    --------
    depth_from_distances : the same from a matrix already computed.
    """
    from .distances import distance_matrix

    whisker = check_nonnegative("whisker", whisker)
    kind = choose(DistanceKind, kind, "distance kind")
    if hasattr(curves, "__len__") and len(curves) < 3:
        raise InputError(f"elastic depth needs at least 3 curves, got {len(curves)}")
    D = distance_matrix(curves, landmarks=landmarks, closed=closed, names=names, jobs=jobs,
                        client=client, cache=cache, progress=progress, cancel=cancel,
                        kind=kind.value, **options)
    return depth_from_distances(D, whisker=whisker, kind=kind)
