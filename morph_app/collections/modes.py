"""Principal modes of a collection: tangent PCA at the Karcher mean (issue 19).

Each curve aligned to the mean gives a tangent vector ``v_i = log_μ(q̃_i)`` (``mean.py``);
principal directions are the eigenvectors of their covariance in the L² inner product of
the mean's grid (Srivastava & Klassen §9.5; fdasrsf's ``shape_pca``, geomstats'
``TangentPCA``), their variances the eigenvalues. The shape at ``c`` standard deviations
along mode ``j`` is ``exp_μ(c σ_j e_j)``, projected back onto the closed curves for closed
collections.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.curve import Curve
from ..core.errors import InputError
from ..core.options import check_int
from .mean import ElasticMean, _Karcher, _result, elastic_mean
from .shape_space import Grid, exp_map, project_shape, shape_curve

__all__ = ["ShapeModes", "shape_modes", "SIGMAS"]

#: standard deviations of the shapes shown along each mode
SIGMAS = (-2.0, -1.0, 0.0, 1.0, 2.0)


@dataclass(frozen=True)
class ShapeModes:
    """Principal directions at the mean, their variances and shapes along them.

    Attributes
    ----------
    mean : ElasticMean
    components : (k, M, d) array
        Orthonormal tangent directions ``e_j`` (L² on the mean's grid), by variance.
    variances : (k,) array
        ``σ_j²``, decreasing.
    explained : (k,) array
        Share of the total variance of every mode.
    scores : (n, k) array
        ``<v_i − v̄, e_j>`` of each curve.
    sigmas : tuple of float
        The multiples of ``σ_j`` in ``shapes``.
    shapes : tuple of tuple of Curve
        ``shapes[j][m]``: the shape at ``sigmas[m] · σ_j`` along mode ``j`` (unit length).
    """

    mean: ElasticMean = field(repr=False)
    components: np.ndarray = field(repr=False)
    variances: np.ndarray
    explained: np.ndarray
    scores: np.ndarray = field(repr=False)
    sigmas: tuple
    shapes: tuple = field(repr=False)

    def along(self, mode: int, c: float) -> Curve:
        """The shape ``c`` standard deviations along ``mode`` (for a slider)."""
        mode = check_int("mode", mode, 0, len(self.variances) - 1)
        grid = Grid(params=self.mean.grid, closed=self.mean.closed)
        v = float(c) * np.sqrt(self.variances[mode]) * self.components[mode]
        return shape_curve(project_shape(exp_map(self.mean.srv, v, grid), grid), grid)


def _shooting(curves, mean: ElasticMean, jobs, client, cancel) -> np.ndarray:
    """Tangent vectors of ``curves`` at ``mean``: its own, or from a fresh alignment."""
    from ..runtime.worker_pool import WorkerPool, check_jobs
    from .inputs import as_collection
    from .mean import _AlignProblem

    if curves is None:
        return mean.shooting
    closed = mean.closed
    coll = as_collection(curves, closed=closed, min_size=2)
    if coll.keys == mean.keys:
        return mean.shooting
    workers = check_jobs(jobs, client)
    grid = Grid(params=mean.grid, closed=closed)
    problem = _AlignProblem(curves=coll.curves, labels=coll.labels, names=coll.names,
                            options=mean.options)
    with WorkerPool(problem, jobs=min(workers, len(coll)), client=client) as pool:
        karcher = _Karcher(coll, mean.options, grid, [], pool, cancel, None)
        state = karcher.evaluate(mean.srv, {})
    return _result(coll, state, grid, mean.options, [], [], 0, True, "").shooting


def shape_modes(curves=None, mean: ElasticMean | None = None, k: int = 3, *,
                jobs: int | None = None, client=None, cancel=None, **options) -> ShapeModes:
    """Tangent PCA at the Karcher mean: ``k`` principal modes with ±2σ shapes.

    Parameters
    ----------
    curves : sequence of Curve, (N, d) array_like or Motion, optional
        The collection (at least 2). Omitted: the curves ``mean`` was computed from.
    mean : ElasticMean, optional
        A mean from :func:`elastic_mean`; computed from ``curves`` and ``options`` when
        omitted. Curves other than the mean's own are aligned to it once.
    k : int
        Number of modes, at most ``n − 1``.
    jobs, client, cancel
        As for :func:`elastic_mean`.
    **options
        For :func:`elastic_mean` when ``mean`` is omitted (with ``mean`` given, its
        settings are used and extra options are an error).

    Returns
    -------
    ShapeModes
    """
    if mean is None:
        if curves is None:
            raise InputError("shape_modes needs curves or a mean")
        mean = elastic_mean(curves, jobs=jobs, client=client, cancel=cancel, **options)
    elif not isinstance(mean, ElasticMean):
        raise InputError(f"mean must be an ElasticMean (from elastic_mean), got "
                         f"{type(mean).__name__}")
    elif options:
        raise InputError("with mean= given the mean's own settings are used; drop "
                         f"{', '.join(sorted(options))}")
    v = np.asarray(_shooting(curves, mean, jobs, client, cancel), dtype=float)
    n = len(v)
    if n < 2:
        raise InputError("shape modes need at least 2 curves")
    k = check_int("k", k, 1, n - 1)
    grid = Grid(params=mean.grid, closed=mean.closed)
    w = np.sqrt(grid.weights)[None, :, None]
    flat = (v * w).reshape(n, -1)
    centred = flat - flat.mean(axis=0)
    _, s, vt = np.linalg.svd(centred, full_matrices=False)
    var_all = s ** 2 / (n - 1)
    total = float(var_all.sum())
    components = vt[:k].reshape((k,) + v.shape[1:]) / w[0]
    scores = centred @ vt[:k].T
    variances = var_all[:k]
    explained = variances / total if total > 0 else np.zeros(k)
    shapes = []
    for j in range(k):
        row = []
        for c in SIGMAS:
            step = c * np.sqrt(variances[j]) * components[j]
            row.append(shape_curve(project_shape(exp_map(mean.srv, step, grid), grid), grid))
        shapes.append(tuple(row))
    return ShapeModes(mean=mean, components=components, variances=variances,
                      explained=explained, scores=scores, sigmas=SIGMAS, shapes=tuple(shapes))
