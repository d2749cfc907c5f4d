"""Gradient descent for the matching functional (paper §3.1, Lemma 15, Remark 16).

:func:`gradient_descent` minimises the functional exactly as ``core/energy.py`` evaluates it,
in the ψ = √φ' representation on the unit sphere of ``L²`` (φ stays increasing with
``φ(1) = φ(0) + 1``), using the exact discrete gradient of ``gradient_terms.py``, smoothed in
a Fourier basis under a Sobolev weight, with limited-memory quasi-Newton corrections on top
of that preconditioner and an Armijo backtracking line search. Every accepted step lowers
the energy.

References
----------
M. Bauer, M. Eslitzbichler, M. Grasmair, *Landmark-Guided Elastic Shape Analysis of Human
Character Motions*, §3.1.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit

from .dct import dct2, dct3
from .energy import EnergyParts, evaluate_energy
from .errors import Cancelled, InputError
from .gradient_terms import (
    PsiGradient,
    WarpGradient,
    _make_problem,
    _Problem,
    _psi_to_phi,
    psi_gradient,
    warp_from_psi,
    warp_gradient,
)
from .landmarks import LandmarkTerm
from .sampling import SampledCurve
from .warp import Warp

__all__ = ["GradientResult", "WarpGradient", "PsiGradient", "gradient_descent",
           "NodeGridDescent", "NodeGridResult",
           "warp_gradient", "psi_gradient", "warp_from_psi"]

_ARMIJO = 1e-4      # sufficient-decrease constant of the line search
_MEMORY = 8         # quasi-Newton pairs kept
_SOBOLEV = 0.1      # coarsest length ℓ of the H¹ weight 1 / (1 + (ω ℓ)²) on Fourier modes
_LEVEL_TOL = 1e-4   # relative decrease below which a coarse level hands over to a finer one
#: up to this many even pieces the smoother is one dense (K, K) matrix product (at K = 200
#: a third of the DCT pair's time, whose NumPy overhead dominates small K); above, the DCT
OPERATOR_MAX_PIECES = 400


# -- the solver ------------------------------------------------------------------------------
@dataclass(frozen=True)
class GradientResult:
    """Outcome of :func:`gradient_descent`.

    Attributes
    ----------
    warp : Warp
        The minimiser found (never worse than the initial warp).
    energy : EnergyParts
        ``evaluate_energy`` at ``warp``.
    iterations : int
        Accepted steps.
    history : list of float
        Energy before the first step, then after each accepted step (nonincreasing).
    """

    warp: Warp
    energy: EnergyParts
    iterations: int
    history: list[float]


class _Smoother:
    """Sobolev-weighted Fourier basis of the ψ tangent space (the preconditioner).

    Open warps: ``cos(πkt)``, the derivatives of the ``sin(πkt)`` variations of φ that keep
    both ends fixed. Circle maps: ``1, cos(2πkt), sin(2πkt)``, plus the seed φ(0) as its own
    coordinate. Each mode is weighted by ``1 / (1 + (ω ℓ)²)`` (an H¹ metric of length ℓ) and
    ``P g = Σ_k w_k <g, b_k> b_k`` with the basis orthonormal on the pieces. On an evenly
    spaced grid (the usual case) ``P`` is one cached (K, K) matrix up to
    ``OPERATOR_MAX_PIECES`` pieces, above that the sums are a DCT (open) or a real FFT
    (closed), O(K log K); otherwise an explicit basis matrix is used.
    """

    def __init__(self, tau: np.ndarray, closed: bool, free_seed: bool, length: float,
                 dense: bool = False):
        h = np.diff(tau)
        k = len(h)
        self.closed = closed
        self.free_seed = free_seed
        self.seed_weight = 1.0
        self.weight = _mode_weights(k, closed, length)
        self.uniform = not dense and bool(np.all(np.abs(h - 1.0 / k) <= 1e-9 / k))
        self.scaled = None
        self.operator = None
        if self.uniform:
            self.k = k
            if k <= OPERATOR_MAX_PIECES:
                self.operator = _uniform_operator(k, closed, float(length))
                return
            # midpoints (i + ½)/K: the phase that turns an FFT over i into one over midpoints
            self.phase = np.exp(1j * np.pi * np.arange(len(self.weight)) / k)
            return
        self.scaled = _scaled_basis(tau, closed, length)

    def _smooth(self, g: np.ndarray) -> np.ndarray:
        if self.operator is not None:
            return self.operator @ g
        if self.scaled is not None:
            return self.scaled @ (self.scaled.T @ g)
        k = self.k
        if not self.closed:
            # <g, b_j> = y_j / 2 (j = 0) or y_j / √2 with y = DCT-II(g); back with DCT-III
            y = dct2(g)
            x = self.weight * y
            x[0] *= 0.5
            x[1:] *= 0.5
            return dct3(x)
        n_modes = len(self.weight)
        f = np.fft.rfft(g)[:n_modes] * np.conj(self.phase)   # Σ g_i e^{−2πi j m_i}
        x = np.zeros(k // 2 + 1, dtype=complex)
        x[:n_modes] = k * self.weight * f * self.phase      # irfft doubles modes j ≥ 1
        return np.fft.irfft(x, n=k)

    def apply(self, g: np.ndarray) -> np.ndarray:
        """``P g``: the smoothed (Riesz-represented) gradient, same layout as ``g``."""
        out = np.empty_like(g)
        out[:-1] = self._smooth(g[:-1])
        out[-1] = self.seed_weight * g[-1] if self.free_seed else 0.0
        return out


def _mode_weights(k: int, closed: bool, length: float) -> np.ndarray:
    """``1 / (1 + (ω ℓ)²)`` per Fourier mode of ``k`` pieces (cosines; circle: 1, then one
    weight per cosine/sine pair)."""
    if closed:
        omega = np.concatenate([[0.0], 2.0 * np.pi * np.arange(1, (k - 1) // 2 + 1)])
    else:
        omega = np.pi * np.arange(k)
    return 1.0 / (1.0 + (omega * length) ** 2)


def _scaled_basis(tau: np.ndarray, closed: bool, length: float) -> np.ndarray:
    """The explicit basis (K, modes), unit L² norm on the pieces, times √weight."""
    h = np.diff(tau)
    k = len(h)
    mid = 0.5 * (tau[:-1] + tau[1:])
    weight = _mode_weights(k, closed, length)
    if closed:
        freq = 2.0 * np.pi * np.arange(1, (k - 1) // 2 + 1)
        cols = [np.ones(k), *np.cos(np.outer(freq, mid)), *np.sin(np.outer(freq, mid))]
        weight = np.concatenate([weight, weight[1:]])
    else:
        cols = list(np.cos(np.outer(np.pi * np.arange(k), mid)))
    basis = np.array(cols).T                              # (K, modes)
    basis /= np.sqrt(h @ basis ** 2)[None, :]             # unit L² norm on the pieces
    return basis * np.sqrt(weight)[None, :]


@lru_cache(maxsize=32)
def _uniform_operator(k: int, closed: bool, length: float) -> np.ndarray:
    """The smoother ``P`` (K, K) of ``k`` even pieces as one matrix (read-only, shared)."""
    scaled = _scaled_basis(np.linspace(0.0, 1.0, k + 1), closed, length)
    operator = scaled @ scaled.T
    operator.setflags(write=False)
    return operator


def _validate(source, target, init, free_seed, n_nodes, max_iter, tol):
    if not isinstance(source, SampledCurve) or not isinstance(target, SampledCurve):
        raise InputError("gradient_descent needs SampledCurve inputs (see sample_for_matching)")
    if source.q.shape[1] != target.q.shape[1]:
        raise InputError(f"the source is {source.q.shape[1]}-D and the target "
                         f"{target.q.shape[1]}-D")
    if not isinstance(init, Warp):
        raise InputError("init must be a Warp")
    closed = init.closed
    if source.closed != closed or target.closed != closed:
        raise InputError("closed curves need a closed (circle-map) init warp, open ones an "
                         "open warp")
    if free_seed is None:
        free_seed = closed
    free_seed = bool(free_seed)
    if free_seed and not closed:
        raise InputError("free_seed applies to closed curves only (open warps fix φ(0) = 0)")
    v = init.values
    if abs(init.t[0]) > 1e-12 or abs(init.t[-1] - 1.0) > 1e-12:
        raise InputError("the init warp must be defined on [0, 1]")
    if closed:
        if abs(v[-1] - v[0] - 1.0) > 1e-9:
            raise InputError("a circle map needs φ(1) = φ(0) + 1")
    elif abs(v[0]) > 1e-9 or abs(v[-1] - 1.0) > 1e-9:
        raise InputError("an open init warp must have φ(0) = 0 and φ(1) = 1")
    if n_nodes is not None and int(n_nodes) < 2:
        raise InputError(f"n_nodes must be at least 2, got {n_nodes}")
    if int(max_iter) < 0:
        raise InputError(f"max_iter must be >= 0, got {max_iter}")
    if not np.isfinite(tol) or tol < 0:
        raise InputError(f"tol must be a finite number >= 0, got {tol}")
    return closed, free_seed


def _node_grid(source: SampledCurve, init: Warp, n_nodes: int | None) -> np.ndarray:
    """The source grid (or ``n_nodes`` even nodes) merged with the init warp's own nodes."""
    base = source.params if n_nodes is None else np.linspace(0.0, 1.0, int(n_nodes))
    tau = np.unique(np.concatenate([base, init.t, [0.0, 1.0]]))
    keep = np.concatenate([[True], np.diff(tau) > 1e-12])
    tau = tau[keep]
    tau[-1] = 1.0
    return tau


def gradient_descent(source: SampledCurve, target: SampledCurve, init: Warp, *, rotation=None,
                     landmarks: LandmarkTerm | None = None, max_iter: int = 200,
                     tol: float = 1e-6, callback: Callable[[int, float], None] | None = None,
                     cancel=None, free_seed: bool | None = None, n_nodes: int | None = None,
                     smoothing: float = _SOBOLEV, relax: bool | None = None) -> GradientResult:
    """Minimise the functional of docs/design.md §2 over warps, starting from ``init``.

    φ lives on a node grid (the source grid, or ``n_nodes`` evenly spaced nodes, always
    merged with ``init``'s nodes so the start is exactly ``init``) in the ψ = √φ'
    representation of Lemma 15: ψ is piecewise constant with ``∫ψ² = 1``, so every iterate
    is nondecreasing with ``φ(1) = φ(0) + 1``. Each iteration takes the exact gradient of the
    discrete functional (:func:`psi_gradient`), smooths it in a Sobolev-weighted Fourier
    basis (coarse to fine: the length ℓ starts at ``smoothing`` and is divided by 4 whenever
    progress stalls, down to 0), corrects it with limited-memory BFGS pairs, projects it onto
    the tangent space of the sphere and backtracks until the Armijo condition holds.

    The discrete functional has kinks wherever the image of a source node crosses a target
    node; a DP warp sits exactly on many of them, with slopes that jump, and is often a
    local minimum of the discrete functional in every smooth direction. With ``relax`` the
    solver also descends from copies of ``init`` whose node values are averaged over 3 and 5
    neighbouring nodes, and keeps the best result.

    Parameters
    ----------
    source, target : SampledCurve
        Unit-length curves (:func:`~morph_app.core.sampling.sample_for_matching`).
    init : Warp
        Starting warp: the identity for ``method="gradient"``, the DP warp for
        ``"dp+gradient"``; a circle map for closed curves.
    rotation : (d, d) array, optional
        ``O`` applied to the target's SRV.
    landmarks : LandmarkTerm, optional
        Soft feature term (parameter or point kind, symmetric or not).
    max_iter : int
        Accepted-step limit (per start).
    tol : float
        Stop once a step at the finest level lowers the energy by less than ``tol``
        relative to it.
    callback : callable, optional
        ``callback(step, energy)`` after each accepted step that lowers the best energy so
        far (so the reported energies never increase).
    cancel : object with ``is_set()``, optional
        Checked every iteration; raises :class:`~morph_app.core.errors.Cancelled` once set.
    free_seed : bool, optional
        Let φ(0) move (closed curves only; default: on for circle maps).
    n_nodes : int, optional
        Number of evenly spaced warp nodes instead of the source grid.
    smoothing : float
        Coarsest length ℓ of the Sobolev weight ``1 / (1 + (ωℓ)²)`` (0: plain L² gradient).
    relax : bool, optional
        Also descend from relaxed copies of ``init`` (default: when ``init`` has interior
        nodes, as DP warps do).

    Returns
    -------
    GradientResult
        ``history`` holds the best energy before the first step and after each reported step.
    """
    closed, free_seed = _validate(source, target, init, free_seed, n_nodes, max_iter, tol)
    _check(cancel)
    tau = _node_grid(source, init, n_nodes)
    grid = NodeGridDescent(source, target, tau, closed=closed, free_seed=free_seed,
                           rotation=rotation, landmarks=landmarks, smoothing=smoothing)
    if relax is None:
        relax = len(init.t) > 2
    phi = np.ascontiguousarray(init(tau), dtype=float)
    starts = [phi]
    if relax:
        starts += [_relaxed(phi, r, closed) for r in (1, 2)]

    history: list[float] = []
    step = 0

    def report(energy: float) -> None:
        nonlocal step
        if history and energy >= history[-1]:
            return
        if history:
            step += 1
            if callback is not None:
                callback(step, energy)
        history.append(energy)

    best = min((grid.run(phi0, max_iter=max_iter, tol=tol, cancel=cancel, report=report)
                for phi0 in starts), key=lambda out: out.energy)
    warp = best.warp
    parts = evaluate_energy(source, target, warp, rotation=rotation, landmarks=landmarks)
    start = evaluate_energy(source, target, init, rotation=rotation, landmarks=landmarks)
    if parts.total > start.total:
        # rounding can only ever cost the last bits; the result is never worse than init
        warp, parts = init, start
    return GradientResult(warp=warp, energy=parts, iterations=step, history=history)


class NodeGridDescent:
    """One problem's descent on a fixed node grid ``tau``, built once and run from several
    starts (the coarse levels of ``gradient_start.py`` descend 7 starts on one grid).

    Inputs are not validated (:func:`gradient_descent` does); energies are the discrete
    functional of ``gradient_terms.py``, which equals ``evaluate_energy`` for a warp with
    nodes ``tau`` (to rounding).

    Parameters
    ----------
    source, target : SampledCurve
    tau : (K + 1,) array
        Warp nodes from 0 to 1.
    closed, free_seed : bool
    rotation : (d, d) array or None
    landmarks : LandmarkTerm or None
    smoothing : float
        Coarsest Sobolev length ℓ.
    """

    def __init__(self, source: SampledCurve, target: SampledCurve, tau: np.ndarray, *,
                 closed: bool, free_seed: bool, rotation=None,
                 landmarks: LandmarkTerm | None = None, smoothing: float = _SOBOLEV):
        self.tau = tau
        self.closed = closed
        self.free_seed = free_seed
        self.problem = _make_problem(source, target, tau, rotation, landmarks, closed)
        self.levels = _levels(float(smoothing), len(tau) - 1)

    def energy(self, warp: Warp) -> float:
        """The functional of ``warp`` read at the nodes ``tau`` (exact where ``warp``'s
        nodes lie in ``tau``)."""
        x = _psi_of(np.ascontiguousarray(warp(self.tau), dtype=float), self.problem.h)
        return self.problem.psi_energy(x[:-1], x[-1])

    def run(self, phi: np.ndarray, *, max_iter: int, tol: float, cancel=None,
            report=None) -> NodeGridResult:
        """Descend from node values ``phi`` (K + 1,); ``report(energy)`` after each step."""
        x0 = _psi_of(phi, self.problem.h)
        x, energy, iterations = _descend(self.problem, x0, self.levels, self.free_seed,
                                         max_iter, tol, cancel, report or _ignore)
        work = np.empty(len(self.tau))
        _psi_to_phi(self.problem.h, x[:-1], x[-1], work)
        if self.closed:
            work -= np.floor(work[0])    # seed in [0, 1), as for every circle map handed out
        return NodeGridResult(warp=Warp(self.tau, work, closed=self.closed), energy=energy,
                              iterations=iterations)


@dataclass(frozen=True)
class NodeGridResult:
    """Outcome of :meth:`NodeGridDescent.run`: the warp, its energy (the discrete
    functional) and the accepted steps."""

    warp: Warp
    energy: float
    iterations: int


def _ignore(energy: float) -> None:
    """A report that records nothing."""


def _check(cancel) -> None:
    if cancel is not None and cancel.is_set():
        raise Cancelled("the solve was cancelled")


def _psi_of(phi: np.ndarray, h: np.ndarray) -> np.ndarray:
    """``(ψ, seed)`` of node values φ: ψ = √slope, normalised to ``Σ h ψ² = 1``."""
    psi = np.sqrt(np.maximum(np.diff(phi) / h, 0.0))
    psi /= np.sqrt(float(h @ psi ** 2))
    return np.append(psi, phi[0])


def _relaxed(phi: np.ndarray, r: int, closed: bool) -> np.ndarray:
    """φ averaged over ``2r + 1`` neighbouring nodes (ends kept; odd reflection at the ends)."""
    n = len(phi)
    if n < 2 * r + 3:
        return phi.copy()
    if closed:
        core = phi[:-1]
        pad = np.concatenate([core[-r:] - 1.0, core, core[:r] + 1.0, [phi[-1] + 0.0]])[:-1]
        out = np.convolve(pad, np.ones(2 * r + 1) / (2 * r + 1), mode="valid")
        out += phi[0] - out[0]           # keep the seed (it may be fixed)
        return np.maximum.accumulate(np.append(out, out[0] + 1.0))
    lo, hi = phi[0], phi[-1]
    pad = np.concatenate([2 * lo - phi[r:0:-1], phi, 2 * hi - phi[-2:-r - 2:-1]])
    out = np.convolve(pad, np.ones(2 * r + 1) / (2 * r + 1), mode="valid")
    out[0], out[-1] = lo, hi
    return np.maximum.accumulate(out)


def _descend(prob: _Problem, x: np.ndarray, levels: list[float], free_seed: bool,
             max_iter: int, tol: float, cancel, report):
    """Smoothed quasi-Newton descent from ``x = (ψ, seed)``: the last iterate, its energy
    and the accepted steps."""
    h = prob.h
    closed = prob.closed
    n = len(x)
    memory = _Memory(n)
    trial = np.empty(n)
    g_new = np.empty(n)

    def energy_grad(y: np.ndarray, out: np.ndarray) -> float:
        total = prob.psi_energy_grad(y[:-1], y[-1], out).total
        if not free_seed:
            out[-1] = 0.0
        return total

    level = 0
    smoother = _Smoother(prob.tau, closed, free_seed, levels[0])
    at_level = 0
    x = x.copy()
    g = np.empty(n)
    energy = energy_grad(x, g)
    report(energy)
    iterations = 0
    while iterations < max_iter:
        _check(cancel)
        accepted = False
        for use_memory in (memory.count > 0, False):
            d = (-memory.product(g, smoother) if use_memory else -smoother.apply(g))
            _to_tangent(x, d, h)
            slope = float(g @ d)
            if not slope < 0.0:
                continue
            # quasi-Newton steps start at 1; a plain smoothed step moves ψ by at most 0.1
            alpha = 1.0 if use_memory else 0.1 / max(float(np.max(np.abs(d))), 1e-300)
            for _ in range(40):
                _retract(x, d, alpha, h, trial)
                e_trial = prob.psi_energy(trial[:-1], trial[-1])
                if e_trial <= energy + _ARMIJO * alpha * slope and e_trial < energy:
                    accepted = True
                    break
                alpha = _backtrack(alpha, slope, e_trial - energy)
            if accepted:
                break
            memory.clear()
        finest = level == len(levels) - 1
        if not accepted:
            if finest:
                break                                     # no descent left
            level, at_level = level + 1, 0
            smoother = _Smoother(prob.tau, closed, free_seed, levels[level])
            continue
        new_energy = energy_grad(trial, g_new)
        memory.add(trial - x, g_new - g)
        decrease = energy - new_energy
        x, trial = trial, x
        g, g_new = g_new, g
        energy = new_energy
        iterations += 1
        at_level += 1
        report(energy)
        stall = (tol if finest else max(tol, _LEVEL_TOL)) * max(abs(energy), 1e-12)
        if decrease <= stall and at_level >= 2:
            if finest:
                break
            level, at_level = level + 1, 0
            smoother = _Smoother(prob.tau, closed, free_seed, levels[level])
    return x, energy, iterations


def _backtrack(alpha: float, slope: float, rise: float) -> float:
    """The next trial step after ``alpha`` failed: the minimiser of the quadratic through
    ``E(0)``, the slope ``E'(0) = slope`` and ``E(alpha) − E(0) = rise``, kept within
    ``[0.1, 0.5] · alpha`` (plain halving where that quadratic has no minimum)."""
    curvature = rise - slope * alpha
    if not (curvature > 0.0 and np.isfinite(curvature)):
        return 0.5 * alpha
    step = -slope * alpha * alpha / (2.0 * curvature)
    return min(max(step, 0.1 * alpha), 0.5 * alpha)


class _Memory:
    """The newest ``_MEMORY`` quasi-Newton pairs ``(s, y)``, oldest first, as arrays."""

    def __init__(self, n: int):
        self.s = np.empty((_MEMORY, n))
        self.y = np.empty((_MEMORY, n))
        self.rho = np.empty(_MEMORY)
        self.alphas = np.empty(_MEMORY)
        self.count = 0
        self._added = 0                  # pairs ever added: names the newest one
        self._scaled = (-1, None, 0.0)   # (pair, smoother, scale) of the last scale

    def clear(self) -> None:
        self.count = 0

    def add(self, s: np.ndarray, y: np.ndarray) -> None:
        """Keep the pair where it has positive curvature ``sᵀy``."""
        sy = float(s @ y)
        if not sy > 1e-12 * np.sqrt(float(s @ s) * float(y @ y)):
            return
        if self.count == _MEMORY:
            self.s[:-1] = self.s[1:]
            self.y[:-1] = self.y[1:]
            self.rho[:-1] = self.rho[1:]
            self.count -= 1
        self.s[self.count] = s
        self.y[self.count] = y
        self.rho[self.count] = 1.0 / sy
        self.count += 1
        self._added += 1

    def _scale(self, smoother: _Smoother) -> float:
        """The initial inverse-Hessian scale ``sᵀy / yᵀPy`` of the newest pair (one smoother
        application per pair and level, not per step)."""
        pair, owner, value = self._scaled
        if pair != self._added or owner is not smoother:
            y = self.y[self.count - 1]
            value = (1.0 / self.rho[self.count - 1]) / max(float(y @ smoother.apply(y)),
                                                            1e-300)
            self._scaled = (self._added, smoother, value)
        return value

    def product(self, g: np.ndarray, smoother: _Smoother) -> np.ndarray:
        """L-BFGS product ``H g`` (two-loop recursion) with the Sobolev smoother, scaled, as
        the initial inverse Hessian."""
        q = g.copy()
        _lbfgs_newest_first(q, self.s, self.y, self.rho, self.count, self.alphas)
        r = self._scale(smoother) * smoother.apply(q)
        _lbfgs_oldest_first(r, self.s, self.y, self.rho, self.count, self.alphas)
        return r


@njit(cache=True, nogil=True)
def _lbfgs_newest_first(q, s, y, rho, count, alphas):
    """First loop of the two-loop recursion, in place on ``q`` (n,): newest pair first."""
    for i in range(count - 1, -1, -1):
        a = 0.0
        for m in range(len(q)):
            a += s[i, m] * q[m]
        a *= rho[i]
        alphas[i] = a
        for m in range(len(q)):
            q[m] -= a * y[i, m]


@njit(cache=True, nogil=True)
def _lbfgs_oldest_first(r, s, y, rho, count, alphas):
    """Second loop of the two-loop recursion, in place on ``r`` (n,): oldest pair first."""
    for i in range(count):
        b = 0.0
        for m in range(len(r)):
            b += y[i, m] * r[m]
        b *= rho[i]
        for m in range(len(r)):
            r[m] += (alphas[i] - b) * s[i, m]


@njit(cache=True, nogil=True)
def _retract(x, d, alpha, h, out):
    """``out`` = the point ``x + alpha d`` pulled back onto ``Σ h ψ² = 1`` (|ψ|: only ψ²
    matters); the seed (last entry) moves freely. ``x``, ``d``, ``out`` (K + 1,)."""
    k = len(h)
    norm = 0.0
    for j in range(k):
        v = abs(x[j] + alpha * d[j])
        out[j] = v
        norm += h[j] * v * v
    scale = 1.0 / np.sqrt(norm)
    for j in range(k):
        out[j] *= scale
    out[k] = x[k] + alpha * d[k]


@njit(cache=True, nogil=True)
def _to_tangent(x, d, h):
    """Project ``d`` (K + 1,) in place onto the sphere's tangent space at ``x``'s ψ."""
    k = len(h)
    dot = 0.0
    for j in range(k):
        dot += h[j] * x[j] * d[j]
    for j in range(k):
        d[j] -= dot * x[j]


def _levels(smoothing: float, pieces: int) -> list[float]:
    """Coarse-to-fine Sobolev lengths: ``smoothing``, then ÷4 down to a grid spacing, then 0."""
    out = []
    ell = smoothing
    while ell > 1.0 / pieces:
        out.append(ell)
        ell /= 4.0
    out.append(0.0)
    return out
