"""Gradient descent for the matching functional (paper §3.1, Lemma 15, Remark 16).

:func:`gradient_descent` minimises the functional exactly as ``core/energy.py`` evaluates it,
in the ψ = √φ' representation on the unit sphere of ``L²`` (φ stays increasing with
``φ(1) = φ(0) + 1``), using the exact discrete gradient of ``gradient/terms.py``, smoothed in
a Fourier basis under a Sobolev weight, with limited-memory quasi-Newton corrections on top
of that preconditioner and an Armijo backtracking line search (halving). Every accepted step
lowers the energy.

Up to ``OPERATOR_MAX_PIECES`` pieces (landmark terms included), each iteration is one
compiled step (:func:`_iterate`, up to ``_CHUNK`` per call) over plain arrays, the smoother of
every coarse-to-fine level a dense operator built once per node grid; otherwise the same
iteration runs in Python (:func:`_descend`, the compiled step's test reference).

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

from ..energy import EnergyParts, evaluate_energy
from ..errors import Cancelled, InputError
from ..kernel_cache import njit
from ..landmarks import LandmarkTerm
from ..sampling import SampledCurve
from ..warp import Warp
from .dct import dct2, dct3
from .terms import (
    PsiGradient,
    WarpGradient,
    _landmark_terms,
    _make_problem,
    _Problem,
    _psi_elastic,
    _psi_elastic_grad,
    _psi_to_phi,
    psi_gradient,
    warp_from_psi,
    warp_gradient,
)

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


def _unit_basis(tau: np.ndarray, closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """The explicit basis (K, modes), unit L² norm on the pieces, and each column's
    frequency ω (the weight of length ℓ is ``1 / (1 + (ωℓ)²)``)."""
    h = np.diff(tau)
    k = len(h)
    mid = 0.5 * (tau[:-1] + tau[1:])
    if closed:
        freq = 2.0 * np.pi * np.arange(1, (k - 1) // 2 + 1)
        cols = [np.ones(k), *np.cos(np.outer(freq, mid)), *np.sin(np.outer(freq, mid))]
        omega = np.concatenate([[0.0], freq, freq])
    else:
        omega = np.pi * np.arange(k)
        cols = list(np.cos(np.outer(omega, mid)))
    basis = np.array(cols).T                              # (K, modes)
    basis /= np.sqrt(h @ basis ** 2)[None, :]             # unit L² norm on the pieces
    return basis, omega


def _scaled_basis(tau: np.ndarray, closed: bool, length: float) -> np.ndarray:
    """The explicit basis (K, modes), unit L² norm on the pieces, times √weight."""
    basis, omega = _unit_basis(tau, closed)
    return basis * np.sqrt(1.0 / (1.0 + (omega * length) ** 2))[None, :]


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
    starts (the coarse levels of ``gradient/start.py`` descend 7 starts on one grid).

    Inputs are not validated (:func:`gradient_descent` does); energies are the discrete
    functional of ``gradient/terms.py``, which equals ``evaluate_energy`` for a warp with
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
        self._smoothers: list[_Smoother | None] = [None] * len(self.levels)
        self._operators: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def smoother(self, level: int) -> _Smoother:
        """The preconditioner of coarse-to-fine ``level`` (built once per grid)."""
        out = self._smoothers[level]
        if out is None:
            out = _Smoother(self.tau, self.closed, self.free_seed, self.levels[level])
            self._smoothers[level] = out
        return out

    def operators(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Every level's smoother for the compiled loop (built once per grid), or None where
        the loop stays in Python (more than ``OPERATOR_MAX_PIECES`` pieces).

        ``(operators, basis, weights)``: on an even grid ``operators`` (levels, K, K) holds
        each level's ``P`` (shared, cached); otherwise ``operators`` is empty and
        ``P g = B (w ⊙ Bᵀ g)`` with the one explicit basis B (K, modes) of the grid, stored
        as ``basis`` = Bᵀ (modes, K), and ``weights`` (levels, modes) (no (K, K) products to
        form).
        """
        k = len(self.tau) - 1
        if k > OPERATOR_MAX_PIECES:
            return None
        if self._operators is None:
            h = self.problem.h
            if k <= OPERATOR_MAX_PIECES and bool(np.all(np.abs(h - 1.0 / k) <= 1e-9 / k)):
                ops = []
                for i in range(len(self.levels)):
                    op = self.smoother(i).operator
                    assert op is not None  # a uniform grid of at most OPERATOR_MAX_PIECES
                    ops.append(op)
                stack = np.stack(ops)
                self._operators = (stack, np.zeros((1, 1)), np.ones((len(self.levels), 1)))
            else:
                basis, omega = _unit_basis(self.tau, self.closed)
                weights = np.array([1.0 / (1.0 + (omega * ell) ** 2) for ell in self.levels])
                self._operators = (np.zeros((0, 1, 1)), np.ascontiguousarray(basis.T), weights)
        return self._operators

    def energy(self, warp: Warp) -> float:
        """The functional of ``warp`` read at the nodes ``tau`` (exact where ``warp``'s
        nodes lie in ``tau``)."""
        x = _psi_of(np.ascontiguousarray(warp(self.tau), dtype=float), self.problem.h)
        return self.problem.psi_energy(x[:-1], x[-1])

    def run(self, phi: np.ndarray, *, max_iter: int, tol: float, cancel=None,
            report=None) -> NodeGridResult:
        """Descend from node values ``phi`` (K + 1,); ``report(energy)`` after each step."""
        x0 = _psi_of(phi, self.problem.h)
        operators = self.operators()
        if operators is None:
            x, energy, iterations = _descend(self.problem, x0, self.smoother,
                                             len(self.levels), self.free_seed, max_iter, tol,
                                             cancel, report or _ignore)
        else:
            x, energy, iterations = _descend_compiled(
                self.problem, x0, operators, self.free_seed, max_iter, tol, cancel,
                report or _ignore)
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


def _descend(prob: _Problem, x: np.ndarray, smoother_of: Callable[[int], _Smoother],
             n_levels: int, free_seed: bool, max_iter: int, tol: float, cancel, report):
    """Smoothed quasi-Newton descent from ``x = (ψ, seed)``: the last iterate, its energy
    and the accepted steps; ``smoother_of(level)`` gives each level's preconditioner.

    The plain loop (landmark terms, large grids); :func:`_iterate` is the same iteration
    compiled, tested against this one."""
    h = prob.h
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
    smoother = smoother_of(0)
    at_level = 0
    x = x.copy()
    g = np.empty(n)
    energy = energy_grad(x, g)
    report(energy)
    iterations = 0
    while iterations < max_iter:
        _check(cancel)
        accepted = False
        for use_memory in ((True, False) if memory.count > 0 else (False,)):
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
                alpha *= 0.5
            if accepted:
                break
            memory.clear()
        finest = level == n_levels - 1
        if not accepted:
            if finest:
                break                                     # no descent left
            level, at_level = level + 1, 0
            smoother = smoother_of(level)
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
            smoother = smoother_of(level)
    return x, energy, iterations


def _descend_compiled(prob: _Problem, x: np.ndarray, smoothers: tuple, free_seed: bool,
                      max_iter: int, tol: float, cancel, report):
    """:func:`_descend` with the iterations compiled (:func:`_iterate_steps`);
    ``smoothers`` from :meth:`NodeGridDescent.operators`."""
    operators, basis, weights = smoothers
    n = len(x)
    x = x.copy()
    g = np.empty(n)
    work = np.empty((6, n))                       # trial, g_new, d, q, 2 scratch
    pairs_s = np.empty((_MEMORY, n))
    pairs_y = np.empty((_MEMORY, n))
    rho = np.empty(_MEMORY)
    alphas = np.empty(_MEMORY)
    istate = np.zeros(4, dtype=np.int64)          # level, steps at level, pairs, scale valid
    fstate = np.zeros(2)                          # energy, scale
    cc, aa, bb, force = prob._scratch
    extra, *landmark = prob.compiled_landmarks()
    args = (prob.h, prob.tau, prob.t0, prob.q0, prob.u1, prob.q1, prob.closed, prob.f1_cum,
            prob.q0_norm2, extra, prob.phi, cc, aa, bb, force, *landmark)
    fstate[0] = _energy_grad_at(x, g, free_seed, *args)
    report(fstate[0])
    iterations = 0
    tols = np.array([tol, max(tol, _LEVEL_TOL), _ARMIJO])
    energies = np.empty(_CHUNK)
    while iterations < max_iter:
        _check(cancel)
        taken, done = _iterate_steps(min(_CHUNK, max_iter - iterations), energies, x, g, work,
                                     pairs_s, pairs_y, rho, alphas, istate, fstate, operators,
                                     basis, weights, free_seed, tols, *args)
        for i in range(taken):
            report(float(energies[i]))
            if i + 1 < taken:
                _check(cancel)           # a callback that cancels stops the reports at once
        iterations += taken
        if done:
            break
    return x, float(fstate[0]), iterations


_STEP, _LEVEL_UP, _DONE, _STEP_DONE = 0, 1, 2, 3
#: compiled steps per call (cancel is polled and the reports are made between calls)
_CHUNK = 16


@njit(cache=True, nogil=True)
def _iterate_steps(max_steps, energies, x, g, work, pairs_s, pairs_y, rho, alphas, istate,
                   fstate, operators, basis, weights, free_seed, tols, h, tau, t0, q0, u1, q1,
                   closed, f1_cum, q0_norm2, extra, phi, cc, aa, bb, force, lm_s, lm_flags,
                   lm_lam, p0, p1, lm_r):
    """Up to ``max_steps`` steps of :func:`_iterate` (level changes do not count); each
    step's energy into ``energies``. Returns (steps taken, converged)."""
    taken = 0
    while taken < max_steps:
        status = _iterate(x, g, work, pairs_s, pairs_y, rho, alphas, istate, fstate, operators,
                          basis, weights, free_seed, tols, h, tau, t0, q0, u1, q1, closed,
                          f1_cum, q0_norm2, extra, phi, cc, aa, bb, force, lm_s, lm_flags,
                          lm_lam, p0, p1, lm_r)
        if status == _LEVEL_UP:
            continue
        if status == _DONE:
            return taken, True
        energies[taken] = fstate[0]
        taken += 1
        if status == _STEP_DONE:
            return taken, True
    return taken, False


@njit(cache=True, nogil=True)
def _energy_grad_at(x, out, free_seed, h, tau, t0, q0, u1, q1, closed, f1_cum, q0_norm2,
                    extra, phi, cc, aa, bb, force, lm_s, lm_flags, lm_lam, p0, p1, lm_r):
    """Energy at ``x = (ψ, seed)`` and its gradient into ``out`` (seed entry 0 when fixed).

    With a landmark term (``lm_flags[0]``) its node forces go into ``extra`` first; without,
    ``extra`` stays zero."""
    k = len(h)
    landmark = 0.0
    if lm_flags[0]:
        _psi_to_phi(h, x[:k], x[k], phi)
        landmark = _landmark_terms(tau, h, phi, lm_s[0], lm_s[1], lm_lam, lm_flags[1] == 1,
                                   lm_flags[2] == 1, lm_flags[3] == 1, closed, t0, p0, u1, p1,
                                   np.bool_(True), extra, lm_r[0], lm_r[1])
    energy = _psi_elastic_grad(h, x[:k], x[k], tau, t0, q0, u1, q1, closed, f1_cum, q0_norm2,
                               extra, phi, out, cc, aa, bb, force)
    if not free_seed:
        out[k] = 0.0
    return energy + landmark


@njit(cache=True, nogil=True)
def _energy_at(x, h, tau, t0, q0, u1, q1, closed, f1_cum, q0_norm2, extra, phi, cc, aa, bb,
               lm_s, lm_flags, lm_lam, p0, p1, lm_r):
    """Energy at ``x = (ψ, seed)`` (``extra`` is scratch for the landmark forces)."""
    k = len(h)
    energy = _psi_elastic(h, x[:k], x[k], tau, t0, q0, u1, q1, closed, f1_cum, q0_norm2, phi,
                          cc, aa, bb)
    if lm_flags[0]:
        energy += _landmark_terms(tau, h, phi, lm_s[0], lm_s[1], lm_lam, lm_flags[1] == 1,
                                  lm_flags[2] == 1, lm_flags[3] == 1, closed, t0, p0, u1, p1,
                                  np.bool_(False), extra, lm_r[0], lm_r[1])
    return energy


@njit(cache=True, nogil=True)
def _smooth_into(operators, basis, weights, level, free_seed, g, out, coef):
    """``out = P g`` for ``level``'s smoother: ``operators[level]`` (K, K, symmetric), or
    where that stack is empty ``B (w ⊙ Bᵀ g)`` with ``basis`` = Bᵀ (m, K) and ``weights[level]``
    (m,); ``coef`` (≥ m,) scratch. The seed weight is 1. Every loop runs along contiguous
    rows with no reduction in its inner loop (so it vectorises)."""
    k = len(g) - 1
    for i in range(k):
        out[i] = 0.0
    if operators.shape[0] > 0:
        op = operators[level]
        for j in range(k):                   # P g = Σ_j g_j P[j, :] (P symmetric)
            gj = g[j]
            row = op[j]
            for i in range(k):
                out[i] += gj * row[i]
    else:
        m = basis.shape[0]
        w = weights[level]
        for c in range(m):
            acc = 0.0
            row = basis[c]
            for i in range(k):
                acc += row[i] * g[i]
            coef[c] = w[c] * acc
        for c in range(m):
            cc = coef[c]
            row = basis[c]
            for i in range(k):
                out[i] += cc * row[i]
    out[k] = g[k] if free_seed else 0.0


@njit(cache=True, nogil=True)
def _dot(a, b):
    acc = 0.0
    for i in range(len(a)):
        acc += a[i] * b[i]
    return acc


@njit(cache=True, nogil=True)
def _iterate(x, g, work, pairs_s, pairs_y, rho, alphas, istate, fstate, operators, basis,
             weights, free_seed, tols, h, tau, t0, q0, u1, q1, closed, f1_cum, q0_norm2, extra,
             phi, cc, aa, bb, force, lm_s, lm_flags, lm_lam, p0, p1, lm_r):
    """One iteration of :func:`_descend` in place: the L-BFGS (then plain smoothed) direction,
    the backtracking line search, the new gradient and pair, the coarse-to-fine level.

    ``x``, ``g`` (K + 1,) the iterate and its gradient; ``work`` (6, K + 1) scratch;
    ``operators``, ``basis``, ``weights`` the smoothers (:func:`_smooth_into`);
    ``pairs_s``, ``pairs_y`` (M, K + 1), ``rho``, ``alphas`` (M,) the pairs, oldest first;
    ``istate`` = (level, steps at the level, pairs held, scale valid); ``fstate`` = (energy,
    scale); ``tols`` = (finest tol, coarse tol, Armijo constant). Returns ``_STEP`` (a step
    was taken), ``_LEVEL_UP`` (no step: the next level), ``_DONE`` (no descent left) or
    ``_STEP_DONE`` (a step, then converged).
    """
    k = len(h)
    n = k + 1
    trial, g_new, d, q, tmp, coef = work[0], work[1], work[2], work[3], work[4], work[5]
    level = istate[0]
    n_levels = weights.shape[0]
    energy = fstate[0]
    armijo = tols[2]
    accepted = False
    n_tries = 2 if istate[2] > 0 else 1
    for attempt in range(n_tries):
        use_memory = attempt == 0 and istate[2] > 0
        if use_memory:
            count = istate[2]
            for m in range(n):
                q[m] = g[m]
            _lbfgs_newest_first(q, pairs_s, pairs_y, rho, count, alphas)
            if istate[3] == 0:
                y = pairs_y[count - 1]
                _smooth_into(operators, basis, weights, level, free_seed, y, tmp, coef)
                fstate[1] = (1.0 / rho[count - 1]) / max(_dot(y, tmp), 1e-300)
                istate[3] = 1
            _smooth_into(operators, basis, weights, level, free_seed, q, d, coef)
            scale = fstate[1]
            for m in range(n):
                d[m] *= scale
            _lbfgs_oldest_first(d, pairs_s, pairs_y, rho, count, alphas)
            for m in range(n):
                d[m] = -d[m]
        else:
            _smooth_into(operators, basis, weights, level, free_seed, g, d, coef)
            for m in range(n):
                d[m] = -d[m]
        _to_tangent(x, d, h)
        slope = _dot(g, d)
        if not slope < 0.0:
            continue
        if use_memory:
            alpha = 1.0
        else:
            big = 0.0
            for m in range(n):
                big = max(big, abs(d[m]))
            alpha = 0.1 / max(big, 1e-300)
        for _ in range(40):
            _retract(x, d, alpha, h, trial)
            e_trial = _energy_at(trial, h, tau, t0, q0, u1, q1, closed, f1_cum, q0_norm2,
                                 extra, phi, cc, aa, bb, lm_s, lm_flags, lm_lam, p0, p1, lm_r)
            if e_trial <= energy + armijo * alpha * slope and e_trial < energy:
                accepted = True
                break
            alpha *= 0.5
        if accepted:
            break
        istate[2] = 0                                  # forget the pairs
    finest = level == n_levels - 1
    if not accepted:
        if finest:
            return _DONE
        istate[0] = level + 1
        istate[1] = 0
        istate[3] = 0
        return _LEVEL_UP
    new_energy = _energy_grad_at(trial, g_new, free_seed, h, tau, t0, q0, u1, q1, closed,
                                 f1_cum, q0_norm2, extra, phi, cc, aa, bb, force, lm_s,
                                 lm_flags, lm_lam, p0, p1, lm_r)
    # the pair (s, y) = (trial − x, g_new − g), kept where its curvature is positive
    for m in range(n):
        q[m] = trial[m] - x[m]
        tmp[m] = g_new[m] - g[m]
    sy = _dot(q, tmp)
    if sy > 1e-12 * np.sqrt(_dot(q, q) * _dot(tmp, tmp)):
        count = istate[2]
        if count == pairs_s.shape[0]:
            for i in range(count - 1):
                for m in range(n):
                    pairs_s[i, m] = pairs_s[i + 1, m]
                    pairs_y[i, m] = pairs_y[i + 1, m]
                rho[i] = rho[i + 1]
            count -= 1
        for m in range(n):
            pairs_s[count, m] = q[m]
            pairs_y[count, m] = tmp[m]
        rho[count] = 1.0 / sy
        istate[2] = count + 1
        istate[3] = 0
    decrease = energy - new_energy
    for m in range(n):
        x[m] = trial[m]
        g[m] = g_new[m]
    fstate[0] = new_energy
    istate[1] += 1
    stall = (tols[0] if finest else tols[1]) * max(abs(new_energy), 1e-12)
    if decrease <= stall and istate[1] >= 2:
        if finest:
            return _STEP_DONE
        istate[0] = level + 1
        istate[1] = 0
        istate[3] = 0
    return _STEP


class _Memory:
    """The newest ``_MEMORY`` quasi-Newton pairs ``(s, y)``, oldest first, as arrays."""

    def __init__(self, n: int):
        self.s = np.empty((_MEMORY, n))
        self.y = np.empty((_MEMORY, n))
        self.rho = np.empty(_MEMORY)
        self.alphas = np.empty(_MEMORY)
        self.count = 0
        self._added = 0                  # pairs ever added: names the newest one
        # (pair, smoother, scale) of the last scale
        self._scaled: tuple[int, _Smoother | None, float] = (-1, None, 0.0)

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
