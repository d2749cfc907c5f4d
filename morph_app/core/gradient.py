"""Gradient descent for the matching functional (paper §3.1, Lemmas 13 and 15, Remark 16).

The solver works on the functional exactly as ``core/energy.py`` evaluates it. For a
piecewise-linear φ with nodes ``τ_0 < … < τ_K`` and piecewise-constant SRVs,

``E(φ) = ∫|q0|² + (F1(φ_K) − F1(φ_0)) − 2 Σ_j √s_j C_j(φ_j, φ_{j+1}) + λ FM(φ)``

where ``s_j`` is the slope of piece ``j``, ``F1(u) = ∫_0^u |q1|²`` and
``C_j = ∫_{τ_j}^{τ_{j+1}} <q0(t), O q1(φ(t))> dt``. ``F1(φ_K) − F1(φ_0) = 1`` for every
admissible warp (``φ(1) = φ(0) + 1``), and ``C_j`` depends on the two end values of its piece
only: moving ``φ_j`` shifts the times at which ``φ`` crosses target nodes, so ``∂C_j/∂φ_j`` is
a finite sum over those crossings (the discrete ``q1' ⋆ φ`` term). Differentiating this
finite sum gives the exact gradient of the reported number:

* :func:`warp_gradient` -- φ representation (Lemma 13, with the ``δφ'`` term kept, as in the
  first display of the lemma's proof; eq. (24) as printed has slips),
* :func:`psi_gradient` -- ψ = √φ' representation (Lemma 15, eq. 26): ψ is piecewise constant
  and ``φ_k = φ_0 + Σ_{j<k} h_j ψ_j² / Z`` with ``Z = Σ h_j ψ_j²``, so ``φ(1) = φ(0) + 1``
  holds for every ψ and φ is nondecreasing by construction.

:func:`gradient_descent` minimises in the ψ representation on the unit sphere of
``L²``, with the gradient smoothed in a Fourier basis under a Sobolev weight, limited-memory
quasi-Newton corrections on top of that preconditioner, and an Armijo backtracking line
search. Every accepted step lowers the energy.

References
----------
M. Bauer, M. Eslitzbichler, M. Grasmair, *Landmark-Guided Elastic Shape Analysis of Human
Character Motions*, §3.1.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from scipy.fft import dct

from .energy import EnergyParts, evaluate_energy
from .errors import Cancelled, InputError
from .landmarks import LandmarkKind, LandmarkTerm, circle_residual
from .sampling import SampledCurve
from .warp import Warp

__all__ = ["GradientResult", "WarpGradient", "PsiGradient", "gradient_descent",
           "warp_gradient", "psi_gradient", "warp_from_psi"]

_TIE = 1e-13        # crossings closer than this to a piece end count half to each side
_ARMIJO = 1e-4      # sufficient-decrease constant of the line search
_MEMORY = 8         # quasi-Newton pairs kept
_SOBOLEV = 0.1      # coarsest length ℓ of the H¹ weight 1 / (1 + (ω ℓ)²) on Fourier modes
_LEVEL_TOL = 1e-4   # relative decrease below which a coarse level hands over to a finer one


# -- kernels ---------------------------------------------------------------------------------
@njit(cache=True, nogil=True)
def _unode(u1, m, closed):
    """Target node ``m`` on the (periodically extended, when closed) target grid."""
    if not closed:
        return u1[m]
    n = len(u1) - 1
    k = m // n
    return u1[m - k * n] + k


@njit(cache=True, nogil=True)
def _useg(b, n, closed):
    return b % n if closed else b


@njit(cache=True, nogil=True)
def _dot_diff(q0, a, q1, b_hi, b_lo):
    acc = 0.0
    for c in range(q0.shape[1]):
        acc += q0[a, c] * (q1[b_hi, c] - q1[b_lo, c])
    return acc


@njit(cache=True, nogil=True)
def _piece_terms(tau, phi, t0, q0, u1, q1, closed, cc, aa, bb):
    """Per piece ``j`` of φ: ``C_j``, ``∂C_j/∂φ_j`` and ``∂C_j/∂φ_{j+1}`` (filled in place).

    ``C_j = ∫_{τ_j}^{τ_{j+1}} <q0(t), q1(φ(t))> dt`` for the linear piece; the derivatives are
    sums over the target nodes ``u_m`` crossed inside the piece at times ``t*``:
    ``<q0(t*), q1[m] − q1[m−1]> · w(t*) / s_j`` with ``w`` the hat weight of the moving end.
    A crossing exactly at a piece end counts half to each neighbouring piece (the mean of the
    one-sided derivatives at that kink).
    """
    k_pieces = len(tau) - 1
    m_src = len(t0) - 1
    n_tgt = len(u1) - 1
    d = q0.shape[1]
    a = 0
    if closed:
        b = n_tgt * int(np.floor(phi[0]))
    else:
        b = 0
    for j in range(k_pieces):
        tl = tau[j]
        th = tau[j + 1]
        h = th - tl
        pl = phi[j]
        ph = phi[j + 1]
        s = (ph - pl) / h
        while a < m_src - 1 and t0[a + 1] <= tl:
            a += 1
        while (closed or b < n_tgt - 1) and _unode(u1, b + 1, closed) <= pl + _TIE:
            b += 1
        c_acc = 0.0
        a_acc = 0.0
        b_acc = 0.0
        if s > 0.0 and abs(_unode(u1, b, closed) - pl) <= _TIE and (closed or b >= 1):
            delta = _dot_diff(q0, a, q1, _useg(b, n_tgt, closed), _useg(b - 1, n_tgt, closed))
            a_acc += 0.5 * delta / s
        x = tl
        while True:
            ts = t0[a + 1] if a < m_src - 1 else np.inf
            tt = np.inf
            if s > 0.0 and (closed or b < n_tgt - 1):
                un = _unode(u1, b + 1, closed)
                if un < ph - _TIE:
                    tt = tl + (un - pl) / s
            nxt = min(ts, tt, th)
            bi = _useg(b, n_tgt, closed)
            g = 0.0
            for c in range(d):
                g += q0[a, c] * q1[bi, c]
            c_acc += (nxt - x) * g
            x = nxt
            if nxt >= th:
                break
            if tt <= ts:
                delta = _dot_diff(q0, a, q1, _useg(b + 1, n_tgt, closed), bi)
                w1 = (tt - tl) / h
                a_acc += (1.0 - w1) * delta / s
                b_acc += w1 * delta / s
                b += 1
                if ts <= tt:
                    a += 1
            else:
                a += 1
        if s > 0.0 and (closed or b < n_tgt - 1):
            if abs(_unode(u1, b + 1, closed) - ph) <= _TIE:
                delta = _dot_diff(q0, a, q1, _useg(b + 1, n_tgt, closed),
                                  _useg(b, n_tgt, closed))
                b_acc += 0.5 * delta / s
        cc[j] = c_acc
        aa[j] = a_acc
        bb[j] = b_acc


@njit(cache=True, nogil=True)
def _psi_to_phi(h, psi, seed, out):
    """``φ_k = seed + Σ_{j<k} h_j ψ_j² / Z`` with ``Z = Σ h_j ψ_j²``; returns Z."""
    z = 0.0
    for j in range(len(h)):
        z += h[j] * psi[j] * psi[j]
    out[0] = seed
    acc = 0.0
    for j in range(len(h)):
        acc += h[j] * psi[j] * psi[j]
        out[j + 1] = seed + acc / z
    out[len(h)] = seed + 1.0
    return z


# -- the discretised problem -----------------------------------------------------------------
@dataclass
class _Problem:
    """Plain arrays of one matching problem on a fixed node grid ``tau``."""

    tau: np.ndarray          # (K + 1,) warp nodes
    t0: np.ndarray           # (M + 1,) source grid
    q0: np.ndarray           # (M, d)
    u1: np.ndarray           # (N + 1,) target grid
    q1: np.ndarray           # (N, d) rotated target SRV
    closed: bool
    p0: np.ndarray           # (M + 1, d) unit-length source nodes (point landmarks)
    p1: np.ndarray           # (N + 1, d) unit-length target nodes
    term: LandmarkTerm | None
    h: np.ndarray = field(init=False)
    q0_norm2: float = field(init=False)
    f1_cum: np.ndarray = field(init=False)

    def __post_init__(self):
        self.h = np.diff(self.tau)
        self.q0_norm2 = float(np.sum(np.sum(self.q0 ** 2, axis=1) * np.diff(self.t0)))
        self.f1_cum = np.concatenate(
            [[0.0], np.cumsum(np.sum(self.q1 ** 2, axis=1) * np.diff(self.u1))])

    # F1(u) = ∫_0^u |q1|², periodically extended (by its total) on closed curves
    def f1(self, u: float) -> float:
        if self.closed:
            k = np.floor(u)
            return float(np.interp(u - k, self.u1, self.f1_cum) + k * self.f1_cum[-1])
        return float(np.interp(u, self.u1, self.f1_cum))

    def pieces(self, phi: np.ndarray):
        k = len(self.h)
        cc, aa, bb = np.empty(k), np.empty(k), np.empty(k)
        _piece_terms(self.tau, phi, self.t0, self.q0, self.u1, self.q1, self.closed, cc, aa, bb)
        return cc, aa, bb

    def elastic(self, phi: np.ndarray, cc: np.ndarray) -> float:
        root_s = np.sqrt(np.maximum(np.diff(phi) / self.h, 0.0))
        return (self.q0_norm2 + self.f1(phi[-1]) - self.f1(phi[0])
                - 2.0 * float(root_s @ cc))

    def landmarks(self, phi: np.ndarray, want_grad: bool = True):
        """``λ FM(φ)`` and its partial derivatives in the node values (Remark 16)."""
        grad = np.zeros_like(phi)
        term = self.term
        if term is None or not term.active:
            return 0.0, grad
        tau, lam = self.tau, term.lam
        point = term.kind is LandmarkKind.POINT
        # forward: φ(s0) by linear interpolation between nodes j and j + 1
        j = np.clip(np.searchsorted(tau, term.s0, side="right") - 1, 0, len(tau) - 2)
        w1 = (term.s0 - tau[j]) / self.h[j]
        u = (1.0 - w1) * phi[j] + w1 * phi[j + 1]
        if point:
            r = _position(self.u1, self.p1, u, self.closed) \
                - _position(self.u1, self.p1, term.s1, self.closed)
            value = float(np.sum(r * r))
            du = 2.0 * np.sum(r * _velocity(self.u1, self.p1, u, self.closed), axis=1)
        else:
            r = circle_residual(u, term.s1) if term.circular else u - term.s1
            value = float(np.sum(r * r))
            du = 2.0 * r
        if want_grad:
            np.add.at(grad, j, du * (1.0 - w1))
            np.add.at(grad, j + 1, du * w1)
        if term.symmetric:
            # backward: φ⁻¹(s1) on the piece where φ passes s1 (lifted onto φ's turn)
            target = term.s1
            if self.closed:
                target = phi[0] + np.mod(term.s1 - phi[0], 1.0)
            jb = np.clip(np.searchsorted(phi, target, side="right") - 1, 0, len(phi) - 2)
            dphi = phi[jb + 1] - phi[jb]
            ok = dphi > 0
            safe = np.where(ok, dphi, 1.0)
            back = tau[jb] + np.where(ok, self.h[jb] * (target - phi[jb]) / safe, 0.0)
            if point:
                r = _position(self.t0, self.p0, back, self.closed) \
                    - _position(self.t0, self.p0, term.s0, self.closed)
                value += float(np.sum(r * r))
                db = 2.0 * np.sum(r * _velocity(self.t0, self.p0, back, self.closed), axis=1)
            else:
                r = circle_residual(back, term.s0) if term.circular else back - term.s0
                value += float(np.sum(r * r))
                db = 2.0 * r
            if want_grad:
                scale = np.where(ok, -self.h[jb] / safe ** 2, 0.0)
                np.add.at(grad, jb, db * scale * (phi[jb + 1] - target))
                np.add.at(grad, jb + 1, db * scale * (target - phi[jb]))
        return lam * value, lam * grad


def _position(nodes, pts, s, closed):
    s = np.asarray(s, dtype=float)
    s = np.mod(s, 1.0) if closed else np.clip(s, 0.0, 1.0)
    return np.stack([np.interp(s, nodes, pts[:, c]) for c in range(pts.shape[1])], axis=-1)


def _velocity(nodes, pts, s, closed):
    """Velocity of the polyline on the segment holding ``s`` (right-continuous)."""
    s = np.asarray(s, dtype=float)
    s = np.mod(s, 1.0) if closed else s
    seg = np.clip(np.searchsorted(nodes, s, side="right") - 1, 0, len(nodes) - 2)
    vel = (pts[seg + 1] - pts[seg]) / (nodes[seg + 1] - nodes[seg])[:, None]
    if not closed:
        vel[(s < 0.0) | (s > 1.0)] = 0.0
    return vel


def _make_problem(source: SampledCurve, target: SampledCurve, tau: np.ndarray, rotation,
                  landmarks: LandmarkTerm | None, closed: bool) -> _Problem:
    q1 = np.asarray(target.q, dtype=float)
    if rotation is not None:
        q1 = q1 @ np.asarray(rotation, dtype=float).T
    return _Problem(tau=np.ascontiguousarray(tau, dtype=float),
                    t0=np.ascontiguousarray(source.params, dtype=float),
                    q0=np.ascontiguousarray(source.q, dtype=float),
                    u1=np.ascontiguousarray(target.params, dtype=float),
                    q1=np.ascontiguousarray(q1), closed=bool(closed),
                    p0=np.asarray(source.points, dtype=float),
                    p1=np.asarray(target.points, dtype=float),
                    term=landmarks if landmarks is not None and landmarks.active else None)


def _node_forces(prob: _Problem, phi: np.ndarray, psi_hat: np.ndarray, aa, bb) -> np.ndarray:
    """``H_k = ∂E/∂φ_k`` with the slopes held fixed: crossings (q1' ⋆ φ) plus landmarks."""
    force = np.zeros_like(phi)
    force[:-1] -= 2.0 * psi_hat * aa
    force[1:] -= 2.0 * psi_hat * bb
    force += prob.landmarks(phi)[1]
    return force


# -- public gradients ------------------------------------------------------------------------
@dataclass(frozen=True)
class WarpGradient:
    """The exact gradient of the discrete functional in φ's node values (Lemma 13).

    Attributes
    ----------
    t, values : (K + 1,) arrays
        The warp's nodes.
    energy : EnergyParts
    grad : (K + 1,) array
        ``∂E/∂φ_k``. The end nodes are not free: for an open warp ``grad[0] = grad[-1] = 0``;
        for a circle map ``grad[0]`` is the derivative for moving both ends together (the
        seed, ``φ(1) = φ(0) + 1``) and ``grad[-1] = 0``. Pieces of slope 0 make the
        ``δφ'`` term singular (``nan``); the ψ representation has no such singularity.
    """

    t: np.ndarray
    values: np.ndarray
    energy: EnergyParts
    grad: np.ndarray


@dataclass(frozen=True)
class PsiGradient:
    """The exact gradient of the discrete functional in ψ = √φ' (Lemma 15, eq. 26).

    Attributes
    ----------
    t : (K + 1,) array
        Warp nodes; ψ is constant on each of the K pieces.
    psi : (K,) array
        ``√φ'`` per piece (``Σ h ψ² = 1``).
    seed : float
        φ(0).
    energy : EnergyParts
    grad_psi : (K,) array
        ``∂E/∂ψ_j`` for the map ``ψ ↦ φ`` of :func:`warp_from_psi` (which normalises, so
        ``Σ_j ψ_j grad_psi_j = 0``).
    grad_seed : float
        ``∂E/∂φ(0)`` with ψ fixed (used for closed curves, where the seed is free).
    """

    t: np.ndarray
    psi: np.ndarray
    seed: float
    energy: EnergyParts
    grad_psi: np.ndarray
    grad_seed: float


def warp_from_psi(t, psi, seed: float = 0.0, closed: bool = False) -> Warp:
    """The warp ``φ(τ) = seed + ∫_0^τ ψ² / ∫_0^1 ψ²`` for piecewise-constant ψ.

    Parameters
    ----------
    t : (K + 1,) array
        Nodes from 0 to 1.
    psi : (K,) array
        Values of ψ on the pieces (any scale, any sign: only ψ² matters).
    seed : float
        φ(0) (0 for open warps).
    closed : bool
    """
    t = np.asarray(t, dtype=float)
    psi = np.asarray(psi, dtype=float)
    if psi.shape != (len(t) - 1,):
        raise InputError(f"psi needs one value per piece ({len(t) - 1}), got {psi.shape}")
    if not np.any(psi != 0):
        raise InputError("psi is zero everywhere: no warp has that derivative")
    phi = np.empty(len(t))
    _psi_to_phi(np.diff(t), np.ascontiguousarray(psi), float(seed), phi)
    return Warp(t, phi, closed=closed)


def warp_gradient(source: SampledCurve, target: SampledCurve, warp: Warp, *, rotation=None,
                  landmarks: LandmarkTerm | None = None) -> WarpGradient:
    """Exact ``∂E/∂φ_k`` of :func:`~morph_app.core.energy.evaluate_energy` (Lemma 13).

    The discrete counterpart of the proof's first display: the ``δφ'`` term
    ``−<q0 − q1⋆φ, q1⋆φ> δφ'/φ'`` becomes ``−2 C_j ∂√s_j/∂φ_k``, the ``q1'⋆φ`` term becomes
    the sum over target-node crossings, and the landmark term is ``2λ r δφ(s0)``.
    """
    prob = _make_problem(source, target, warp.t, rotation, landmarks, warp.closed)
    phi = np.ascontiguousarray(warp.values, dtype=float)
    cc, aa, bb = prob.pieces(phi)
    slope = np.diff(phi) / prob.h
    with np.errstate(divide="ignore", invalid="ignore"):
        root_s = np.sqrt(np.maximum(slope, 0.0))
        force = _node_forces(prob, phi, root_s, aa, bb)
        dslope = cc / (root_s * prob.h)   # −2 C_j ∂√s_j/∂φ_{j+1} = −C_j / (√s_j h_j)
        dslope = np.where(slope > 0, dslope, np.nan)
    grad = force.copy()
    grad[1:] -= dslope
    grad[:-1] += dslope
    if warp.closed:
        grad[0] += grad[-1]
    else:
        grad[0] = 0.0
    grad[-1] = 0.0
    energy = EnergyParts(elastic=prob.elastic(phi, cc), landmark=prob.landmarks(phi, False)[0])
    return WarpGradient(t=warp.t.copy(), values=phi.copy(), energy=energy, grad=grad)


def _psi_grad(prob: _Problem, psi: np.ndarray, seed: float, phi: np.ndarray):
    """Energy and ``(∂E/∂ψ, ∂E/∂seed)`` at ψ; ``phi`` is filled from ψ."""
    h = prob.h
    z = _psi_to_phi(h, psi, seed, phi)
    cc, aa, bb = prob.pieces(phi)
    root_z = np.sqrt(z)
    psi_hat = np.abs(psi) / root_z                 # √φ' on each piece
    force = _node_forces(prob, phi, psi_hat, aa, bb)
    sign = np.where(psi < 0.0, -1.0, 1.0)          # ψ = 0 counts as 0⁺: a flat piece may regrow
    cross = float(psi_hat @ cc)
    # direct dependence through √φ' = |ψ| / √Z  (eq. 26, first term)
    direct = -2.0 * (sign * cc / root_z - psi * h * cross / z)
    # through the nodes φ_k = seed + P_k / Z  (eq. 26, the ∫_0^θ ψ δψ terms)
    tail = np.cumsum(force[::-1])[::-1]             # tail[k] = Σ_{m≥k} H_m
    rel = phi - seed
    grad_psi = direct + (2.0 * psi * h / z) * (tail[1:] - float(force @ rel))
    grad_seed = float(tail[0])
    lm = prob.landmarks(phi, want_grad=False)[0]
    energy = EnergyParts(elastic=prob.q0_norm2 + prob.f1(phi[-1]) - prob.f1(phi[0])
                         - 2.0 * cross, landmark=lm)
    return energy, grad_psi, grad_seed


def psi_gradient(source: SampledCurve, target: SampledCurve, warp: Warp, *, rotation=None,
                 landmarks: LandmarkTerm | None = None) -> PsiGradient:
    """Exact ``∂E/∂ψ`` of the discrete functional at ``warp`` (Lemma 15, eq. 26).

    ``ψ_j = √(slope_j)`` on the warp's own pieces; see :func:`warp_from_psi` for the map
    ``ψ ↦ φ`` the derivative refers to.
    """
    prob = _make_problem(source, target, warp.t, rotation, landmarks, warp.closed)
    psi = np.sqrt(np.maximum(warp.derivative(), 0.0))
    psi = psi / np.sqrt(float(prob.h @ psi ** 2))
    phi = np.empty(len(warp.t))
    energy, g, gs = _psi_grad(prob, psi, float(warp.values[0]), phi)
    return PsiGradient(t=warp.t.copy(), psi=psi, seed=float(warp.values[0]), energy=energy,
                       grad_psi=g, grad_seed=gs)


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
            y = dct(g, type=2)
            x = self.weight * y
            x[0] *= 0.5
            x[1:] *= 0.5
            return dct(x, type=3)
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
    """Minimise the functional of DESIGN §2 over warps, starting from ``init``.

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
            d = -_two_loop(g, pairs, smoother) if use_memory else -smoother.apply(g)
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


def _two_loop(g: np.ndarray, pairs, smoother: _Smoother) -> np.ndarray:
    """L-BFGS product ``H g`` with the Sobolev smoother as the initial inverse Hessian."""
    q = g.copy()
    alphas = []
    for s, y, rho in reversed(pairs):
        a = rho * float(s @ q)
        alphas.append(a)
        q -= a * y
    s, y, _ = pairs[-1]
    py = smoother.apply(y)
    gamma = float(s @ y) / max(float(y @ py), 1e-300)
    r = gamma * smoother.apply(q)
    for (s, y, rho), a in zip(pairs, reversed(alphas), strict=True):
        b = rho * float(y @ r)
        r += (a - b) * s
    return r
