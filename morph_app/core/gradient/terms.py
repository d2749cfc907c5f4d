"""The exact discrete gradient of the matching functional (paper Lemmas 13 and 15).

For a piecewise-linear φ with nodes ``τ_0 < … < τ_K`` and piecewise-constant SRVs,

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

The descent that uses them is ``gradient/descent.py``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..energy import EnergyParts
from ..errors import InputError
from ..kernel_cache import njit
from ..landmarks import LandmarkKind, LandmarkTerm, circle_residual
from ..sampling import SampledCurve
from ..warp import Warp

__all__ = ["WarpGradient", "PsiGradient", "warp_gradient", "psi_gradient", "warp_from_psi"]

_TIE = 1e-13        # crossings closer than this to a piece end count half to each side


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


@njit(cache=True, nogil=True)
def _f1_at(u1, f1_cum, u, closed):
    """``F1(u) = ∫_0^u |q1|²``: ``f1_cum`` interpolated on ``u1`` (as ``np.interp``),
    extended by its total per turn on closed curves."""
    turns = 0.0
    if closed:
        turns = np.floor(u)
        u = u - turns
    n = len(u1)
    if u <= u1[0]:
        value = f1_cum[0]
    elif u >= u1[n - 1]:
        value = f1_cum[n - 1]
    else:
        lo = 0
        hi = n - 1
        while hi - lo > 1:              # u1[lo] <= u < u1[hi]
            mid = (lo + hi) // 2
            if u1[mid] <= u:
                lo = mid
            else:
                hi = mid
        w = (u - u1[lo]) / (u1[hi] - u1[lo])
        value = f1_cum[lo] + w * (f1_cum[hi] - f1_cum[lo])
    return value + turns * f1_cum[n - 1]


@njit(cache=True, nogil=True)
def _psi_elastic(h, psi, seed, tau, t0, q0, u1, q1, closed, f1_cum, q0_norm2, phi, cc, aa,
                 bb):
    """Elastic energy at ``(ψ, seed)``; fills ``phi`` (K + 1,) and the piece terms.

    ``E = ∫|q0|² + F1(φ_K) − F1(φ_0) − 2 Σ_j √s_j C_j`` with ``√s_j = |ψ_j| / √Z``.
    """
    z = _psi_to_phi(h, psi, seed, phi)
    _piece_terms(tau, phi, t0, q0, u1, q1, closed, cc, aa, bb)
    root_z = np.sqrt(z)
    cross = 0.0
    for j in range(len(h)):
        cross += abs(psi[j]) / root_z * cc[j]
    k = len(h)
    return (q0_norm2 + _f1_at(u1, f1_cum, phi[k], closed) - _f1_at(u1, f1_cum, phi[0], closed)
            - 2.0 * cross)


@njit(cache=True, nogil=True)
def _psi_elastic_grad(h, psi, seed, tau, t0, q0, u1, q1, closed, f1_cum, q0_norm2, extra,
                      phi, grad, cc, aa, bb, force):
    """Elastic energy at ``(ψ, seed)`` and the gradient of the whole functional (eq. 26).

    ``extra`` (K + 1,) holds further node forces ``∂/∂φ_k`` (the landmark term's, at the φ
    of this ψ; zeros without one). ``grad`` (K + 1,) receives ``∂E/∂ψ_j`` in ``grad[:K]``
    and ``∂E/∂seed`` (ψ fixed) in ``grad[K]``; ``phi`` the node values; ``force`` (K + 1,)
    is scratch. Returns the elastic energy.
    """
    k = len(h)
    z = _psi_to_phi(h, psi, seed, phi)
    _piece_terms(tau, phi, t0, q0, u1, q1, closed, cc, aa, bb)
    root_z = np.sqrt(z)
    cross = 0.0
    for j in range(k):
        cross += abs(psi[j]) / root_z * cc[j]
    for m in range(k + 1):
        force[m] = extra[m]
    for j in range(k):
        psi_hat = abs(psi[j]) / root_z       # √φ' on piece j
        force[j] -= 2.0 * psi_hat * aa[j]
        force[j + 1] -= 2.0 * psi_hat * bb[j]
    moment = 0.0                             # Σ_m H_m (φ_m − seed)
    for m in range(k + 1):
        moment += force[m] * (phi[m] - seed)
    tail = 0.0                               # Σ_{m > j} H_m
    for m in range(k, 0, -1):
        tail += force[m]
        j = m - 1
        sign = -1.0 if psi[j] < 0.0 else 1.0  # ψ = 0 counts as 0⁺: a flat piece may regrow
        direct = -2.0 * (sign * cc[j] / root_z - psi[j] * h[j] * cross / z)
        grad[j] = direct + (2.0 * psi[j] * h[j] / z) * (tail - moment)
    grad[k] = tail + force[0]
    return (q0_norm2 + _f1_at(u1, f1_cum, phi[k], closed) - _f1_at(u1, f1_cum, phi[0], closed)
            - 2.0 * cross)


@njit(cache=True, nogil=True)
def _interp_point(nodes, pts, s, closed, out_row):
    """Polyline ``pts`` (n, d) on ``nodes`` at ``s`` (wrapped on closed curves, clamped on
    open ones), as ``_position``."""
    if closed:
        s = np.mod(s, 1.0)
    else:
        s = min(max(s, 0.0), 1.0)
    for c in range(pts.shape[1]):
        out_row[c] = np.interp(s, nodes, pts[:, c])


@njit(cache=True, nogil=True)
def _velocity_dot(nodes, pts, s, closed, r):
    """``r · c'(s)`` for the polyline's right-continuous velocity, as ``_velocity``."""
    if closed:
        s = np.mod(s, 1.0)
    elif s < 0.0 or s > 1.0:
        return 0.0
    n = len(nodes)
    seg = np.searchsorted(nodes, s, side="right") - 1
    seg = min(max(seg, 0), n - 2)
    dt = nodes[seg + 1] - nodes[seg]
    acc = 0.0
    for c in range(pts.shape[1]):
        acc += r[c] * (pts[seg + 1, c] - pts[seg, c]) / dt
    return acc


@njit(cache=True, nogil=True)
def _residual(at, ref, point, circular, closed, nodes, pts, r, r_ref):
    """One landmark's squared residual at parameter ``at`` against ``ref`` and its
    derivative in ``at``: on the curve ``(nodes, pts)`` (point kind; ``r``, ``r_ref`` (d,)
    scratch) or in the parameter (on the circle where ``circular``)."""
    if point:
        _interp_point(nodes, pts, at, closed, r)
        _interp_point(nodes, pts, ref, closed, r_ref)
        sq = 0.0
        for c in range(len(r)):
            r[c] -= r_ref[c]
            sq += r[c] * r[c]
        return sq, 2.0 * _velocity_dot(nodes, pts, at, closed, r)
    res = at - ref
    if circular:
        res = np.mod(res + 0.5, 1.0) - 0.5
    return res * res, 2.0 * res


@njit(cache=True, nogil=True)
def _landmark_terms(tau, h, phi, s0, s1, lam, point, symmetric, circular, closed, t0, p0, u1,
                    p1, want_grad, grad, r, r_ref):
    """``λ FM(φ)`` and (``want_grad``) its node derivatives into ``grad`` (K + 1,), as
    :meth:`_Problem.landmarks`; ``r``, ``r_ref`` (d,) scratch."""
    for m in range(len(grad)):
        grad[m] = 0.0
    k = len(h)
    value = 0.0
    for i in range(len(s0)):
        # forward: φ(s0) by linear interpolation between nodes j and j + 1
        j = np.searchsorted(tau, s0[i], side="right") - 1
        j = min(max(j, 0), k - 1)
        w1 = (s0[i] - tau[j]) / h[j]
        u = (1.0 - w1) * phi[j] + w1 * phi[j + 1]
        sq, du = _residual(u, s1[i], point, circular, closed, u1, p1, r, r_ref)
        value += sq
        if want_grad:
            grad[j] += du * (1.0 - w1)
            grad[j + 1] += du * w1
        if symmetric:
            # backward: φ⁻¹(s1) on the piece where φ passes s1 (lifted onto φ's turn)
            target = s1[i]
            if closed:
                target = phi[0] + np.mod(s1[i] - phi[0], 1.0)
            jb = np.searchsorted(phi, target, side="right") - 1
            jb = min(max(jb, 0), k - 1)
            dphi = phi[jb + 1] - phi[jb]
            ok = dphi > 0.0
            safe = dphi if ok else 1.0
            back = tau[jb] + (h[jb] * (target - phi[jb]) / safe if ok else 0.0)
            sq, db = _residual(back, s0[i], point, circular, closed, t0, p0, r, r_ref)
            value += sq
            if want_grad:
                scale = -h[jb] / (safe * safe) if ok else 0.0
                grad[jb] += db * scale * (phi[jb + 1] - target)
                grad[jb + 1] += db * scale * (target - phi[jb])
    if want_grad:
        for m in range(len(grad)):
            grad[m] *= lam
    return lam * value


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
    phi: np.ndarray = field(init=False)       # (K + 1,) φ of the last ψ evaluated
    _scratch: tuple = field(init=False)        # cc, aa, bb (K,), force (K + 1,)
    _no_force: np.ndarray = field(init=False)  # (K + 1,) zeros: no landmark forces

    def __post_init__(self):
        self.h = np.diff(self.tau)
        self.q0_norm2 = float(np.sum(np.sum(self.q0 ** 2, axis=1) * np.diff(self.t0)))
        self.f1_cum = np.concatenate(
            [[0.0], np.cumsum(np.sum(self.q1 ** 2, axis=1) * np.diff(self.u1))])
        k = len(self.h)
        self.phi = np.empty(k + 1)
        self._scratch = (np.empty(k), np.empty(k), np.empty(k), np.empty(k + 1))
        self._no_force = np.zeros(k + 1)

    def compiled_landmarks(self) -> tuple:
        """The landmark term as plain arrays for the compiled descent: ``(forces (K + 1,),
        s (2, L), flags (active, point, symmetric, circular), λ, p0, p1, scratch (2, d))``."""
        term = self.term
        k = len(self.h)
        d = self.p1.shape[1]
        p0 = np.ascontiguousarray(self.p0, dtype=float)
        p1 = np.ascontiguousarray(self.p1, dtype=float)
        if term is None or not term.active:
            return (self._no_force, np.zeros((2, 0)), np.zeros(4, dtype=np.int64), 0.0, p0,
                    p1, np.empty((2, d)))
        pairs = np.ascontiguousarray(np.vstack([np.asarray(term.s0, dtype=float),
                                                np.asarray(term.s1, dtype=float)]))
        flags = np.array([1, term.kind is LandmarkKind.POINT, bool(term.symmetric),
                          bool(term.circular)], dtype=np.int64)
        return np.zeros(k + 1), pairs, flags, float(term.lam), p0, p1, np.empty((2, d))

    def psi_energy(self, psi: np.ndarray, seed: float) -> float:
        """The functional at ``(ψ (K,), seed)``; ``self.phi`` becomes its φ."""
        cc, aa, bb, _ = self._scratch
        energy = _psi_elastic(self.h, psi, seed, self.tau, self.t0, self.q0, self.u1, self.q1,
                              self.closed, self.f1_cum, self.q0_norm2, self.phi, cc, aa, bb)
        if self.term is not None:
            energy += self.landmarks(self.phi, want_grad=False)[0]
        return energy

    def psi_energy_grad(self, psi: np.ndarray, seed: float, grad: np.ndarray) -> EnergyParts:
        """The functional at ``(ψ (K,), seed)`` and its gradient into ``grad`` (K + 1,):
        ``∂E/∂ψ`` then ``∂E/∂seed``; ``self.phi`` becomes its φ."""
        cc, aa, bb, force = self._scratch
        landmark, extra = 0.0, self._no_force
        if self.term is not None:
            _psi_to_phi(self.h, psi, seed, self.phi)
            landmark, extra = self.landmarks(self.phi)
        elastic = _psi_elastic_grad(self.h, psi, seed, self.tau, self.t0, self.q0, self.u1,
                                    self.q1, self.closed, self.f1_cum, self.q0_norm2, extra,
                                    self.phi, grad, cc, aa, bb, force)
        return EnergyParts(elastic=elastic, landmark=landmark)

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
    grad = np.empty(len(psi) + 1)
    energy = prob.psi_energy_grad(psi, seed, grad)
    phi[:] = prob.phi
    return energy, grad[:-1], float(grad[-1])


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


