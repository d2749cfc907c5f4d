"""The Karcher mean of a collection in the SRV shape space, with landmarks (issue 19).

The mean μ minimises ``F(μ) = 1/(2n) Σ_i θ_i²``, θ_i the great-circle angle between μ and
curve i aligned to it (seed, rotation and warp by ``match``; ``shape_space.py``). Each
iteration (Srivastava & Klassen, *Functional and Shape Data Analysis*, §9.4; fdasrsf's
``karcher_mean``):

1. align every curve to the current mean with ``match(mean, curve_i, **options)`` — with the
   landmarks, every alignment honours the labels the mean carries;
2. average the logarithms ``v_i = log_μ(q̃_i)`` (for closed curves made tangent to the closed
   curves, Theorem 2's normal space removed): ``g = mean v_i = −grad F``;
3. stop when ``|g| < tol``; otherwise step ``μ ← exp_μ(ε g)``, project (closed curves onto
   closed curves) and renormalise; a step that does not lower ``F`` (after re-aligning) is
   halved, so the history is monotone.

Landmarks: the mean carries the labels that **every** curve has (others are ignored with a
warning); a label's parameter on the mean is the average of where the aligned curves put
their labelled points, ``φ_i⁻¹(s_i)`` (on the circle for closed curves), so at convergence
the mean's landmarks sit at the labelled points of the aligned curves.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ..core.curve import Curve
from ..core.errors import Cancelled, InputError
from ..core.landmarks import circle_residual
from ..core.options import LandmarkMode, Method, SolveOptions, check_int, check_nonnegative
from ..core.warp import Warp
from ..runtime.worker_pool import WorkerPool, check_jobs
from .inputs import Collection, as_collection, pair_landmarks, solve_options
from .progress import MeanBar, as_progress
from .progress import check_callbacks as _check_callbacks
from .shape_space import (
    Grid,
    aligned_srv,
    exp_map,
    log_map,
    norm,
    project_shape,
    sampled_like_match,
    shape_curve,
    shape_srv,
    tangent_at,
)

__all__ = ["ElasticMean", "elastic_mean", "MeanNotConverged", "MEAN_BOUNDS"]

#: bounds of the mean's own settings (its iteration limit and halvings of a step)
MEAN_BOUNDS = {"max_steps": (1, 10000), "halvings": (0, 30)}


class MeanNotConverged(RuntimeWarning):
    """The Karcher iteration stopped before the gradient norm fell below ``tol``."""


@dataclass(frozen=True)
class ElasticMean:
    """A Karcher mean and how it was reached.

    Attributes
    ----------
    mean : Curve
        Unit length, centred at its centroid, sampled on the grid of ``n_samples``.
    srv : (M, d) array
        Its SRV on ``grid`` (unit L² norm; closed curves: ``∫ q|q| = 0``).
    grid : (M + 1,) array
        Reference parameters of the SRV cells.
    landmarks : dict
        Label → reference parameter on the mean (the labels every curve carries).
    aligned : tuple of Curve
        Each curve aligned to the mean (``O (c_i ∘ φ_i)`` on the grid, unit length, centred).
    warps : tuple of Warp
        φ_i with ``c_i ∘ φ_i ≈ mean`` (as ``match(mean, c_i)`` returns them).
    rotations : tuple of (d, d) arrays
    reversed : tuple of bool
    distances : (n,) array
        θ_i, the shape-space (great-circle) distance from the mean to each aligned curve.
    shooting : (n, M, d) array
        ``log_μ(q̃_i)``, tangent at the mean (input of :func:`shape_modes`).
    history : list of float
        ``F = mean θ² / 2`` after each accepted step (the first at the starting mean).
    gradient_norms : list of float
    iterations : int
    converged : bool
    message : str
    options : SolveOptions
    keys : tuple of str
        Content keys of the curves (``inputs.curve_key``), to recognise them later.
    """

    mean: Curve
    srv: np.ndarray
    grid: np.ndarray
    landmarks: dict
    aligned: tuple
    warps: tuple
    rotations: tuple
    reversed: tuple
    distances: np.ndarray
    shooting: np.ndarray = field(repr=False)
    history: list = field(repr=False)
    gradient_norms: list = field(repr=False)
    iterations: int
    converged: bool
    message: str
    options: SolveOptions = field(repr=False)
    keys: tuple = field(repr=False, default=())

    @property
    def closed(self) -> bool:
        return self.mean.closed


# -- alignment (a worker task) ---------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class _AlignProblem:
    curves: tuple
    labels: tuple
    names: tuple
    options: SolveOptions


@dataclass(frozen=True)
class _Alignment:
    t: np.ndarray
    values: np.ndarray
    rotation: np.ndarray
    reversed: bool
    elastic_energy: float


def align_chunk(problem: _AlignProblem, chunk: list, cancel) -> list[_Alignment]:
    """Align curves to a mean: items ``(i, mean_points, mean_labels)`` (a worker task)."""
    from ..core.match import match

    out = []
    for i, points, labels in chunk:
        if cancel is not None and cancel.is_set():
            break
        mean = Curve(points, closed=problem.curves[i].closed)
        try:
            res = match(mean, problem.curves[i],
                        landmarks=pair_landmarks(labels, problem.labels[i]),
                        options=problem.options, cancel=cancel)
        except Cancelled:
            break
        except InputError as exc:
            raise InputError(f"aligning {problem.names[i]} to the mean: {exc}") from None
        out.append(_Alignment(t=np.array(res.warp.t), values=np.array(res.warp.values),
                              rotation=np.array(res.rotation), reversed=bool(res.reversed),
                              elastic_energy=float(res.elastic_energy)))
    return out


# -- one evaluation of F at a candidate mean --------------------------------------------------
@dataclass
class _State:
    srv: np.ndarray
    labels: dict
    alignments: list
    aligned: list
    logs: np.ndarray
    thetas: np.ndarray

    @property
    def value(self) -> float:
        return 0.5 * float(np.mean(self.thetas ** 2))

    @property
    def gradient(self) -> np.ndarray:
        return self.logs.mean(axis=0)


class _Karcher:
    def __init__(self, coll: Collection, options: SolveOptions, grid: Grid, labels: list,
                 pool: WorkerPool, cancel, progress):
        self.coll = coll
        self.options = options
        self.grid = grid
        self.label_names = labels
        self.pool = pool
        self.cancel = cancel
        self.progress = progress
        self.hard = options.landmark_mode is LandmarkMode.HARD
        self.steps = 0
        self.accepted = np.inf

    def _targets(self, i: int, al: _Alignment):
        curve = self.coll.curves[i]
        s1 = np.array([self.coll.labels[i][k] for k in self.label_names], dtype=float)
        if al.reversed:
            curve = curve.reversed()
            s1 = np.mod(1.0 - s1, 1.0) if curve.closed else 1.0 - s1
        return curve, (s1 if self.hard else ())

    def evaluate(self, srv: np.ndarray, labels: dict) -> _State:
        """Align every curve to the mean ``srv`` carrying ``labels``; F and its gradient."""
        points = shape_curve(srv, self.grid).points
        lab = {k: labels[k] for k in self.label_names}
        items = [(i, points, lab) for i in range(len(self.coll))]
        found: dict[int, _Alignment] = {}

        def on_chunk(chunk, results):
            for (i, _, _), al in zip(chunk, results, strict=True):
                found[i] = al

        self.pool.run(align_chunk, items, on_chunk=on_chunk, cancel=self.cancel)
        alignments = [found[i] for i in range(len(self.coll))]
        n_samples = self.options.n_samples
        aligned, logs, thetas = [], [], []
        for i, al in enumerate(alignments):
            curve, extra = self._targets(i, al)
            target = sampled_like_match(curve, n_samples, extra)
            warp = Warp(al.t, al.values, closed=curve.closed)
            a = aligned_srv(target, warp, al.rotation, self.grid)
            v, theta = log_map(srv, a.q, self.grid)
            logs.append(tangent_at(srv, v, self.grid))
            thetas.append(theta)
            aligned.append(a.points)
        state = _State(srv=srv, labels=dict(labels), alignments=alignments, aligned=aligned,
                       logs=np.array(logs), thetas=np.array(thetas))
        self.steps += 1
        # a trial is kept iff it does not raise F: the objective kept so far never rises
        self.accepted = min(self.accepted, state.value)
        if self.progress is not None:
            self.progress(self.steps, self.accepted)
        return state

    def label_update(self, state: _State) -> dict:
        """The mean's label parameters: the average of ``φ_i⁻¹(s_i)`` over the curves."""
        out = {}
        closed = self.grid.closed
        for k in self.label_names:
            found: list[float] = []
            for i, al in enumerate(state.alignments):
                curve, _ = self._targets(i, al)
                s = self.coll.labels[i][k]
                if al.reversed:
                    s = (1.0 - s) % 1.0 if closed else 1.0 - s
                warp = Warp(al.t, al.values, closed=closed)
                found.append(float(warp.inverse()(s)))
            where = np.array(found)
            if closed:
                base = state.labels[k]
                out[k] = float(np.mod(base + np.mean(circle_residual(where, base)), 1.0))
            else:
                out[k] = float(np.clip(np.mean(where), 0.0, 1.0))
        return out


def _start(coll: Collection, grid: Grid, labels: list) -> tuple[np.ndarray, dict]:
    # the first curve: any member is a valid start, the iteration moves off it
    srv = project_shape(shape_srv(coll.curves[0], grid), grid)
    return srv, {k: coll.labels[0][k] for k in labels}


def elastic_mean(curves, *, landmarks=None, closed: bool | None = None, tol: float = 1e-4,
                 max_steps: int = 50, halvings: int = 8, jobs: int | None = None, client=None,
                 progress: Callable | None = None, cancel=None, **options) -> ElasticMean:
    """The Karcher mean of curves (or clips) in the SRV shape space, landmarks carried.

    Parameters
    ----------
    curves : sequence of Curve, (N, d) array_like or Motion
        All open or all closed, one dimension.
    landmarks : sequence of mapping, optional
        Per curve ``{label: parameter}``; the mean carries the labels all curves have.
    closed : bool, optional
        Closedness of array items.
    tol : float
        Stop once the gradient norm ``|mean log_μ(q̃_i)|`` is below this (radians).
    max_steps : int
        Most Karcher steps.
    halvings : int
        Most halvings of a step that does not lower F.
    jobs, client : optional
        Where the alignments run (as for ``distance_matrix``: default all cores).
    progress : callable or bool, optional
        ``progress(evaluations, F)`` after each pass of alignments, ``F`` the accepted
        objective (a rejected trial step does not show; F never rises); True: a tqdm bar
        (default in a notebook).
    cancel : object with ``is_set()``, optional
    **options
        The settings of :func:`morph_app.match` (``n_samples`` is the mean's grid size;
        ``rotation`` defaults on for closed curves, as in ``match``; ``method="auto"``,
        the default, aligns with the plain DP).

    Returns
    -------
    ElasticMean
        With ``converged=False`` and a :class:`MeanNotConverged` warning when the gradient
        norm stays above ``tol``.
    """
    # the Karcher steps need each alignment to be the DP's optimum on the mean's grid (its
    # gradient is exact there); "auto"'s polish moves warps off that grid and stalls the
    # line search, so for the mean "auto" is the plain DP
    opts = solve_options(options)
    if opts.method is Method.AUTO:
        opts = replace(opts, method=Method.DP)
    tol = check_nonnegative("tol", tol)
    max_steps = check_int("max_steps", max_steps, *MEAN_BOUNDS["max_steps"])
    halvings = check_int("halvings", halvings, *MEAN_BOUNDS["halvings"])
    workers = check_jobs(jobs, client)
    progress = as_progress(progress, "mean", MeanBar)
    _check_callbacks(progress, cancel)
    try:
        return _elastic_mean(curves, landmarks, closed, tol, max_steps, halvings, workers,
                             client, progress, cancel, opts)
    finally:
        if isinstance(progress, MeanBar):
            progress.close()


def _elastic_mean(curves, landmarks, closed, tol, max_steps, halvings, workers, client,
                  progress, cancel, opts) -> ElasticMean:
    coll = as_collection(curves, landmarks=landmarks, closed=closed, min_size=1)
    labels = coll.common_labels()
    dropped = sorted(set().union(*map(set, coll.labels)) - set(labels))
    if dropped:
        warnings.warn(f"labels not on every curve are left out of the mean: "
                      f"{', '.join(dropped)}", UserWarning, stacklevel=3)
    grid = Grid.of(opts.n_samples, coll.closed)
    problem = _AlignProblem(curves=coll.curves, labels=coll.labels, names=coll.names,
                            options=opts)
    with WorkerPool(problem, jobs=min(workers, len(coll)), client=client) as pool:
        karcher = _Karcher(coll, opts, grid, labels, pool, cancel, progress)
        srv, lab = _start(coll, grid, labels)
        state = karcher.evaluate(srv, lab)
        history = [state.value]
        gnorms = [norm(state.gradient, grid)]
        converged, message, steps = gnorms[-1] < tol, "", 0
        while not converged and steps < max_steps:
            g = state.gradient
            step = 1.0
            for _ in range(halvings + 1):
                trial_srv = project_shape(exp_map(state.srv, step * g, grid), grid)
                trial = karcher.evaluate(trial_srv, karcher.label_update(state))
                if trial.value <= state.value:
                    break
                step *= 0.5
            else:
                message = (f"no step lowers the mean squared distance after {halvings} "
                           f"halvings (gradient norm {gnorms[-1]:.3g} > tol {tol:g}); the "
                           "alignments are limited by the grid: raise n_samples or tol")
                break
            state = trial
            steps += 1
            history.append(state.value)
            gnorms.append(norm(state.gradient, grid))
            converged = gnorms[-1] < tol
    if not converged and not message:
        message = (f"no convergence in {max_steps} steps: gradient norm {gnorms[-1]:.3g} > "
                   f"tol {tol:g} (raise max_steps or tol)")
    if message:
        warnings.warn(f"elastic_mean: {message}", MeanNotConverged, stacklevel=3)
    else:
        message = f"converged in {steps} steps: gradient norm {gnorms[-1]:.3g} < tol {tol:g}"
    return _result(coll, state, grid, opts, history, gnorms, steps, converged, message)


def _result(coll, state: _State, grid: Grid, opts, history, gnorms, steps, converged,
            message) -> ElasticMean:
    mean = shape_curve(state.srv, grid)
    closed = grid.closed
    aligned = []
    for pts in state.aligned:
        c = Curve(pts[:-1] if closed else pts, closed=closed,
                  params=grid.params[:-1] if closed else grid.params)
        aligned.append(c.transformed(offset=-c.centroid()))
    warps = tuple(Warp(al.t, al.values, closed=closed) for al in state.alignments)
    return ElasticMean(
        mean=mean, srv=state.srv, grid=grid.params.copy(), landmarks=dict(state.labels),
        aligned=tuple(aligned), warps=warps,
        rotations=tuple(al.rotation for al in state.alignments),
        reversed=tuple(al.reversed for al in state.alignments),
        distances=state.thetas.copy(), shooting=state.logs.copy(), history=history,
        gradient_norms=gnorms, iterations=steps, converged=bool(converged), message=message,
        options=opts, keys=coll.keys)
