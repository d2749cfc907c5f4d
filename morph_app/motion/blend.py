"""Interpolating two motions at a blend weight t, with the paper's four methods (§4.2).

Both clips become curves in joint space (Remark 9: unwrapped radians, parameter = time).
An *alignment* φ maps the first clip's reference parameter s to the second's (identity for
``linear`` and ``elastic``; ``match(..., method="dp")`` for ``reparam``; the same with the
feature times as parameter-space landmarks for ``features``). On a grid of s:

- ``linear``: ``(1 − t) A(s) + t B(s)``, frame by frame on a common normalized time;
- the elastic methods: the SRV geodesic (eq. 9) between ``A`` and ``B ∘ φ``, computed on the
  unit-length curves and scaled by the interpolated length (DESIGN §2);
- durations interpolate: the blended frame at s plays at ``τ(s) = (1 − t) s T_A + t φ(s) T_B``,
  and the result is resampled at a uniform frame rate;
- root translation is blended after alignment: the horizontal *velocity* of both clips at
  aligned instants is interpolated and integrated over τ (so a blend does not drag its feet
  between two positions), height and any other position channel are interpolated.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from ..core.errors import InputError
from .features import FeatureTimes, detect_knee_crossings
from .representation import JointSpaceCurve, from_joint_space, to_joint_space
from .skeleton import Joint, Motion, Skeleton

__all__ = ["BlendMethod", "Alignment", "BlendResult", "align_motions", "blend_motions",
           "srv_geodesic", "check_compatible", "parse_feature_spec", "resolve_features"]


class BlendMethod(StrEnum):
    """The four interpolation schemes of the paper's Figs. 5–6."""

    LINEAR = "linear"        # Euler angles, frame by frame on normalized time
    ELASTIC = "elastic"      # SRV geodesic, no reparametrization
    REPARAM = "reparam"      # SRV geodesic after DP time alignment
    FEATURES = "features"    # ... with feature times as landmarks (Remark 9)


@dataclass(frozen=True, eq=False)
class Alignment:
    """A time alignment of clip B to clip A.

    Attributes
    ----------
    method : BlendMethod
    grid : (n,) array
        Reference parameters s of clip A in [0, 1].
    warp : (n,) array
        φ(s): the aligned reference parameters of clip B.
    features : (FeatureTimes, FeatureTimes) or None
        The feature times used as landmarks (``features`` method).
    match : object or None
        The ``morph_app.match`` result, when a solver ran.
    seconds : float
        Solve time (0 for the identity alignments).
    """

    method: BlendMethod
    grid: np.ndarray
    warp: np.ndarray
    features: tuple[FeatureTimes, FeatureTimes] | None
    match: object | None
    seconds: float

    def landmark_residuals(self) -> np.ndarray:
        """(n,) |φ(s0_i) − s1_i| at the feature landmarks (empty without features)."""
        if self.features is None:
            return np.zeros(0)
        fa, fb = self.features
        return np.abs(np.interp(fa.params, self.grid, self.warp) - fb.params)


@dataclass(frozen=True, eq=False)
class BlendResult:
    """A blended motion and how it was made.

    Attributes
    ----------
    motion : Motion
        The blend, on a skeleton with interpolated bone offsets; writes back to BVH.
    t : float
    alignment : Alignment
    grid_times : (n,) array
        τ(s): when the blended frame of grid point s plays (seconds).
    """

    motion: Motion
    t: float
    alignment: Alignment
    grid_times: np.ndarray

    @property
    def method(self) -> BlendMethod:
        return self.alignment.method


def check_compatible(a: Motion, b: Motion) -> None:
    """``InputError`` saying how the two clips' skeletons differ, if they do."""
    diff = a.skeleton.difference(b.skeleton)
    if diff is not None:
        raise InputError(f"the two clips have different skeletons: {diff}")


def parse_feature_spec(spec: str) -> tuple[list[float], list[float]]:
    """``"T,T,T:T,T,T"`` (seconds in clip A, then clip B) → two lists of times."""
    if spec.count(":") != 1:
        raise InputError(f"feature times must look like 0.9,2.1,3.2:1.4,2.3,3.1; got {spec!r}")
    sides = []
    for part in spec.split(":"):
        try:
            sides.append([float(x) for x in part.split(",") if x.strip()])
        except ValueError:
            raise InputError(f"feature times must be numbers (seconds), got {part!r}") from None
    return sides[0], sides[1]


def _feature_times(motion: Motion, times, which: str) -> FeatureTimes:
    t = np.asarray(times, dtype=float).reshape(-1)
    if len(t) == 0:
        raise InputError(f"no feature times for clip {which}")
    if np.any(~np.isfinite(t)) or np.any(t < 0) or np.any(t > motion.duration):
        raise InputError(f"feature times of clip {which} must lie in [0, {motion.duration:g}] s")
    if np.any(np.diff(t) <= 0):
        raise InputError(f"feature times of clip {which} must increase")
    return FeatureTimes(t, t / motion.duration)


def resolve_features(a: Motion, b: Motion, features="auto", count: int = 3
                     ) -> tuple[FeatureTimes, FeatureTimes]:
    """Feature times of both clips: detected (``"auto"``) or given ``(times_a, times_b)``."""
    if isinstance(features, str):
        if features != "auto":
            features = parse_feature_spec(features)
        else:
            fa, fb = detect_knee_crossings(a, count), detect_knee_crossings(b, count)
            n = min(len(fa), len(fb))
            if n == 0:
                which = "A" if len(fa) == 0 else "B"
                raise InputError(f"no knee crossings found in clip {which}; "
                                 "give the feature times by hand")
            return (FeatureTimes(fa.times[:n], fa.params[:n]),
                    FeatureTimes(fb.times[:n], fb.params[:n]))
    ta, tb = features
    fa, fb = _feature_times(a, ta, "A"), _feature_times(b, tb, "B")
    if len(fa) != len(fb):
        raise InputError(f"clip A has {len(fa)} feature times, clip B {len(fb)}: "
                         "they pair up one to one")
    return fa, fb


def _aligned_branch(ja: JointSpaceCurve, jb: JointSpaceCurve) -> np.ndarray:
    """B's angles shifted by whole turns so each channel sits on A's branch of the torus."""
    turns = np.round((ja.angles.mean(axis=0) - jb.angles.mean(axis=0)) / (2 * np.pi))
    return jb.angles + 2 * np.pi * turns


def align_motions(a: Motion, b: Motion, method: BlendMethod | str = "features",
                  features="auto", *, lam: float = 10.0, landmark_mode: str = "hard",
                  n_samples: int | None = None, neighborhood: int = 7,
                  cancel=None) -> Alignment:
    """Time alignment φ of clip B to clip A for ``method``.

    Parameters
    ----------
    a, b : Motion
        Same skeleton (names, hierarchy, channels); offsets may differ.
    method : BlendMethod or str
    features : "auto", "T,T:T,T" or (times_a, times_b)
        Feature times in seconds for the ``features`` method.
    lam, landmark_mode
        Landmark weight and mode handed to ``morph_app.match`` (``"hard"`` forces φ
        through the landmarks; ``"soft"`` weighs them with ``lam``).
    n_samples : int, optional
        Solver grid; defaults to the larger frame count (at most 240).
    cancel : threading.Event, optional
        Passed to the solver.
    """
    method = _method(method)
    check_compatible(a, b)
    ja, jb = to_joint_space(a), to_joint_space(b)
    n = n_samples or min(max(ja.n_frames, jb.n_frames), 240)
    grid = np.linspace(0.0, 1.0, n)
    if method in (BlendMethod.LINEAR, BlendMethod.ELASTIC):
        return Alignment(method, grid, grid.copy(), None, None, 0.0)
    import morph_app as ma  # the lead's solver; imported here so io-free code loads first

    feats = None
    landmarks: list[tuple[float, float]] = []
    if method is BlendMethod.FEATURES:
        feats = resolve_features(a, b, features)
        landmarks = [(float(s0), float(s1)) for s0, s1 in zip(feats[0].params,
                                                             feats[1].params, strict=True)]
    cb = ma.Curve(_aligned_branch(ja, jb), closed=False, params=jb.params)
    start = _time.perf_counter()
    res = ma.match(ja.curve(), cb, landmarks=landmarks,
                   lam=lam if landmarks else 0.0, method="dp",
                   landmark_mode=landmark_mode if landmarks else "soft",
                   n_samples=n, neighborhood=neighborhood, cancel=cancel)
    seconds = _time.perf_counter() - start
    warp = np.clip(np.maximum.accumulate(np.asarray(res.warp(grid), dtype=float)), 0.0, 1.0)
    warp[0], warp[-1] = 0.0, 1.0
    return Alignment(method, grid, warp, feats, res, seconds)


def _method(method) -> BlendMethod:
    try:
        return BlendMethod(method)
    except ValueError:
        names = ", ".join(m.value for m in BlendMethod)
        raise InputError(f"unknown blend method {method!r}; choose one of {names}") from None


def srv_geodesic(c0: np.ndarray, c1: np.ndarray, t: float, s: np.ndarray | None = None
                 ) -> np.ndarray:
    """Point ``t`` of the SRV geodesic (eq. 9) between two curves sampled on one grid.

    Parameters
    ----------
    c0, c1 : (n, d) arrays
        Both curves at the same reference parameters ``s``.
    t : float
    s : (n,) array, optional
        Increasing grid from 0 to 1 (default: uniform).

    Returns
    -------
    (n, d) array
        ``Q⁻¹((1 − t) Q(ĉ0) + t Q(ĉ1))`` on the unit-length curves ĉ, scaled by the
        interpolated length and started at the interpolated first point; exactly ``c0`` at
        ``t = 0`` and ``c1`` at ``t = 1`` (the polylines' SRVs are piecewise constant).
    """
    n = len(c0)
    s = np.linspace(0.0, 1.0, n) if s is None else np.asarray(s, dtype=float)
    ds = np.diff(s)[:, None]
    d0, d1 = np.diff(c0, axis=0) / ds, np.diff(c1, axis=0) / ds
    len0 = float((np.linalg.norm(d0, axis=1, keepdims=True) * ds).sum())
    len1 = float((np.linalg.norm(d1, axis=1, keepdims=True) * ds).sum())

    def srv(v, length):
        if length <= 0:
            return np.zeros_like(v)
        v = v / length
        speed = np.linalg.norm(v, axis=1, keepdims=True)
        return np.where(speed > 0, v / np.sqrt(np.where(speed > 0, speed, 1.0)), 0.0)

    q = (1 - t) * srv(d0, len0) + t * srv(d1, len1)
    vel = np.linalg.norm(q, axis=1, keepdims=True) * q * ((1 - t) * len0 + t * len1)
    out = np.empty_like(c0)
    out[0] = (1 - t) * c0[0] + t * c1[0]
    out[1:] = out[0] + np.cumsum(vel * ds, axis=0)
    return out


def _blend_grid(alignment: Alignment, n_a: int, n_b: int) -> tuple[np.ndarray, np.ndarray]:
    """Grid s and φ(s) fine enough for both clips: every frame of A and, where φ is steep,
    every frame of B (``φ⁻¹`` of B's frame parameters), so no step of B is skipped."""
    g, w = alignment.grid, alignment.warp
    keep = np.concatenate([[True], np.diff(w) > 0])  # φ⁻¹ on the strictly increasing part
    pre_b = np.interp(np.linspace(0.0, 1.0, n_b), w[keep], g[keep])
    s = np.unique(np.concatenate([g, np.linspace(0.0, 1.0, n_a), pre_b]))
    s = s[np.concatenate([[True], np.diff(s) > 1e-9])]
    s[-1] = 1.0
    return s, np.interp(s, g, w)


def _sample(values: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(F, k) frame rows at reference parameters s (linear between frames) → (len(s), k)."""
    return _sample_at(values, np.linspace(0.0, 1.0, len(values)), s)


def _blend_skeleton(a: Skeleton, b: Skeleton, t: float) -> Skeleton:
    def mix(x, y):
        return None if x is None or y is None else (1 - t) * x + t * y

    return Skeleton(tuple(
        Joint(ja.name, ja.parent, mix(ja.offset, jb.offset), ja.channels,
              mix(ja.end_site, jb.end_site) if ja.end_site is not None else None)
        for ja, jb in zip(a.joints, b.joints, strict=True)))


def blend_motions(a: Motion, b: Motion, t: float = 0.5, method: BlendMethod | str = "features",
                  features="auto", *, alignment: Alignment | None = None, **align_kwargs
                  ) -> BlendResult:
    """Interpolate two motions at blend weight ``t`` (0 gives ``a``, 1 gives ``b``).

    Parameters
    ----------
    a, b : Motion
    t : float
        Blend weight in [0, 1].
    method : BlendMethod or str
        ``linear``, ``elastic``, ``reparam`` or ``features``.
    features : "auto", "T,T:T,T" or (times_a, times_b)
        Feature times (seconds) for the ``features`` method.
    alignment : Alignment, optional
        Reuse an alignment from :func:`align_motions` (e.g. while a slider moves t).
    **align_kwargs
        ``lam``, ``landmark_mode``, ``n_samples``, ``neighborhood``, ``cancel``.

    Returns
    -------
    BlendResult
    """
    if not (np.isfinite(t) and 0.0 <= t <= 1.0):
        raise InputError(f"blend weight t must be in [0, 1], got {t}")
    check_compatible(a, b)
    if alignment is None:
        alignment = align_motions(a, b, method, features, **align_kwargs)
    method = alignment.method
    ja, jb = to_joint_space(a), to_joint_space(b)
    s, phi = _blend_grid(alignment, a.n_frames, b.n_frames)
    ang_a = _sample(ja.angles, s)
    ang_b = _sample(_aligned_branch(ja, jb), phi)
    if method is BlendMethod.LINEAR:
        angles = (1 - t) * ang_a + t * ang_b
    else:
        angles = srv_geodesic(ang_a, ang_b, t, s)

    # durations interpolate: grid point s plays at tau(s); strictly increasing for resampling
    tau = (1 - t) * s * ja.duration + t * phi * jb.duration
    tau = np.maximum.accumulate(tau)
    tau_x = tau + 1e-9 * s  # strictly increasing copy for inverting τ
    # the interpolated frame time, nudged so the frames span exactly the blended duration
    nominal = (1 - t) * a.frame_time + t * b.frame_time
    n_steps = max(1, int(round(tau[-1] / nominal)))
    frame_time = tau[-1] / n_steps
    u = np.minimum(np.arange(n_steps + 1) * frame_time, tau[-1])
    s_out = np.interp(u, tau_x, s)
    angles_out = _sample_at(angles, s, s_out)
    trans = _blend_translations(a, b, ja, jb, s, phi, tau, t)
    trans_out = _sample_at(trans, s, s_out)
    skeleton = _blend_skeleton(a.skeleton, b.skeleton, t)
    motion = from_joint_space(skeleton, angles_out, trans_out, frame_time)
    return BlendResult(motion, float(t), alignment, tau)


def _sample_at(values: np.ndarray, grid: np.ndarray, s: np.ndarray) -> np.ndarray:
    return np.stack([np.interp(s, grid, values[:, j]) for j in range(values.shape[1])], axis=1) \
        if values.shape[1] else np.zeros((len(s), 0))


def _blend_translations(a: Motion, b: Motion, ja: JointSpaceCurve, jb: JointSpaceCurve,
                        s, phi, tau, t) -> np.ndarray:
    """Position channels on the grid: root horizontal by velocity, the rest interpolated."""
    pa = _sample(ja.translations, s)
    pb = _sample(jb.translations, phi)
    out = (1 - t) * pa + t * pb
    root = a.skeleton.joints[0]
    labels = [a.skeleton.channel_labels()[c] for c in ja.position_columns]
    for axis in ("Xposition", "Zposition"):  # Y is up in BVH: the horizontal plane is XZ
        if (root.name, axis) not in labels:
            continue
        col = labels.index((root.name, axis))
        va = _sample(np.gradient(ja.translations[:, col], a.frame_time)[:, None], s)[:, 0]
        vb = _sample(np.gradient(jb.translations[:, col], b.frame_time)[:, None], phi)[:, 0]
        v = (1 - t) * va + t * vb
        steps = 0.5 * (v[1:] + v[:-1]) * np.diff(tau)
        out[:, col] = out[0, col] + np.concatenate([[0.0], np.cumsum(steps)])
    return out
