"""Gradient descent (paper §3.1): exact gradients of the discrete functional and the solver."""

import threading

import numpy as np
import pytest

from morph_app.core.curve import Curve
from morph_app.core.energy import evaluate_energy
from morph_app.core.errors import Cancelled, InputError
from morph_app.core.gradient.descent import (
    gradient_descent,
    psi_gradient,
    warp_from_psi,
    warp_gradient,
)
from morph_app.core.landmarks import LandmarkKind, LandmarkTerm
from morph_app.core.match import match
from morph_app.core.sampling import matching_grid, sample_for_matching
from morph_app.core.synthetic import random_smooth_function
from morph_app.core.warp import Warp

FD_STEP = 1e-6
FD_TOL = 2e-6   # central differences of a piecewise-smooth function: O(step²) plus rounding


# -- helpers ---------------------------------------------------------------------------------
fourier_curve = random_smooth_function  # shared with the library's tests


def similar_pair(rng, n=300, amp=0.25, eps=0.2):
    """A curve and a smoothly deformed, smoothly reparametrized copy: target(γ(t)) ≈ source(t)."""
    f, g = fourier_curve(rng), fourier_curve(rng)
    amp = amp * rng.uniform(-1.0, 1.0)

    def gamma(t):
        return t + amp * np.sin(np.pi * t) * (1.0 - t)

    fine = np.linspace(0.0, 1.0, 4001)
    u = np.linspace(0.0, 1.0, n)
    back = np.interp(u, gamma(fine), fine)
    return Curve(f(u)), Curve(f(back) + eps * g(back)), gamma


def sampled(points, n, closed=False):
    curve = Curve(points, closed=closed)
    return sample_for_matching(curve, matching_grid(n, closed))


def random_problem(rng, make_curve, closed=False, n0=37, n1=29, pieces=23):
    src = sampled(make_curve(n=90, closed=closed), n0, closed)
    tgt = sampled(make_curve(n=90, closed=closed), n1, closed)
    t = np.linspace(0.0, 1.0, pieces + 1)
    psi = np.exp(0.4 * rng.normal(size=pieces))
    seed = 0.27 if closed else 0.0  # not at a landmark s1: the inverse has a kink there
    return src, tgt, warp_from_psi(t, psi, seed, closed)


def rotation(theta):
    return np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])


def term_for(kind, symmetric, closed):
    if kind is None:
        return None
    return LandmarkTerm(s0=np.array([0.21, 0.63]), s1=np.array([0.3, 0.55]), lam=0.7,
                        kind=kind, symmetric=symmetric, circular=closed)


CASES = [(closed, kind, sym) for closed in (False, True)
         for kind in (None, LandmarkKind.PARAMETER, LandmarkKind.POINT)
         for sym in ((False,) if kind is None else (False, True))]


# -- gradients against finite differences of evaluate_energy ----------------------------------
@pytest.mark.parametrize(("closed", "kind", "symmetric"), CASES)
def test_warp_gradient_matches_finite_differences(rng, make_curve, closed, kind, symmetric):
    """Lemma 13 (φ representation): ∂E/∂φ_k against central differences of the evaluator."""
    src, tgt, warp = random_problem(rng, make_curve, closed)
    term = term_for(kind, symmetric, closed)
    rot = rotation(0.4) if closed else None

    def energy(values):
        return evaluate_energy(src, tgt, Warp(warp.t, values, closed), rotation=rot,
                               landmarks=term).total

    got = warp_gradient(src, tgt, warp, rotation=rot, landmarks=term)
    assert got.energy.total == pytest.approx(energy(warp.values), abs=1e-12)
    fd = np.zeros(len(warp.t))
    for k in range(1, len(warp.t) - 1):
        bump = np.zeros(len(warp.t))
        bump[k] = FD_STEP
        fd[k] = (energy(warp.values + bump) - energy(warp.values - bump)) / (2 * FD_STEP)
    if closed:  # the two end nodes move together: the seed
        bump = np.zeros(len(warp.t))
        bump[[0, -1]] = FD_STEP
        fd[0] = (energy(warp.values + bump) - energy(warp.values - bump)) / (2 * FD_STEP)
    assert np.max(np.abs(got.grad - fd)) < FD_TOL * max(1.0, np.max(np.abs(fd)))
    assert np.max(np.abs(fd)) > 0.1  # the comparison is not between zeros


@pytest.mark.parametrize(("closed", "kind", "symmetric"), CASES)
def test_psi_gradient_matches_finite_differences(rng, make_curve, closed, kind, symmetric):
    """Lemma 15 (ψ = √φ' representation, eq. 26) and the seed derivative for circle maps."""
    src, tgt, warp = random_problem(rng, make_curve, closed)
    term = term_for(kind, symmetric, closed)
    rot = rotation(-0.7) if closed else None
    got = psi_gradient(src, tgt, warp, rotation=rot, landmarks=term)

    def energy(psi, seed):
        w = warp_from_psi(warp.t, psi, seed, closed)
        return evaluate_energy(src, tgt, w, rotation=rot, landmarks=term).total

    assert got.energy.total == pytest.approx(energy(got.psi, got.seed), abs=1e-12)
    fd = np.zeros(len(got.psi))
    for i in range(len(got.psi)):
        bump = np.zeros(len(got.psi))
        bump[i] = FD_STEP
        fd[i] = (energy(got.psi + bump, got.seed)
                 - energy(got.psi - bump, got.seed)) / (2 * FD_STEP)
    assert np.max(np.abs(got.grad_psi - fd)) < FD_TOL
    assert np.max(np.abs(fd)) > 0.05
    # normalisation makes E scale invariant in ψ: the gradient is tangent to the sphere
    assert abs(got.psi @ got.grad_psi) < 1e-10
    if closed:
        fs = (energy(got.psi, got.seed + FD_STEP)
              - energy(got.psi, got.seed - FD_STEP)) / (2 * FD_STEP)
        assert abs(got.grad_seed - fs) < FD_TOL * max(1.0, abs(fs))


@pytest.mark.parametrize("closed", [False, True])
def test_psi_gradient_is_the_chain_rule_of_warp_gradient(rng, make_curve, closed):
    """Two derivations agree: ∂E/∂ψ · δψ equals ∂E/∂φ · δφ for the δφ that δψ induces."""
    src, tgt, warp = random_problem(rng, make_curve, closed)
    term = term_for(LandmarkKind.POINT, True, closed)
    pg = psi_gradient(src, tgt, warp, landmarks=term)
    wg = warp_gradient(src, tgt, warp, landmarks=term)
    h = np.diff(warp.t)
    for _ in range(3):
        dpsi = rng.normal(size=len(pg.psi))
        # φ_k = seed + P_k / Z with P_k = Σ_{j<k} h ψ², Z = P_K: differentiate by hand
        dp = np.concatenate([[0.0], np.cumsum(2 * h * pg.psi * dpsi)])
        z, dz = np.sum(h * pg.psi ** 2), dp[-1]
        p = np.concatenate([[0.0], np.cumsum(h * pg.psi ** 2)])
        dphi = dp / z - p * dz / z ** 2
        via_phi = float(wg.grad[1:-1] @ dphi[1:-1])
        assert pg.grad_psi @ dpsi == pytest.approx(via_phi, rel=1e-9, abs=1e-12)
    if closed:
        # a seed shift with ψ fixed moves every node: Σ_k ∂E/∂φ_k (ends counted once)
        full = wg.grad[1:-1].sum() + wg.grad[0]
        assert pg.grad_seed == pytest.approx(full, rel=1e-9, abs=1e-12)


def test_lemma13_corrected_l2_gradient_on_smooth_curves(rng):
    """The L² gradient under Lemma 13, as corrected, against the discrete derivative.

    The proof's first display, ``−2 ∫ <q0 − q1⋆φ, δφ'/(2φ') q1⋆φ + (q1'⋆φ) δφ>``, evaluated
    with smooth SRVs on a fine quadrature, must match the exact derivative of the discrete
    functional on a fine grid in a smooth direction δφ.
    """
    f0, f1 = fourier_curve(rng, modes=3), fourier_curve(rng, modes=3)
    n = 4000
    src = sample_for_matching(Curve(f0(np.linspace(0, 1, 4 * n))), matching_grid(n, False))
    tgt = sample_for_matching(Curve(f1(np.linspace(0, 1, 4 * n))), matching_grid(n, False))

    def phi_of(t):
        return t + 0.1 * np.sin(np.pi * t)

    def dphi_of(t):
        return 1.0 + 0.1 * np.pi * np.cos(np.pi * t)

    warp = Warp(src.params, phi_of(src.params))
    wg = warp_gradient(src, tgt, warp)
    direction = 0.05 * np.sin(2 * np.pi * src.params)
    discrete = float(wg.grad @ direction)

    # continuous reference: SRVs of the unit-length curves from a very fine sampling
    fine = np.linspace(0.0, 1.0, 200001)
    mid = 0.5 * (fine[1:] + fine[:-1])

    def srv(curve, scale):
        v = np.gradient(curve(fine), fine, axis=0) / scale
        return v / np.sqrt(np.linalg.norm(v, axis=1))[:, None]

    q0 = srv(f0, src.scale)
    q1 = srv(f1, tgt.scale)
    dq1 = np.gradient(q1, fine, axis=0)
    p, dp = phi_of(mid), dphi_of(mid)
    q0m = np.stack([np.interp(mid, fine, q0[:, c]) for c in range(2)], axis=1)
    q1p = np.stack([np.interp(p, fine, q1[:, c]) for c in range(2)], axis=1)
    dq1p = np.stack([np.interp(p, fine, dq1[:, c]) for c in range(2)], axis=1)
    star = np.sqrt(dp)[:, None] * q1p            # q1 ⋆ φ
    dstar = np.sqrt(dp)[:, None] * dq1p          # q1' ⋆ φ
    dir_mid = 0.05 * np.sin(2 * np.pi * mid)
    ddir_mid = 0.05 * 2 * np.pi * np.cos(2 * np.pi * mid)
    integrand = np.sum((q0m - star) * ((ddir_mid / (2 * dp))[:, None] * star
                                       + dstar * dir_mid[:, None]), axis=1)
    continuous = -2.0 * float(np.sum(integrand * np.diff(fine)))
    assert abs(continuous) > 1e-2
    assert discrete == pytest.approx(continuous, rel=1e-3)


# -- the solver ------------------------------------------------------------------------------
def test_known_warp_recovered_from_identity(rng):
    """target = source ∘ γ⁻¹ ⇒ φ = γ, found by gradient descent from the identity."""
    f = fourier_curve(rng, modes=3)

    def gamma(t):
        return t + 0.2 * np.sin(np.pi * t) * (1.0 - t)

    fine = np.linspace(0.0, 1.0, 4001)
    u = np.linspace(0.0, 1.0, 400)
    src = Curve(f(u))
    tgt = Curve(f(np.interp(u, gamma(fine), fine)))
    res = match(src, tgt, method="gradient", n_samples=200)
    s = np.linspace(0.0, 1.0, 501)
    assert np.max(np.abs(res.warp(s) - gamma(s))) < 0.02
    assert res.elastic_energy < 1e-3


def test_dp_gradient_never_worse_and_better_on_coarse_grids(rng, make_curve):
    """Distinct random shapes: refinement below a coarse DP grid lowers the energy."""
    better = 0
    for n_samples in (30, 40, 50, 30, 40, 50):
        a, b = make_curve(n=200, modes=3), make_curve(n=200, modes=3)
        dp = match(a, b, method="dp", n_samples=n_samples)
        refined = match(a, b, method="dp+gradient", n_samples=n_samples)
        assert refined.energy <= dp.energy + 1e-12
        better += refined.energy < dp.energy * (1 - 1e-4)
        # the reported number is the evaluator's
        src = sample_for_matching(Curve(a), matching_grid(n_samples, False))
        tgt = sample_for_matching(Curve(b), matching_grid(n_samples, False))
        assert evaluate_energy(src, tgt, refined.warp).total == pytest.approx(refined.energy)
    assert better >= 5


def test_gradient_from_identity_close_to_dp_on_smooth_problems(rng):
    for _ in range(6):
        src, tgt, _ = similar_pair(rng)
        dp = match(src, tgt, method="dp", n_samples=200)
        gd = match(src, tgt, method="gradient", n_samples=200)
        assert gd.energy <= 1.05 * dp.energy
        assert np.all(np.diff(gd.warp.values) >= 0)
        assert gd.warp.values[0] == 0.0 and gd.warp.values[-1] == 1.0


@pytest.mark.parametrize("kind", ["parameter", "point"])
def test_soft_landmarks_honoured_as_lambda_grows(rng, kind):
    src, tgt, gamma = similar_pair(rng, amp=0.1)
    s0 = np.array([0.3, 0.7])
    s1 = gamma(s0) + np.array([0.08, -0.06])     # ask for something the shapes do not want
    pairs = np.column_stack([s0, s1])
    residuals = []
    for lam in (0.0, 1.0, 100.0, 1e4):
        res = match(src, tgt, landmarks=pairs, lam=lam, method="gradient", n_samples=150,
                    landmark_kind=kind, max_iter=400)
        residuals.append(np.max(np.abs(res.warp(s0) - s1)))
    assert residuals[0] > 0.04
    assert all(b <= a + 1e-6 for a, b in zip(residuals, residuals[1:], strict=False))
    assert residuals[-1] < 0.01


def test_dp_gradient_with_landmarks_not_worse_than_dp(make_curve):
    a, b = make_curve(n=200, modes=3), make_curve(n=200, modes=3)
    pairs = [(0.25, 0.4), (0.75, 0.7)]
    for kind in ("parameter", "point"):
        dp = match(a, b, landmarks=pairs, lam=5.0, method="dp", n_samples=60,
                   landmark_kind=kind)
        ref = match(a, b, landmarks=pairs, lam=5.0, method="dp+gradient", n_samples=60,
                    landmark_kind=kind)
        assert ref.energy <= dp.energy + 1e-12


def test_callback_energies_nonincreasing(rng):
    src, tgt, _ = similar_pair(rng)
    seen = []
    res = match(src, tgt, method="gradient", n_samples=120,
                callback=lambda step, energy: seen.append((step, energy)))
    energies = [e for _, e in seen]
    assert len(energies) > 5
    # match's closing report is the evaluator's number: equal up to rounding
    assert np.all(np.diff(energies) <= 1e-12)
    assert energies[-1] == pytest.approx(res.energy, rel=1e-9)


def test_cancel_from_the_callback_raises_quickly(rng):
    src, tgt, _ = similar_pair(rng)
    event = threading.Event()
    steps = []

    def cb(step, energy):
        steps.append(step)
        if len(steps) == 2:
            event.set()

    with pytest.raises(Cancelled):
        match(src, tgt, method="gradient", n_samples=120, callback=cb, cancel=event)
    assert len(steps) == 2


def test_result_history_and_direct_call(rng):
    src_c, tgt_c, _ = similar_pair(rng)
    src = sample_for_matching(src_c, matching_grid(100, False))
    tgt = sample_for_matching(tgt_c, matching_grid(100, False))
    start = evaluate_energy(src, tgt, Warp.identity()).total
    res = gradient_descent(src, tgt, Warp.identity(), max_iter=50)
    assert res.history[0] == pytest.approx(start, rel=1e-12)
    assert np.all(np.diff(res.history) < 0)
    assert res.iterations == len(res.history) - 1 <= 50
    assert res.energy.total == pytest.approx(res.history[-1], rel=1e-9)
    assert res.energy.total < start
    # zero iterations: the start itself comes back
    same = gradient_descent(src, tgt, Warp.identity(), max_iter=0)
    assert same.energy.total == pytest.approx(start)


def test_closed_curve_seed_and_warp_recovered(rng):
    """c1(u) = c0(shift + γ(u)) ⇒ φ(t) = γ⁻¹(t − shift mod 1), seed free."""
    f = fourier_curve(rng, closed=True)
    shift, amp = 0.13, 0.04

    def gamma(t):
        return t + amp * np.sin(2 * np.pi * t)

    n = 160
    u = np.arange(n) / n
    src = sample_for_matching(Curve(f(u), closed=True), matching_grid(n, True))
    tgt = sample_for_matching(Curve(f(np.mod(shift + gamma(u), 1.0)), closed=True),
                              matching_grid(n, True))
    res = gradient_descent(src, tgt, Warp.identity(closed=True), free_seed=True)
    fine = np.linspace(0.0, 1.0, 2001)
    s = np.linspace(0.0, 1.0, 101)
    truth = np.interp(np.mod(s - shift, 1.0), gamma(fine), fine)
    assert res.warp.closed and 0.0 <= res.warp.values[0] < 1.0
    assert np.max(np.abs(np.mod(res.warp(s) - truth + 0.5, 1.0) - 0.5)) < 0.01


def test_bad_inputs_raise_input_error(make_curve):
    src = sampled(make_curve(n=50), 30)
    tgt = sampled(make_curve(n=50), 30)
    with pytest.raises(InputError, match="free_seed"):
        gradient_descent(src, tgt, Warp.identity(), free_seed=True)
    with pytest.raises(InputError, match="circle-map"):
        gradient_descent(src, tgt, Warp.identity(closed=True))
    with pytest.raises(InputError, match="φ\\(1\\) = 1"):
        gradient_descent(src, tgt, Warp([0, 1], [0, 0.5]))
    with pytest.raises(InputError, match="psi"):
        warp_from_psi([0, 0.5, 1], [1.0])


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("pieces", [7, 8, 51])
def test_fast_smoother_matches_explicit_basis(rng, closed, pieces, monkeypatch):
    """The cached operator and the DCT / FFT preconditioner both equal Σ_k w_k <g, b_k> b_k
    with an explicit basis."""
    from morph_app.core.gradient import descent as gradient
    from morph_app.core.gradient.descent import _Smoother

    tau = np.linspace(0.0, 1.0, pieces + 1)
    matrix = _Smoother(tau, closed, True, 0.05)
    monkeypatch.setattr(gradient, "OPERATOR_MAX_PIECES", 0)
    fast = _Smoother(tau, closed, True, 0.05)
    dense = _Smoother(tau, closed, True, 0.05, dense=True)
    assert matrix.operator is not None and fast.operator is None
    assert fast.uniform and not dense.uniform
    for _ in range(3):
        g = rng.normal(size=pieces + 1)
        assert np.max(np.abs(fast.apply(g) - dense.apply(g))) < 1e-12
        assert np.max(np.abs(matrix.apply(g) - dense.apply(g))) < 1e-12
    # and the explicit basis is orthonormal on the pieces: P with ℓ = 0 is the identity
    plain = _Smoother(tau, closed, True, 0.0, dense=True)
    g = rng.normal(size=pieces + 1)
    h = np.full(pieces, 1.0 / pieces)
    full = plain.apply(g)[:-1]
    if closed and pieces % 2 == 0:
        return  # the Nyquist mode is left out on an even circle grid
    assert np.max(np.abs(full - g[:-1] / h)) < 1e-9 * np.max(np.abs(g[:-1] / h))


@pytest.mark.parametrize("k", [1, 2, 3, 8, 199, 200])
def test_numpy_dcts_are_scipys_unnormalised_dcts(k):
    # the smoother's DCTs on NumPy's FFT (scipy.fft stays unimported for open matches)
    from scipy.fft import dct

    from morph_app.core.gradient.dct import dct2, dct3

    x = np.random.default_rng(k).normal(size=k)
    np.testing.assert_allclose(dct2(x), dct(x, type=2), atol=1e-12 * k)
    np.testing.assert_allclose(dct3(x), dct(x, type=3), atol=1e-12 * k)
    np.testing.assert_allclose(dct3(dct2(x)), 2 * k * x, atol=1e-12 * k)


# -- the fused numba kernels of the descent (gradient_terms._psi_elastic[_grad]) --------------
def _kernel_problem(rng, make_curve, closed, kind, symmetric, uneven):
    from morph_app.core.gradient.terms import _make_problem

    src, tgt, warp = random_problem(rng, make_curve, closed, pieces=31)
    tau = warp.t
    if uneven:
        tau = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0.0, 1.0, size=30)]))
    term = term_for(kind, symmetric, closed)
    rot = rotation(0.3) if closed else None
    prob = _make_problem(src, tgt, tau, rot, term, closed)
    psi = np.exp(0.5 * rng.normal(size=len(tau) - 1))
    psi[::7] *= -1.0                      # only ψ² matters: signs must not change the energy
    psi /= np.sqrt(np.diff(tau) @ psi ** 2)
    seed = 0.31 if closed else 0.0
    return src, tgt, rot, term, prob, tau, psi, seed


@pytest.mark.parametrize("uneven", [False, True])
@pytest.mark.parametrize(("closed", "kind", "symmetric"), CASES)
def test_fused_energy_kernels_match_the_evaluator(rng, make_curve, closed, kind, symmetric,
                                                  uneven):
    """Both fused kernels (energy only, energy + gradient) equal core/energy.py's
    independent evaluation of the warp that (ψ, seed) describes, and fill φ with its nodes."""
    src, tgt, rot, term, prob, tau, psi, seed = _kernel_problem(
        rng, make_curve, closed, kind, symmetric, uneven)
    warp = warp_from_psi(tau, np.abs(psi), seed, closed)
    want = evaluate_energy(src, tgt, warp, rotation=rot, landmarks=term)
    got = prob.psi_energy(psi, seed)
    assert got == pytest.approx(want.total, rel=1e-11, abs=1e-12)
    assert np.allclose(prob.phi, warp.values, rtol=0.0, atol=1e-12)
    grad = np.empty(len(psi) + 1)
    parts = prob.psi_energy_grad(psi, seed, grad)
    assert parts.total == pytest.approx(want.total, rel=1e-11, abs=1e-12)
    assert parts.landmark == pytest.approx(want.landmark, rel=1e-11, abs=1e-12)
    assert np.allclose(prob.phi, warp.values, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("uneven", [False, True])
@pytest.mark.parametrize(("closed", "kind", "symmetric"), CASES)
def test_fused_gradient_kernel_matches_central_differences(rng, make_curve, closed, kind,
                                                           symmetric, uneven):
    """∂E/∂ψ_j (signed ψ) and ∂E/∂seed of the fused kernel against central differences of
    evaluate_energy (the plain reference), on even and uneven node grids."""
    src, tgt, rot, term, prob, tau, psi, seed = _kernel_problem(
        rng, make_curve, closed, kind, symmetric, uneven)

    def energy(p, s):
        w = warp_from_psi(tau, np.abs(p), s, closed)
        return evaluate_energy(src, tgt, w, rotation=rot, landmarks=term).total

    grad = np.empty(len(psi) + 1)
    prob.psi_energy_grad(psi, seed, grad)
    fd = np.zeros(len(psi))
    for j in range(len(psi)):
        bump = np.zeros(len(psi))
        bump[j] = FD_STEP
        fd[j] = (energy(psi + bump, seed) - energy(psi - bump, seed)) / (2 * FD_STEP)
    scale = max(1.0, np.max(np.abs(fd)))
    assert np.max(np.abs(grad[:-1] - fd)) < FD_TOL * scale
    assert np.max(np.abs(fd)) > 0.05
    if closed:
        fs = (energy(psi, seed + FD_STEP) - energy(psi, seed - FD_STEP)) / (2 * FD_STEP)
        assert abs(grad[-1] - fs) < FD_TOL * max(1.0, abs(fs))


@pytest.mark.parametrize("landmark", [None, (LandmarkKind.PARAMETER, False),
                                      (LandmarkKind.POINT, True)])
@pytest.mark.parametrize("level_tol", [1e-4, 0.05])
@pytest.mark.parametrize("uneven", [False, True])
@pytest.mark.parametrize("closed", [False, True])
def test_compiled_iteration_follows_the_python_loop(rng, closed, uneven, level_tol, landmark,
                                                    monkeypatch):
    """The compiled descent (gradient._iterate) takes the plain loop's steps (gradient._descend,
    NumPy smoother and L-BFGS): same iterates and energies over the first steps, through the
    coarse-to-fine level changes (forced early with a large level tolerance) and across the
    end of one compiled call (_CHUNK steps)."""
    from morph_app.core.gradient import descent as gradient

    monkeypatch.setattr(gradient, "_LEVEL_TOL", level_tol)
    n = 40
    f, g = fourier_curve(rng), fourier_curve(rng)
    u = np.linspace(0.0, 1.0, n)
    src = sample_for_matching(Curve(f(u), closed=closed), matching_grid(n, closed))
    tgt = sample_for_matching(Curve(g(u), closed=closed), matching_grid(n, closed))
    tau = src.params
    if uneven:
        tau = np.unique(np.concatenate([tau, rng.uniform(0.0, 1.0, size=9)]))
    term = None if landmark is None else term_for(landmark[0], landmark[1], closed)
    grid = gradient.NodeGridDescent(src, tgt, tau, closed=closed, free_seed=closed,
                                    landmarks=term)
    assert grid.operators() is not None
    phi = tau + (0.13 if closed else 0.0)
    x0 = gradient._psi_of(phi, grid.problem.h)
    ref, got = [], []
    steps = gradient._CHUNK + 4                          # across a compiled call's end
    a = gradient._descend(grid.problem, x0, grid.smoother, len(grid.levels), closed, steps,
                          1e-6, None, ref.append)
    b = gradient._descend_compiled(grid.problem, x0, grid.operators(), closed, steps, 1e-6,
                                   None, got.append)
    assert a[2] == b[2] and len(ref) == len(got) > 5
    assert np.max(np.abs(a[0] - b[0])) < 1e-8
    assert np.max(np.abs(np.array(ref) - np.array(got))) < 1e-10
    assert np.all(np.diff(got) < 0.0)


@pytest.mark.parametrize("closed", [False, True])
def test_compiled_landmark_term_matches_the_python_one(rng, make_curve, closed):
    """gradient_terms._landmark_terms (compiled) equals _Problem.landmarks (NumPy) in value
    and node forces: parameter and point kinds, one-sided and symmetric, circular or not,
    with a flat piece in φ."""
    from morph_app.core.gradient.terms import _landmark_terms, _make_problem

    src = sampled(make_curve(n=90, closed=closed), 37, closed)
    tgt = sampled(make_curve(n=90, closed=closed), 29, closed)
    tau = np.linspace(0.0, 1.0, 24)
    for kind in (LandmarkKind.PARAMETER, LandmarkKind.POINT):
        for symmetric in (False, True):
            for circular in ((False, True) if closed else (False,)):
                term = LandmarkTerm(s0=np.array([0.21, 0.63, 0.9]),
                                    s1=np.array([0.3, 0.55, 0.97]), lam=0.7, kind=kind,
                                    symmetric=symmetric, circular=circular)
                prob = _make_problem(src, tgt, tau, None, term, closed)
                forces, pairs, flags, lam, p0, p1, scratch = prob.compiled_landmarks()
                for _ in range(3):
                    psi = np.exp(0.6 * rng.normal(size=len(tau) - 1))
                    psi[3] = 0.0
                    phi = warp_from_psi(tau, psi, 0.27 if closed else 0.0, closed).values
                    want, want_grad = prob.landmarks(phi)
                    got = _landmark_terms(tau, prob.h, phi, pairs[0], pairs[1], lam,
                                          bool(flags[1]), bool(flags[2]), bool(flags[3]),
                                          closed, prob.t0, p0, prob.u1, p1, True, forces,
                                          scratch[0], scratch[1])
                    assert got == pytest.approx(want, rel=1e-13, abs=1e-15)
                    assert np.max(np.abs(forces - want_grad)) < 1e-13
                    assert want > 1e-3 and np.max(np.abs(want_grad)) > 1e-3
