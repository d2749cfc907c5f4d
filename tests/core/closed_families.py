"""Closed-curve test families of issue 11 (their plain exhaustive seed search is
``tests/reference/closed.py``).

Used by ``tests/core/test_closed_search.py`` and ``benchmarks/bench_closed.py``. Every
family returns ``(source, target, landmarks, options)`` for ``ma.match``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import morph_app as ma
from morph_app.core.sampling import matching_grid, sample_for_matching
from morph_app.core.synthetic import random_smooth_function


def hard_grid_problem(rng, n, count):
    """Closed source and target sampled on hard-landmark grids (the pairs are nodes) with
    ``count`` pairs in order and reachable: ``(source, target, pairs)``, SampledCurves and
    a (count, 2) array (the fill kernels' tests)."""
    s0 = np.sort(rng.uniform(0.05, 0.95, count))
    s1 = np.sort(np.clip(s0 + rng.uniform(-0.08, 0.08, count), 0.03, 0.97))  # reachable
    f, g = (random_smooth_function(rng, modes=3, closed=True) for _ in range(2))
    src = sample_for_matching(ma.Curve(f(np.arange(4 * n) / (4 * n)), closed=True),
                              matching_grid(n, True, s0))
    tgt = sample_for_matching(ma.Curve(g(np.arange(4 * n) / (4 * n)), closed=True),
                              matching_grid(n + int(rng.integers(-3, 4)), True, s1))
    return src, tgt, np.c_[s0, s1]


class CountingCancel:
    """A cancel flag that records each check in ``events`` and is set after ``after``
    checks (the cancel tests count the checks between the DP solves)."""

    def __init__(self, events: list, after: int):
        self.events = events
        self.after = after
        self.calls = 0

    def is_set(self) -> bool:
        self.calls += 1
        self.events.append("check")
        return self.calls > self.after


def rot2(deg):
    a = np.radians(deg)
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def circle_warp(rng, lo, hi, modes=2):
    """A random circle diffeomorphism γ of [0, 1] with γ' between ``lo`` and ``hi``
    (log γ' a few Fourier modes scaled into [log lo, log hi], then normalised)."""
    fine = np.linspace(0.0, 1.0, 4001)
    g = np.zeros_like(fine)
    for k in range(1, modes + 1):
        g += rng.normal() * np.cos(2 * np.pi * k * fine + rng.uniform(0, 2 * np.pi)) / k
    g = (g - g.min()) / max(np.ptp(g), 1e-12)
    speed = np.exp(np.log(lo) + g * (np.log(hi) - np.log(lo)))
    gam = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(fine))])
    gam /= gam[-1]

    def gamma(u):
        u = np.asarray(u, dtype=float)
        base = np.floor(u)
        return base + np.interp(u - base, fine, gam)

    return gamma


def _polar(radius):
    def shape(s):
        th = 2 * np.pi * np.asarray(s, dtype=float)
        r = radius(th)
        return np.c_[r * np.cos(th), r * np.sin(th)]
    return shape


def star(lobes=5, depth=0.3, defect=0.05, harmonic=2):
    return _polar(lambda th: 1.0 + depth * np.cos(lobes * th) + defect * np.cos(harmonic * th))


def gear(teeth=8, defect=0.08):
    def radius(th):
        r = 1.0 + 0.12 * np.tanh(4.0 * np.cos(teeth * th))
        return r + defect * np.exp(-((np.mod(th - 1.0, 2 * np.pi) - np.pi) ** 2) / 0.05)
    return _polar(radius)


def polygon(sides=6, defect=0.12):
    corners = np.c_[np.cos(2 * np.pi * np.arange(sides) / sides),
                    np.sin(2 * np.pi * np.arange(sides) / sides)]
    corners[0] *= 1.0 + defect
    loop = np.vstack([corners, corners[:1]])
    seg = np.linalg.norm(np.diff(loop, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)]) / seg.sum()

    def shape(s):
        s = np.mod(np.asarray(s, dtype=float), 1.0)
        return np.c_[np.interp(s, cum, loop[:, 0]), np.interp(s, cum, loop[:, 1])]
    return shape


def moved_copy(rng, shape, n, lo, hi, noise=0.0):
    """``shape`` sampled at n points, and a copy reparametrized by γ (γ' in [lo, hi]),
    reseeded, rotated, scaled and moved (plus a little smooth noise)."""
    u = np.arange(n) / n
    gamma = circle_warp(rng, lo, hi)
    shift = rng.uniform()
    pts = shape(shift + gamma(u))
    if noise:
        pts = pts + noise * random_smooth_function(rng, modes=3, closed=True)(u)
    pts = rng.uniform(0.3, 3.0) * pts @ rot2(rng.uniform(0, 360)).T + rng.normal(size=2)
    return ma.Curve(shape(u), closed=True), ma.Curve(pts, closed=True)


def family(name, rng, n):
    """One random pair of a family: (source, target, landmarks, match keywords)."""
    if name == "warped":
        f = random_smooth_function(rng, modes=3, closed=True)
        src, tgt = moved_copy(rng, f, n, 1 / 3, 3.0, noise=0.05)
        return src, tgt, None, {}
    if name == "symmetric":
        kind = rng.integers(3)
        shape = (star(int(rng.integers(4, 7)), defect=rng.uniform(0.03, 0.08)) if kind == 0
                 else gear(int(rng.integers(6, 10))) if kind == 1
                 else polygon(int(rng.integers(5, 8))))
        src, tgt = moved_copy(rng, shape, n, 0.6, 1.4)
        return src, tgt, None, {}
    if name == "unrelated":
        a = random_smooth_function(rng, modes=4, closed=True)
        b = random_smooth_function(rng, modes=4, closed=True)
        u = np.arange(n) / n
        return ma.Curve(a(u), closed=True), ma.Curve(b(u), closed=True), None, {}
    if name == "landmarks":
        f = random_smooth_function(rng, modes=3, closed=True)
        src, tgt = moved_copy(rng, f, n, 0.5, 2.0, noise=0.15)
        # one pair across the seam and one anywhere
        pairs = [[rng.uniform(0.9, 1.0), rng.uniform(0.0, 0.1)], [rng.uniform(), rng.uniform()]]
        return src, tgt, pairs, {"lam": float(rng.choice([1.0, 10.0, 100.0]))}
    if name == "hard":
        f = random_smooth_function(rng, modes=3, closed=True)
        src, tgt = moved_copy(rng, f, n, 0.5, 2.0, noise=0.15)
        s0 = np.sort(rng.uniform(0.0, 1.0, 2))
        s1 = np.mod(rng.uniform() + np.array([0.0, s0[1] - s0[0]]), 1.0)
        return src, tgt, np.c_[s0, s1].tolist(), {"landmark_mode": "hard"}
    raise ValueError(name)


FAMILIES = ("warped", "symmetric", "unrelated", "landmarks", "hard")


MPEG7_SUBSET = Path(__file__).resolve().parent.parent / "data" / "mpeg7_13x6x100.npz"


def mpeg7_outlines() -> np.ndarray:
    """Real outlines: 13 MPEG-7 CE-Shape-1 classes × 6 shapes × 100 points, (13, 6, 100, 2)
    (``tests/data/NOTICE.md``)."""
    return np.load(MPEG7_SUBSET)["curves"]


def mpeg7_pairs(rng, count, shapes=None):
    """``count`` pairs of MPEG-7 outlines as closed Curves, alternately of one class and of
    two different classes: a list of ``(source, target, same_class)``; ``shapes`` (classes,
    shapes, points, 2) the outlines to draw from (default: the test subset)."""
    shapes = mpeg7_outlines() if shapes is None else shapes
    out = []
    for k in range(count):
        c0 = int(rng.integers(len(shapes)))
        c1 = c0 if k % 2 == 0 else int((c0 + rng.integers(1, len(shapes))) % len(shapes))
        i, j = rng.choice(shapes.shape[1], 2, replace=False)
        out.append((ma.Curve(shapes[c0, i], closed=True), ma.Curve(shapes[c1, j], closed=True),
                    c0 == c1))
    return out


def with_a_point_on_each_edge(points: np.ndarray, fractions: np.ndarray) -> np.ndarray:
    """The closed polyline through ``points`` (N, d) with a point at ``fractions[i]`` (N,) of
    edge i: the same polyline, sampled at 2N points (the sampling tests and benchmark)."""
    following = np.roll(points, -1, axis=0)
    inserted = points + fractions[:, None] * (following - points)
    return np.stack([points, inserted], axis=1).reshape(-1, points.shape[1])
