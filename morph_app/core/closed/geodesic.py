"""Geodesics between closed curves: projection (Theorem 2) and path straightening.

The SRV image of closed curves is the codimension-d submanifold ``M = {q : ∫ q|q| = 0}`` of
flat L² (paper, Theorem 2). For our piecewise-constant SRVs the constraint is discrete and
exact: ``G(q) = Σ_k h_k |q_k| q_k`` is the vector from the first node to the last, so
``G(q) = 0`` means the polyline closes. Its derivative is the normal basis of eq. (11),
``U_i(q) = |q| e_i + q_i q / |q|``, with Gram matrix ``J = Σ_k h_k (|q_k|² I + 3 q_k q_kᵀ)``.

* :func:`project_closed` moves ``q`` onto ``M`` by Newton's method along that basis
  (Srivastava et al. 2011, §4; fdasrsf's ``project_curve``), in any dimension.
* :func:`path_straighten` finds the geodesic between two unit-length points of ``M`` by
  path straightening (Srivastava, Klassen, Joshi, Jermyn 2011, §4.6) on the unit-length
  closed curves ``M ∩ {|q| = 1}``: the discrete path energy ``E = ½ ∫ |α̇|²`` is decreased
  along its gradient in the Palais metric (H¹ in the path time with fixed ends, which in flat
  space sends any path to the straight line in one step), projected onto the tangent spaces
  (closure normals and the radial direction removed); each updated curve is projected back
  onto ``M`` and scaled to unit norm (which keeps it closed). The start is the projected
  straight line in q-space. The length is the sum of the steps' angles, so at least the
  great-circle angle between the ends (the closed distance ``match`` reports,
  docs/design.md §2).
* :class:`ClosedGeodesic` places the frames in user coordinates (position, size and rotation
  interpolated separately, as for open curves).

References
----------
A. Srivastava, E. Klassen, S. Joshi, I. Jermyn, *Shape Analysis of Elastic Curves in
Euclidean Spaces*, IEEE PAMI 33(7), 2011.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..curve import Curve, Sampled
from ..errors import Cancelled, InputError, InternalError
from ..geodesic import normalized_shape, place_frames, placement_of
from ..kernel_cache import njit
from ..srv import srv_inverse, srv_transform
from ..warp import Warp

__all__ = ["ProjectionResult", "GeodesicPath", "closure_residual", "project_closed",
           "tangent_project", "straight_line_path", "path_straighten", "path_energy",
           "ClosedGeodesic"]

_TINY = 1e-300


# -- kernels ---------------------------------------------------------------------------------
@njit(cache=True, nogil=True)
def _closure(q, h, out):
    """``out = Σ_k h_k |q_k| q_k`` (the gap between the polyline's ends)."""
    d = q.shape[1]
    for c in range(d):
        out[c] = 0.0
    for k in range(q.shape[0]):
        r = 0.0
        for c in range(d):
            r += q[k, c] * q[k, c]
        r = np.sqrt(r) * h[k]
        for c in range(d):
            out[c] += r * q[k, c]


@njit(cache=True, nogil=True)
def _gram(q, h, out):
    """``J = Σ_k h_k (|q_k|² I + 3 q_k q_kᵀ)``: Gram matrix of the normal basis U_i."""
    d = q.shape[1]
    out[:, :] = 0.0
    for k in range(q.shape[0]):
        r2 = 0.0
        for c in range(d):
            r2 += q[k, c] * q[k, c]
        for a in range(d):
            out[a, a] += h[k] * r2
            for b in range(d):
                out[a, b] += 3.0 * h[k] * q[k, a] * q[k, b]


@njit(cache=True, nogil=True)
def _add_normal(q, coef, step, base, out):
    """``out = base + step · Σ_i coef_i U_i(q)`` with ``Σ_i c_i U_i = |q| c + (q·c) q / |q|``
    (Theorem 2's normal basis at ``q``)."""
    d = q.shape[1]
    for k in range(q.shape[0]):
        r2 = 0.0
        qc = 0.0
        for c in range(d):
            r2 += q[k, c] * q[k, c]
            qc += q[k, c] * coef[c]
        r = np.sqrt(r2)
        inv = 1.0 / r if r > _TINY else 0.0
        for c in range(d):
            out[k, c] = base[k, c] + step * (r * coef[c] + qc * q[k, c] * inv)


@njit(cache=True, nogil=True)
def _solve_small(a, rhs, work, out):
    """``out = a⁻¹ rhs`` for a small (d, d) system, by Gaussian elimination with partial
    pivoting in ``work`` (d, d + 1). Returns False when a pivot vanishes (singular).

    ``np.linalg.solve`` would do, but its LAPACK glue and shape checks are a third of the
    projection's compile time on an empty cache, for a 2 × 2 or 3 × 3 Gram matrix."""
    d = a.shape[0]
    for r in range(d):
        for c in range(d):
            work[r, c] = a[r, c]
        work[r, d] = rhs[r]
    for col in range(d):
        piv = col
        for r in range(col + 1, d):
            if abs(work[r, col]) > abs(work[piv, col]):
                piv = r
        if work[piv, col] == 0.0:
            return False
        if piv != col:
            for c in range(col, d + 1):
                tmp = work[col, c]
                work[col, c] = work[piv, c]
                work[piv, c] = tmp
        for r in range(col + 1, d):
            f = work[r, col] / work[col, col]
            for c in range(col, d + 1):
                work[r, c] -= f * work[col, c]
    for r in range(d - 1, -1, -1):
        acc = work[r, d]
        for c in range(r + 1, d):
            acc -= work[r, c] * out[c]
        out[r] = acc / work[r, r]
    return True


@njit(cache=True, nogil=True)
def _norm(v):
    acc = 0.0
    for c in range(v.shape[0]):
        acc += v[c] * v[c]
    return np.sqrt(acc)


@njit(cache=True, nogil=True)
def _project_one(q, h, tol, max_iter, out):
    """Newton on ``G(q) = 0`` along the normal basis, with backtracking on ``|G|``.

    Returns (iterations, final |G|). Copies are written as loops: an array-to-array slice
    assignment compiles numba's shape-error formatting (seconds, on an empty cache).
    """
    n, d = q.shape
    for k in range(n):
        for c in range(d):
            out[k, c] = q[k, c]
    g = np.empty(d)
    minus_g = np.empty(d)
    coef = np.empty(d)
    J = np.empty((d, d))
    work = np.empty((d, d + 1))
    trial = np.empty((n, d))
    g_try = np.empty(d)
    _closure(out, h, g)
    res = _norm(g)
    it = 0
    while res > tol and it < max_iter:
        _gram(out, h, J)
        for c in range(d):
            minus_g[c] = -g[c]
        if not _solve_small(J, minus_g, work, coef):
            break
        step = 1.0
        accepted = False
        for _ in range(30):
            _add_normal(out, coef, step, out, trial)
            _closure(trial, h, g_try)
            r_try = _norm(g_try)
            if r_try < res:
                for k in range(n):
                    for c in range(d):
                        out[k, c] = trial[k, c]
                for c in range(d):
                    g[c] = g_try[c]
                res = r_try
                accepted = True
                break
            step *= 0.5
        it += 1
        if not accepted:
            break
    return it, res


@njit(cache=True, nogil=True)
def _project_batch(qs, h, tol, max_iter, out, iters, resid):
    for j in range(qs.shape[0]):
        it, r = _project_one(qs[j], h, tol, max_iter, out[j])
        iters[j] = it
        resid[j] = r


@njit(cache=True, nogil=True)
def _tangent_batch(qs, vs, h, out):
    """Remove from each ``vs[j]`` its component normal to ``M`` at ``qs[j]`` (L², weights h)."""
    n_curves, n, d = qs.shape
    J = np.empty((d, d))
    work = np.empty((d, d + 1))
    coef = np.empty(d)
    b = np.empty(d)
    for j in range(n_curves):
        q = qs[j]
        v = vs[j]
        _gram(q, h, J)
        b[:] = 0.0
        for k in range(n):
            r2 = 0.0
            qv = 0.0
            for c in range(d):
                r2 += q[k, c] * q[k, c]
                qv += q[k, c] * v[k, c]
            r = np.sqrt(r2)
            inv = 1.0 / r if r > _TINY else 0.0
            for c in range(d):
                b[c] += h[k] * (r * v[k, c] + q[k, c] * qv * inv)
        if not _solve_small(J, b, work, coef):  # a degenerate curve: no normal part known
            coef[:] = 0.0
        _add_normal(q, coef, -1.0, v, out[j])


# -- projection ------------------------------------------------------------------------------
@dataclass(frozen=True)
class ProjectionResult:
    """A curve's SRV moved onto the closed-curve submanifold.

    Attributes
    ----------
    q : (M, d) array
        Projected SRV, ``|Σ h |q| q| <= tol`` unless ``converged`` is False.
    residual : float
        ``|∫ q|q||`` after projecting (the gap between the ends of the curve).
    iterations : int
    converged : bool
    """

    q: np.ndarray
    residual: float
    iterations: int
    converged: bool


def _weights(params, n_seg: int) -> np.ndarray:
    h = np.diff(np.asarray(params, dtype=float))
    if h.shape != (n_seg,) or np.any(h <= 0):
        raise InputError("params must increase strictly and have one more entry than q rows")
    return np.ascontiguousarray(h)


def closure_residual(q: np.ndarray, params: np.ndarray) -> np.ndarray:
    """``∫ q |q| dt``, (d,) array: zero exactly when the polyline of ``q`` closes."""
    q = np.asarray(q, dtype=float)
    h = np.diff(np.asarray(params, dtype=float))
    return (q * np.linalg.norm(q, axis=1)[:, None] * h[:, None]).sum(axis=0)


def project_closed(q: np.ndarray, params: np.ndarray, *, tol: float = 1e-12,
                   max_iter: int = 100) -> ProjectionResult:
    """Project a piecewise-constant SRV onto the closed curves (Theorem 2), any d.

    Parameters
    ----------
    q : (M, d) array
        SRV, one row per segment.
    params : (M + 1,) array
        Node parameters (segment weights are their differences).
    tol : float
        Stop when ``|∫ q|q|| <= tol`` (relative to ``∫ |q|²``).
    max_iter : int

    Returns
    -------
    ProjectionResult
    """
    q = np.ascontiguousarray(q, dtype=float)
    if q.ndim != 2:
        raise InputError(f"q must be an (M, d) array, got shape {q.shape}")
    h = _weights(params, len(q))
    qs, iters, resid = _project_many(q[None], h, tol, max_iter)
    return ProjectionResult(q=qs[0], residual=float(resid[0]), iterations=int(iters[0]),
                            converged=bool(resid[0] <= tol * max(_norm2(q, h), 1.0)))


def _norm2(q, h) -> float:
    return float(np.sum(np.sum(q * q, axis=1) * h))


def _project_many(qs: np.ndarray, h: np.ndarray, tol: float, max_iter: int):
    qs = np.ascontiguousarray(qs, dtype=float)
    out = np.empty_like(qs)
    iters = np.zeros(len(qs), dtype=np.int64)
    resid = np.zeros(len(qs))
    scale = max(float(np.max(np.sum(qs * qs, axis=2) @ h)), 1e-12) if len(qs) else 1.0
    _project_batch(qs, h, tol * scale, int(max_iter), out, iters, resid)
    return out, iters, resid


def _onto_preshape(qs: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Each SRV of ``qs`` (K, M, d) projected onto the closed curves, then scaled to unit
    L² norm (unit length): scaling keeps ``∫ q|q| = 0``, as ``G(cq) = c² G(q)``."""
    out = _project_many(qs, h, 1e-12, 100)[0]
    norm = np.sqrt(np.maximum(np.einsum("kmd,kmd,m->k", out, out, h), _TINY))
    return out / norm[:, None, None]


def _tangent_preshape(qs: np.ndarray, vs: np.ndarray, h: np.ndarray) -> np.ndarray:
    """The part of each ``vs[k]`` tangent to the unit-length closed curves at ``qs[k]``: the
    closure normals removed (:func:`_tangent_batch`), then the radial direction ``q``
    (orthogonal to them on ``M``: ``<q, U_i> = 2 G_i(q) = 0``)."""
    qs = np.ascontiguousarray(qs)
    out = np.empty_like(qs)
    _tangent_batch(qs, np.ascontiguousarray(vs), h, out)
    radial = np.einsum("kmd,kmd,m->k", out, qs, h) / np.maximum(
        np.einsum("kmd,kmd,m->k", qs, qs, h), _TINY)
    return out - radial[:, None, None] * qs


def tangent_project(q: np.ndarray, v: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Component of ``v`` tangent to the closed curves at ``q`` (L² on the grid), (M, d)."""
    q = np.ascontiguousarray(q, dtype=float)
    v = np.ascontiguousarray(v, dtype=float)
    h = _weights(params, len(q))
    out = np.empty((1,) + q.shape)
    _tangent_batch(q[None], v[None], h, out)
    return out[0]


# -- path straightening ----------------------------------------------------------------------
@dataclass(frozen=True)
class GeodesicPath:
    """A discrete path ``α_0 … α_K`` of closed-curve SRVs at path times ``k / K``.

    Attributes
    ----------
    q : (K + 1, M, d) array
        SRVs along the path; ``q[0]`` and ``q[-1]`` are the given ends.
    params : (M + 1,) array
        Curve parameters of the SRV segments.
    energy : float
        ``½ ∫₀¹ |α̇|² dτ`` (discrete: ``K/2 Σ |α_{k+1} − α_k|²``).
    length : float
        ``Σ 2·arcsin(|α_{k+1} − α_k| / 2)``: the length on the unit-length curves (every
        inner curve is scaled to unit norm; the ends must be), the geodesic distance once
        straightened.
    iterations : int
    converged : bool
    history : list of float
        Energy after each iteration (the first entry is the initial path's).
    """

    q: np.ndarray
    params: np.ndarray
    energy: float
    length: float
    iterations: int
    converged: bool
    history: list = field(default_factory=list, repr=False)


def _path_stats(qs: np.ndarray, h: np.ndarray) -> tuple[float, float]:
    diff = np.diff(qs, axis=0)
    seg2 = np.einsum("kmd,kmd,m->k", diff, diff, h)
    n_int = len(diff)
    # the inner curves are unit-length (and the ends, as ClosedGeodesic gives them): each
    # step's length on that sphere is the angle of its chord
    chord = np.sqrt(np.maximum(seg2, 0.0))
    return (0.5 * n_int * float(seg2.sum()),
            float(np.sum(2.0 * np.arcsin(np.minimum(chord / 2.0, 1.0)))))


def _palais_norm(grad: np.ndarray, h: np.ndarray) -> float:
    """``sqrt(K Σ_k |u_{k+1} − u_k|²)`` for inner values ``grad`` and zero ends."""
    zero = np.zeros((1,) + grad.shape[1:])
    return float(np.sqrt(_path_stats(np.concatenate([zero, grad, zero]), h)[0] * 2.0))


def path_energy(qs: np.ndarray, params: np.ndarray) -> float:
    """Discrete energy ``K/2 Σ_k |α_{k+1} − α_k|²`` of a path ``(K + 1, M, d)``."""
    qs = np.asarray(qs, dtype=float)
    return _path_stats(qs, _weights(params, qs.shape[1]))[0]


def _check_ends(q0, q1, params):
    q0 = np.ascontiguousarray(q0, dtype=float)
    q1 = np.ascontiguousarray(q1, dtype=float)
    if q0.ndim != 2 or q0.shape != q1.shape:
        raise InputError(f"end SRVs must be (M, d) arrays of one shape, got {q0.shape} and "
                         f"{q1.shape}")
    return q0, q1, _weights(params, len(q0))


def straight_line_path(q0: np.ndarray, q1: np.ndarray, params: np.ndarray,
                       n_steps: int = 16) -> np.ndarray:
    """The straight line ``(1 − τ) q0 + τ q1`` with each inner curve projected, (K+1, M, d)."""
    q0, q1, h = _check_ends(q0, q1, params)
    n_steps = int(n_steps)
    if n_steps < 1:
        raise InputError(f"a path needs at least 1 step, got {n_steps}")
    taus = np.linspace(0.0, 1.0, n_steps + 1)
    line = (1.0 - taus)[:, None, None] * q0 + taus[:, None, None] * q1
    if n_steps > 1:
        line[1:-1] = _onto_preshape(line[1:-1], h)
    return line


def path_straighten(q0: np.ndarray, q1: np.ndarray, params: np.ndarray, *,
                    n_steps: int = 16, max_iter: int = 300, tol: float = 1e-9,
                    init: np.ndarray | None = None, cancel=None) -> GeodesicPath:
    """Geodesic between two closed-curve SRVs by path straightening (any d).

    Parameters
    ----------
    q0, q1 : (M, d) arrays
        End SRVs on the same grid, both closed (``∫ q|q| = 0``).
    params : (M + 1,) array
        Grid of the SRV segments.
    n_steps : int
        Path intervals K (K + 1 curves, the ends included).
    max_iter : int
    tol : float
        Stop once an iteration lowers the energy by less than ``tol`` times the energy,
        or the Palais-gradient norm falls below ``tol`` times the path length.
    init : (K + 1, M, d) array, optional
        Starting path (default: the projected straight line).
    cancel : object with ``is_set()``, optional

    Returns
    -------
    GeodesicPath
    """
    q0, q1, h = _check_ends(q0, q1, params)
    alpha = (straight_line_path(q0, q1, params, n_steps) if init is None
             else np.array(init, dtype=float))
    n_int = alpha.shape[0] - 1
    energy, length = _path_stats(alpha, h)
    history = [energy]
    if n_int < 2:
        return GeodesicPath(q=alpha, params=np.asarray(params, dtype=float), energy=energy,
                            length=length, iterations=0, converged=True, history=history)
    # Palais metric with fixed ends: <u, w> = K Σ (u_{k+1} − u_k)·(w_{k+1} − w_k), so the
    # gradient solves K · L u = g with L the Dirichlet second-difference matrix.
    lap = 2.0 * np.eye(n_int - 1) - np.eye(n_int - 1, k=1) - np.eye(n_int - 1, k=-1)
    lap_inv = np.linalg.inv(lap)
    step = 1.0
    converged = False
    iterations = 0
    while iterations < max_iter:
        if cancel is not None and cancel.is_set():
            break
        iterations += 1
        # L² gradient of the discrete energy at the inner curves, made tangent to M
        acc = n_int * (2.0 * alpha[1:-1] - alpha[:-2] - alpha[2:])
        inner = _tangent_preshape(alpha[1:-1], acc, h)
        grad = (lap_inv @ inner.reshape(n_int - 1, -1)).reshape(inner.shape) / n_int
        grad = _tangent_preshape(alpha[1:-1], grad, h)
        gnorm = _palais_norm(grad, h)
        if gnorm <= tol * max(length, 1e-12):
            converged = True
            break
        accepted = False
        while step > 1e-6:
            trial = alpha.copy()
            trial[1:-1] = _onto_preshape(alpha[1:-1] - step * grad, h)
            e_try, l_try = _path_stats(trial, h)
            if e_try < energy:
                accepted = True
                break
            step *= 0.5
        if not accepted:
            converged = True  # no descent left at this resolution
            break
        drop = energy - e_try
        alpha, energy, length = trial, e_try, l_try
        history.append(energy)
        step = min(1.0, 2.0 * step)
        if drop <= tol * energy:
            converged = True
            break
    return GeodesicPath(q=alpha, params=np.asarray(params, dtype=float), energy=energy,
                        length=length, iterations=iterations, converged=converged,
                        history=history)


# -- frames in user coordinates --------------------------------------------------------------
_MERGE_GAP = 1e-10


def _merged_grid(frames: np.ndarray, tpar: np.ndarray, warp: Warp) -> np.ndarray:
    """The source nodes ``frames`` (0 … 1) and the preimages under the circle map ``warp``
    of the target nodes ``tpar``, sorted (preimages within ``_MERGE_GAP`` of a node or of
    each other dropped)."""
    lo, hi = float(warp.values[0]), float(warp.values[-1])
    turns = np.arange(np.floor(lo) - 1.0, np.ceil(hi) + 1.0)
    targets = (np.asarray(tpar)[None, :] + turns[:, None]).ravel()
    targets = targets[(targets > lo) & (targets < hi)]
    pre = np.sort(np.interp(targets, warp.values, warp.t))
    near = np.searchsorted(frames, pre)
    gap = np.minimum(np.abs(pre - frames[np.clip(near, 0, len(frames) - 1)]),
                     np.abs(pre - frames[np.clip(near - 1, 0, len(frames) - 1)]))
    pre = pre[(gap > _MERGE_GAP) & (pre > 0.0) & (pre < 1.0)]
    if len(pre):
        pre = pre[np.concatenate([[True], np.diff(pre) > _MERGE_GAP])]
    return np.sort(np.concatenate([frames, pre]))


def _polyline_at(nodes: np.ndarray, params: np.ndarray, where: np.ndarray) -> np.ndarray:
    """Points at parameters ``where`` of the polyline through ``nodes`` at ``params``."""
    return np.stack([np.interp(where, params, nodes[:, c]) for c in range(nodes.shape[1])],
                    axis=-1)
class ClosedGeodesic:
    """Frames of the path-straightened geodesic between a closed source and ``target ∘ φ``.

    The path runs between the SRVs of the polylines the solver matched — the source sampled
    on its grid, the target on ``target_params`` — on the merged grid of the source nodes
    and the preimages of the target nodes under φ, where ``√φ' · O q1∘φ`` is exactly
    piecewise constant: the ends are ``L²`` apart by ``√(elastic energy)`` of the match,
    and the path is straightened on the unit-length closed curves (closure and unit norm),
    so its length is at least the great-circle angle ``2·arcsin(√E / 2)``.

    Parameters
    ----------
    source, target : Curve or Sampled
        Closed curves as the user gave them (``target`` already reversed where reversal won).
    warp : Warp
        Circle map φ with ``target ∘ φ ≈ source``.
    rotation : (d, d) array
        ``O`` applied to the target in the functional.
    frame_params : (n,) array
        Source reference parameters of the frame points (``k / n``, no closing repeat).
    target_params : (m + 1,) array, optional
        The solver's target grid, closing node included (default: the target's own nodes).
    n_steps : int
        Path intervals of the straightened geodesic; frames between them are interpolated
        and projected onto the closed curves.

    Attributes
    ----------
    path : GeodesicPath
        Straightened on first use (``match`` reports the great-circle distance of the
        aligned pair and never needs it; frames and ``length`` do), then kept.
    length : float
        Length of the straightened path between the unit-length source and aligned target.
    """

    def __init__(self, source: Sampled, target: Sampled, warp: Warp, rotation: np.ndarray,
                 frame_params: np.ndarray, *, target_params: np.ndarray | None = None,
                 n_steps: int = 16, max_iter: int = 300, tol: float = 1e-9, cancel=None):
        self.frame_params = np.asarray(frame_params, dtype=float)
        frames = np.append(self.frame_params, 1.0)
        if target_params is not None:
            tpar = np.asarray(target_params, dtype=float)
        elif isinstance(target, Curve):
            tpar = target.nodes()[1]
        else:
            raise InternalError("a closed geodesic of sampled ends needs target_params")
        self._rotation = np.asarray(rotation, dtype=float)
        # the ends are laid out on first use: a match reports the great-circle distance
        # and, in a distance matrix, never looks at its geodesic
        self._inputs: tuple | None = (source, target, warp, frames, tpar)
        self._settings: dict[str, Any] = dict(n_steps=n_steps, max_iter=max_iter, tol=tol)
        self._cancel = cancel
        self._path: GeodesicPath | None = None

    def _lay_out(self) -> None:
        """The merged grid, the ends' SRVs on it and their placements (once)."""
        if self._inputs is None:
            return
        source, target, warp, frames, tpar = self._inputs
        self._grid = _merged_grid(frames, tpar, warp)
        self._frame_index = np.searchsorted(self._grid, frames)
        p0 = _polyline_at(source.sample(frames), frames, self._grid)
        p1 = _polyline_at(target.sample(tpar), tpar, np.mod(warp(self._grid), 1.0))
        p1[-1] = p1[0]
        # frames show the polylines through the frame points: placed by those
        self._start = placement_of(p0[self._frame_index])
        self._end = placement_of(p1[self._frame_index])
        self._q0 = srv_transform(normalized_shape(p0), self._grid)
        self._q1 = srv_transform(normalized_shape(p1) @ self._rotation.T, self._grid)
        self._h = np.diff(self._grid)
        self._inputs = None

    @property
    def path(self) -> GeodesicPath:
        """The straightened path (computed on first use; a cancelled straightening raises
        :class:`~morph_app.Cancelled` and is not kept)."""
        self._lay_out()
        if self._path is None:
            path = path_straighten(self._q0, self._q1, self._grid, cancel=self._cancel,
                                   **self._settings)
            if self._cancel is not None and self._cancel.is_set():
                raise Cancelled("geodesic cancelled")
            self._path = path
        return self._path

    def __getstate__(self) -> dict:
        # a result sent to another process carries its path (frames there cost nothing) and
        # not the cancel flag of the solve
        path = self.path  # straightened, and so the ends laid out, before the state is taken
        state = dict(self.__dict__)
        state["_path"] = path
        state["_cancel"] = None
        return state

    @property
    def grid(self) -> np.ndarray:
        """(M + 1,) array: the merged grid the path's SRVs live on (source nodes and the
        preimages of the target's)."""
        self._lay_out()
        return self._grid

    @property
    def length(self) -> float:
        return self.path.length

    @property
    def endpoint_srvs(self) -> tuple[np.ndarray, np.ndarray]:
        """SRVs of the unit-length source and aligned target on the merged grid (M, d)."""
        self._lay_out()
        return self._q0, self._q1

    def srvs(self, taus) -> np.ndarray:
        """SRVs on the geodesic at path times ``taus`` (between path curves: interpolated,
        then projected onto the closed curves), (K, M, d) on the merged grid."""
        taus = np.clip(np.asarray(taus, dtype=float).reshape(-1), 0.0, 1.0)
        qs = self.path.q
        n_int = len(qs) - 1
        pos = taus * n_int
        k = np.minimum(np.floor(pos).astype(int), n_int - 1)
        w = pos - k
        out = (1.0 - w)[:, None, None] * qs[k] + w[:, None, None] * qs[k + 1]
        between = (w > 1e-12) & (w < 1.0 - 1e-12)
        if np.any(between):
            out[between] = _onto_preshape(out[between], self._h)
        return out

    def shapes(self, taus) -> np.ndarray:
        """Unit-scale shapes at the frame parameters with the closing node, (K, n + 1, d)."""
        return np.stack([srv_inverse(q, self._grid)[self._frame_index]
                         for q in self.srvs(taus)])

    def frames(self, n_frames: int) -> np.ndarray:
        """``(n_frames, n, d)`` closed frames from the source to ``target ∘ φ``."""
        n_frames = int(n_frames)
        if n_frames < 2:
            raise InputError(f"a path needs at least 2 frames, got {n_frames}")
        return self.frames_at(np.linspace(0.0, 1.0, n_frames))

    def frames_at(self, taus: np.ndarray) -> np.ndarray:
        """``(K, n, d)`` closed frames at path times ``taus`` in [0, 1]."""
        taus = np.asarray(taus, dtype=float).reshape(-1)
        placed = place_frames(self.shapes(taus), taus, self._start, self._end,
                              self._rotation.T)
        return placed[:, :-1]
