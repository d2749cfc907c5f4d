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

import numpy as np

from .dct import dct2, dct3
from .energy import EnergyParts, evaluate_energy
from .errors import Cancelled, InputError
from .gradient_terms import (
    PsiGradient,
    WarpGradient,
    _make_problem,
    _Problem,
    _psi_grad,
    _psi_to_phi,
    psi_gradient,
    warp_from_psi,
    warp_gradient,
)
from .landmarks import LandmarkTerm
from .sampling import SampledCurve
from .warp import Warp

__all__ = ["GradientResult", "WarpGradient", "PsiGradient", "gradient_descent",
           "warp_gradient", "psi_gradient", "warp_from_psi"]

_ARMIJO = 1e-4      # sufficient-decrease constant of the line search
_MEMORY = 8         # quasi-Newton pairs kept
_SOBOLEV = 0.1      # coarsest length ℓ of the H¹ weight 1 / (1 + (ω ℓ)²) on Fourier modes
_LEVEL_TOL = 1e-4   # relative decrease below which a coarse level hands over to a finer one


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
    spaced grid (the usual case) the sums are a DCT (open) or a real FFT (closed), O(K log K);
    otherwise an explicit basis matrix is used.
    """

    def __init__(self, tau: np.ndarray, closed: bool, free_seed: bool, length: float,
                 dense: bool = False):
        h = np.diff(tau)
        k = len(h)
        self.closed = closed
        self.free_seed = free_seed
        self.seed_weight = 1.0
        if closed:
            m = (k - 1) // 2
            freq = 2.0 * np.pi * np.arange(1, m + 1)
            omega = np.concatenate([[0.0], freq])
        else:
            omega = np.pi * np.arange(k)
        self.weight = 1.0 / (1.0 + (omega * length) ** 2)
        self.uniform = not dense and bool(np.all(np.abs(h - 1.0 / k) <= 1e-9 / k))
        self.scaled = None
        if self.uniform:
            self.k = k
            # midpoints (i + ½)/K: the phase that turns an FFT over i into one over midpoints
            self.phase = np.exp(1j * np.pi * np.arange(len(omega)) / k)
            return
        mid = 0.5 * (tau[:-1] + tau[1:])
        if closed:
            cols = [np.ones(k), *np.cos(np.outer(freq, mid)), *np.sin(np.outer(freq, mid))]
            weight = np.concatenate([self.weight, self.weight[1:]])
        else:
            cols = list(np.cos(np.outer(omega, mid)))
            weight = self.weight
        basis = np.array(cols).T                              # (K, modes)
        basis /= np.sqrt(h @ basis ** 2)[None, :]             # unit L² norm on the pieces
        self.scaled = basis * np.sqrt(weight)[None, :]

    def _smooth(self, g: np.ndarray) -> np.ndarray:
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
    prob = _make_problem(source, target, tau, rotation, landmarks, closed)
    levels = _levels(float(smoothing), len(tau) - 1)
    if relax is None:
        relax = len(init.t) > 2
    phi = np.ascontiguousarray(init(tau), dtype=float)
    starts = [phi]
    if relax:
        starts += [_relaxed(phi, r, closed) for r in (1, 2)]

    history: list[float] = []
    step = 0
    best_x, best_energy = None, np.inf

    def report(energy: float) -> None:
        nonlocal step
        if history and energy >= history[-1]:
            return
        if history:
            step += 1
            if callback is not None:
                callback(step, energy)
        history.append(energy)

    for phi0 in starts:
        x0 = _psi_of(phi0, prob.h)
        x, energy = _descend(prob, x0, levels, free_seed, max_iter, tol, cancel, report)
        if energy < best_energy:
            best_x, best_energy = x, energy

    work = np.empty(len(tau))
    _psi_to_phi(prob.h, best_x[:-1], best_x[-1], work)
    if closed:
        work -= np.floor(work[0])        # seed in [0, 1), as for every circle map handed out
    warp = Warp(tau, work, closed=closed)
    parts = evaluate_energy(source, target, warp, rotation=rotation, landmarks=landmarks)
    start = evaluate_energy(source, target, init, rotation=rotation, landmarks=landmarks)
    if parts.total > start.total:
        # rounding can only ever cost the last bits; the result is never worse than init
        warp, parts = init, start
    return GradientResult(warp=warp, energy=parts, iterations=step, history=history)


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
             max_iter: int, tol: float, cancel, report) -> tuple[np.ndarray, float]:
    """Smoothed quasi-Newton descent from ``x = (ψ, seed)``; returns the last iterate."""
    h = prob.h
    closed = prob.closed
    work = np.empty(len(prob.tau))

    def energy_at(y: np.ndarray) -> float:
        _psi_to_phi(h, y[:-1], y[-1], work)
        cc, _, _ = prob.pieces(work)
        return prob.elastic(work, cc) + prob.landmarks(work, want_grad=False)[0]

    def grad_at(y: np.ndarray):
        parts, gp, gs = _psi_grad(prob, y[:-1], y[-1], work)
        return parts.total, np.append(gp, gs if free_seed else 0.0)

    def retract(y: np.ndarray, d: np.ndarray) -> np.ndarray:
        z = y + d
        z[:-1] = np.abs(z[:-1])          # only ψ² matters: the sign is free
        z[:-1] /= np.sqrt(float(h @ z[:-1] ** 2))
        return z

    def tangent(y: np.ndarray, d: np.ndarray) -> np.ndarray:
        d = d.copy()
        d[:-1] -= float(h @ (y[:-1] * d[:-1])) * y[:-1]
        return d

    scaled: list = [None, None, 0.0]     # the pair and smoother the last scale was for

    def scale(pair, smoother) -> float:
        """The initial inverse-Hessian scale ``sᵀy / yᵀPy`` of the newest pair (one smoother
        application per pair and level, not per step)."""
        if scaled[0] is not pair or scaled[1] is not smoother:
            s, y, _ = pair
            scaled[:] = [pair, smoother,
                         float(s @ y) / max(float(y @ smoother.apply(y)), 1e-300)]
        return scaled[2]

    level = 0
    smoother = _Smoother(prob.tau, closed, free_seed, levels[0])
    at_level = 0
    energy, g = grad_at(x)
    report(energy)
    pairs: list[tuple[np.ndarray, np.ndarray, float]] = []
    iterations = 0
    while iterations < max_iter:
        _check(cancel)
        accepted = None
        for use_memory in (bool(pairs), False):
            d = (-_two_loop(g, pairs, smoother, scale(pairs[-1], smoother)) if use_memory
                 else -smoother.apply(g))
            d = tangent(x, d)
            slope = float(g @ d)
            if not slope < 0.0:
                continue
            # quasi-Newton steps start at 1; a plain smoothed step moves ψ by at most 0.1
            alpha = 1.0 if use_memory else 0.1 / max(float(np.max(np.abs(d))), 1e-300)
            for _ in range(40):
                trial = retract(x, alpha * d)
                e_trial = energy_at(trial)
                if e_trial <= energy + _ARMIJO * alpha * slope and e_trial < energy:
                    accepted = trial
                    break
                alpha *= 0.5
            if accepted is not None:
                break
            pairs.clear()
        finest = level == len(levels) - 1
        if accepted is None:
            if finest:
                break                                     # no descent left
            level, at_level = level + 1, 0
            smoother = _Smoother(prob.tau, closed, free_seed, levels[level])
            continue
        new_energy, new_g = grad_at(accepted)
        s, y = accepted - x, new_g - g
        sy = float(s @ y)
        if sy > 1e-12 * np.sqrt(float(s @ s) * float(y @ y)):
            pairs.append((s, y, 1.0 / sy))
            if len(pairs) > _MEMORY:
                pairs.pop(0)
        decrease = energy - new_energy
        x, g, energy = accepted, new_g, new_energy
        iterations += 1
        at_level += 1
        report(energy)
        stall = (tol if finest else max(tol, _LEVEL_TOL)) * max(abs(energy), 1e-12)
        if decrease <= stall and at_level >= 2:
            if finest:
                break
            level, at_level = level + 1, 0
            smoother = _Smoother(prob.tau, closed, free_seed, levels[level])
    return x, energy


def _levels(smoothing: float, pieces: int) -> list[float]:
    """Coarse-to-fine Sobolev lengths: ``smoothing``, then ÷4 down to a grid spacing, then 0."""
    out = []
    ell = smoothing
    while ell > 1.0 / pieces:
        out.append(ell)
        ell /= 4.0
    out.append(0.0)
    return out


def _two_loop(g: np.ndarray, pairs, smoother: _Smoother, gamma: float) -> np.ndarray:
    """L-BFGS product ``H g`` with the Sobolev smoother, scaled by ``gamma``, as the initial
    inverse Hessian."""
    q = g.copy()
    alphas = []
    for s, y, rho in reversed(pairs):
        a = rho * float(s @ q)
        alphas.append(a)
        q -= a * y
    r = gamma * smoother.apply(q)
    for (s, y, rho), a in zip(pairs, reversed(alphas), strict=True):
        b = rho * float(y @ r)
        r += (a - b) * s
    return r
