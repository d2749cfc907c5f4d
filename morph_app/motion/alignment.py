"""Time alignment of two clips: identity, elastic (DP), landmarks, free ends and loops.

The clips are curves of joint rotations over time (:meth:`.pose.PoseTrack.
matching_features`: quaternion components, hemisphere-continuous, B put on A's side, the
root's heading left out), parametrized by time over duration (Remark 9). An alignment maps
A's reference parameter s to B's, φ(s), via ``morph_app.match(..., method="dp")``:

- ``linear`` and ``elastic``: φ = identity on normalized time;
- ``reparam``: the elastic (SRV) optimum;
- ``features``: the same with the feature times as landmarks (hard by default);
- ``free_ends``: the overlap of the two clips is searched first (B may start and end
  inside A or the other way round, with a minimum overlap), then matched elastically;
- ``cyclic``: both clips are loops; the closed-curve machinery of ``morph_app.match``
  (``Curve(closed=True)``, rotation off) finds φ and the phase offset at once.
"""

from __future__ import annotations

import time as _time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.errors import InputError
from .features import FeatureTimes, feature_times
from .methods import BlendMethod
from .pose import PoseTrack, align_to, pose_track
from .skeleton import Motion

__all__ = ["BlendMethod", "Alignment", "align_motions", "check_compatible",
           "parse_feature_spec", "resolve_features", "pair_by_alignment", "pair_in_order",
           "loop_frames",
           "MIN_OVERLAP"]

MIN_OVERLAP = 0.5  # free ends: the overlap covers at least half of the shorter clip


@dataclass(frozen=True, eq=False)
class Alignment:
    """A time alignment of clip B to clip A.

    Attributes
    ----------
    method : BlendMethod
    grid : (n,) array
        Reference parameters s of clip A (time / duration) where φ is sampled; they span
        A's part of the overlap (all of [0, 1] unless ``free_ends``).
    warp : (n,) array
        φ(s), B's reference parameters; nondecreasing. For ``cyclic`` alignments it is
        unwrapped (may pass 1; B's parameter is φ mod 1) and spans exactly one period.
    features : (FeatureTimes, FeatureTimes) or None
        Feature times used as landmarks (``features`` method).
    match : object or None
        The ``morph_app.match`` result, when a solver ran.
    seconds : float
        Solve time (0 for the identity alignments).
    cyclic : bool
    energy : float or None
        The matching functional at the optimum (elastic plus landmark terms), or the
        elastic energy of the identity warp for ``elastic``; None for ``linear``.
    frames : (int, int)
        Frame counts of A and B (as aligned: loops without a closing duplicate frame).
    frame_times : (float, float)
        Seconds per frame of A and B.
    """

    method: BlendMethod
    grid: np.ndarray
    warp: np.ndarray
    features: tuple[FeatureTimes, FeatureTimes] | None
    match: object | None
    seconds: float
    cyclic: bool = False
    energy: float | None = None
    frames: tuple[int, int] = (0, 0)
    frame_times: tuple[float, float] = (1.0, 1.0)

    def landmark_residuals(self) -> np.ndarray:
        """(n,) |φ(s0_i) − s1_i| at the feature landmarks (empty without features)."""
        if self.features is None:
            return np.zeros(0)
        fa, fb = self.features
        return np.abs(np.interp(fa.params, self.grid, self.warp) - fb.params)

    def _span(self, k: int) -> float:
        n = self.frames[k]
        return float(n if self.cyclic else max(n - 1, 1))

    def frames_a(self) -> np.ndarray:
        """(n,) the grid as fractional frame indices of A."""
        return self.grid * self._span(0)

    def frames_b(self) -> np.ndarray:
        """(n,) φ as fractional frame indices of B (unwrapped for loops)."""
        return self.warp * self._span(1)

    def b_frame_at(self, a_frames: np.ndarray) -> np.ndarray:
        """Fractional B frames aligned to the given A frames (inside the overlap)."""
        return np.interp(np.asarray(a_frames, float), self.frames_a(), self.frames_b())

    def as_dict(self) -> dict:
        """JSON-ready: the warp as frames of A against times (seconds) of B, and more."""
        fa, fb = self.frame_times
        out = {
            "method": self.method.value, "cyclic": self.cyclic, "energy": self.energy,
            "solve_seconds": self.seconds,
            "frame_times": {"a": fa, "b": fb}, "fps": {"a": 1.0 / fa, "b": 1.0 / fb},
            "warp": {"frames_a": self.frames_a().tolist(),
                     "times_b": (self.frames_b() * fb).tolist(),
                     "times_a": (self.frames_a() * fa).tolist()},
            "overlap": {"a_seconds": [float(self.frames_a()[0] * fa),
                                      float(self.frames_a()[-1] * fa)],
                        "b_seconds": [float(self.frames_b()[0] * fb),
                                      float(self.frames_b()[-1] * fb)]},
        }
        if self.features is not None:
            out["features"] = {"a_seconds": self.features[0].times.tolist(),
                               "b_seconds": self.features[1].times.tolist()}
        return out


def check_compatible(a: Motion, b: Motion) -> None:
    """``InputError`` saying how the two clips' skeletons differ, if they do (joint names
    are compared without namespace prefixes)."""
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


def _given_times(motion: Motion, times, which: str) -> FeatureTimes:
    t = np.asarray(times, dtype=float).reshape(-1)
    if len(t) == 0:
        raise InputError(f"no feature times for clip {which}")
    if np.any(~np.isfinite(t)) or np.any(t < 0) or np.any(t > motion.duration):
        raise InputError(f"feature times of clip {which} must lie in [0, {motion.duration:g}] s")
    if np.any(np.diff(t) <= 0):
        raise InputError(f"feature times of clip {which} must increase")
    return FeatureTimes(t, t / motion.duration)


def resolve_features(a: Motion, b: Motion, features="auto", count: int = 3, feet=None
                     ) -> tuple[FeatureTimes, FeatureTimes]:
    """Feature times of both clips: detected (``"auto"``) or given ``(times_a, times_b)``.

    Raises
    ------
    InputError
        Given times out of range or unpaired; or, for ``"auto"``, no features found in a
        clip (the caller may fall back, see :func:`align_motions`).
    """
    if isinstance(features, str):
        if features != "auto":
            features = parse_feature_spec(features)
        else:
            fa, fb = feature_times(a, count, feet=feet), feature_times(b, count, feet=feet)
            n = min(len(fa), len(fb))
            if n == 0:
                which = "A" if len(fa) == 0 else "B"
                raise InputError(f"no knee crossings found in clip {which}")
            return (FeatureTimes(fa.times[:n], fa.params[:n]),
                    FeatureTimes(fb.times[:n], fb.params[:n]))
    ta, tb = features
    fa, fb = _given_times(a, ta, "A"), _given_times(b, tb, "B")
    if len(fa) != len(fb):
        raise InputError(f"clip A has {len(fa)} feature times, clip B {len(fb)}: "
                         "they pair up one to one")
    return fa, fb


def pair_by_alignment(fa: FeatureTimes, fb: FeatureTimes, a_frames: np.ndarray,
                      b_frames: np.ndarray, frames: tuple[int, int]
                      ) -> tuple[FeatureTimes, FeatureTimes]:
    """Feature times of A and B paired by where an alignment puts them, not by index.

    Each of A's features is carried through the alignment (``a_frames`` → ``b_frames``,
    fractional frames, increasing) and paired with the nearest of B's that is later than
    the previous pair's and within half of B's typical feature spacing; features outside
    the aligned span, missing from one clip or extra in it drop out.

    Parameters
    ----------
    fa, fb : FeatureTimes
    a_frames, b_frames : (n,) arrays
        The alignment as fractional frames of A and of B.
    frames : (int, int)
        Frame counts of A and B (feature params are frame / (count − 1)).

    Returns
    -------
    (FeatureTimes, FeatureTimes)
        The paired features, equally many, in time order (possibly none).
    """
    na, nb = frames
    xa = np.asarray(fa.params, float) * (na - 1)
    xb = np.asarray(fb.params, float) * (nb - 1)
    gaps = np.diff(np.sort(xb))
    mapped_gaps = np.diff(np.interp(np.sort(xa), a_frames, b_frames))
    spacing = np.median(gaps) if len(gaps) else (
        np.median(mapped_gaps) if len(mapped_gaps) else 0.25 * (nb - 1))
    tol = 0.5 * float(spacing)
    inside = (xa >= a_frames[0] - 1e-9) & (xa <= a_frames[-1] + 1e-9)
    pred = np.interp(xa, a_frames, b_frames)
    pairs: list[tuple[int, int]] = []
    nxt = 0
    for i in np.flatnonzero(inside):
        if nxt >= len(xb):
            break
        d = np.abs(xb[nxt:] - pred[i])
        j = nxt + int(np.argmin(d))
        if d[j - nxt] < tol:
            pairs.append((int(i), j))
            nxt = j + 1
    ia = np.array([i for i, _ in pairs], dtype=int)
    ib = np.array([j for _, j in pairs], dtype=int)
    return (FeatureTimes(fa.times[ia], fa.params[ia]), FeatureTimes(fb.times[ib], fb.params[ib]))


def _method(method) -> BlendMethod:
    try:
        return BlendMethod(method)
    except ValueError:
        names = ", ".join(m.value for m in BlendMethod)
        raise InputError(f"unknown blend method {method!r}; choose one of {names}") from None


def loop_frames(track: PoseTrack, tol_deg: float = 1.0) -> int:
    """Frames of one period of a loop: all, or all but the last when it repeats the first
    (exporters write loops both ways)."""
    from .rotations import quat_angle

    d = np.rad2deg(quat_angle(track.rotations[0], track.rotations[-1])).max()
    return track.n_frames - 1 if d <= tol_deg and track.n_frames > 2 else track.n_frames


def _features_pair(ta: PoseTrack, tb: PoseTrack) -> tuple[np.ndarray, np.ndarray]:
    fa = ta.matching_features()
    qb = tb.with_tilt()
    fb = align_to(qb, ta.with_tilt()).reshape(len(qb), -1)
    return fa, fb


@dataclass(frozen=True)
class _Window:
    """An overlap: A's frames ``a0``–``a1`` show B's ``b0``–``b1`` (fractional)."""

    a0: float
    a1: float
    b0: float
    b1: float
    cost: float = np.inf


def _window(fa: np.ndarray, fb: np.ndarray, r: float, lag: float, span_min: float,
            stride: int = 1) -> _Window | None:
    """Mean squared pose distance when B frame = r·(A frame − lag), over the overlap."""
    na, nb = len(fa), len(fb)
    a0, a1 = max(0.0, lag), min(na - 1.0, lag + (nb - 1) / r)
    if a1 - a0 < max(span_min, 2.0):
        return None
    ia = np.arange(np.ceil(a0), np.floor(a1) + 1, stride).astype(int)
    jb = np.clip(r * (ia - lag), 0.0, nb - 1.0)
    j0 = np.minimum(np.floor(jb).astype(int), nb - 2)
    w = (jb - j0)[:, None]
    sampled = (1 - w) * fb[j0] + w * fb[j0 + 1]
    cost = float(np.mean(np.sum((fa[ia] - sampled) ** 2, axis=1)))
    return _Window(a0, a1, r * (a0 - lag), r * (a1 - lag), cost)


OVERLAP_CANDIDATES = 5  # coarse optima refined frame by frame


def _overlap(fa: np.ndarray, fb: np.ndarray, rate_ab: float, min_overlap: float) -> _Window:
    """Best overlap for free ends, in fractional frames.

    Searches B frame = r·(A frame − lag) over speed ratios r within 25 % of the clips'
    nominal rate and over *every* lag at frame resolution, keeping overlaps of at least
    ``min_overlap`` of the shorter clip, for the least mean squared pose distance. On long
    clips the distance of each lag is first read on every ``step``-th frame of the overlap
    (about 150 frames each), then the best ``OVERLAP_CANDIDATES`` lags (local optima at
    least a step apart: on a repetitive motion the true window is one of several near
    ties) are refined on every frame, lag and nearby rate.
    """
    na, nb = len(fa), len(fb)
    span_min = min_overlap * min(na - 1, (nb - 1) / rate_ab)
    step = max(1, int(np.ceil(max(na, nb) / 150)))
    best = _Window(0.0, na - 1.0, 0.0, nb - 1.0)
    found: list[tuple[float, float, float]] = []  # (cost, rate, lag)
    rates = rate_ab * np.geomspace(1 / 1.25, 1.25, 7)
    for r in rates:
        for lag in np.arange(np.ceil(-(nb - 1) / r), na, 1.0):
            win = _window(fa, fb, r, lag, span_min, step)
            if win is not None:
                found.append((win.cost, r, lag))
                if step == 1 and win.cost < best.cost:
                    best = win
    if step == 1 or not found:
        return best
    found.sort()
    picked: list[tuple[float, float]] = []
    for _, r, lag in found:
        if all(abs(lag - pl) > step or abs(np.log(r / pr)) > 0.05 for pr, pl in picked):
            picked.append((r, lag))
            if len(picked) == OVERLAP_CANDIDATES:
                break
    for r0, lag0 in picked:
        for r in r0 * np.geomspace(1 / 1.04, 1.04, 5):
            for lag in np.arange(lag0 - step, lag0 + step + 1e-9, 1.0):
                win = _window(fa, fb, r, lag, span_min)
                if win is not None and win.cost < best.cost:
                    best = win
    return best


def align_motions(a: Motion, b: Motion, method: BlendMethod | str = "features",
                  features="auto", *, lam: float = 10.0, landmark_mode: str = "hard",
                  n_samples: int | None = None, neighborhood: int = 7, cancel=None,
                  feet=None, free_ends: bool = False, min_overlap: float = MIN_OVERLAP,
                  cyclic: bool = False, pair_by_time: bool = False) -> Alignment:
    """Time alignment φ of clip B to clip A for ``method``.

    Parameters
    ----------
    a, b : Motion
        Same skeleton (names without namespaces, hierarchy, channels); offsets may differ.
    method : BlendMethod or str
    features : "auto", "T,T:T,T" or (times_a, times_b)
        Feature times in seconds for the ``features`` method. ``"auto"``: every knee
        crossing of each clip, paired in order (:func:`pair_in_order`: a crossing one clip
        missed pairs with nothing, with a warning, and never shifts the later pairs) or,
        with ``free_ends``, by their place across the overlap found
        (:func:`pair_by_alignment`). When none can be detected or paired, the alignment
        falls back to
        ``reparam`` with a warning; when the pairs admit no warp within the neighbourhood,
        the last are dropped until one does, with a warning. Given times are honoured or
        refused (``InputError``), never dropped, unless ``pair_by_time``.
    pair_by_time : bool
        Given feature times of the two clips need not be equally many: they are paired
        as the detected ones are (the app's fallback for edited times).
    lam, landmark_mode
        Landmark weight and mode for ``morph_app.match`` (``"hard"`` forces φ through the
        landmarks; ``"soft"`` weighs them with ``lam``).
    n_samples : int, optional
        Solver grid; by default one sample per frame for clips up to 240 frames, and for
        longer takes a grid that follows the motion (:func:`solver_samples`). Bounds are
        those of ``SolveOptions``.
    neighborhood : int
        Largest DP step (slopes up to it are reachable; ``SolveOptions`` bounds it).
    cancel : threading.Event, optional
    feet : (left, right) or "LEFT,RIGHT", optional
        Ankle joints for feature detection on rigs whose feet are not recognised.
    free_ends : bool
        Let the alignment start and end inside the other clip (partial overlap).
    min_overlap : float
        With ``free_ends``: the least overlap, as a fraction of the shorter clip.
    cyclic : bool
        Both clips are loops: align them as closed curves (phase found too).

    Returns
    -------
    Alignment
    """
    method = _method(method)
    check_compatible(a, b)
    if free_ends and cyclic:
        raise InputError("free ends and cyclic alignment exclude each other")
    if not 0.05 <= float(min_overlap) <= 1.0:
        raise InputError(f"the minimum overlap must be in [0.05, 1], got {min_overlap}")
    if feet is not None:
        from .rig import find_legs

        find_legs(a.skeleton, feet)  # named feet that are not there: the user hears it
    from .rig import common_carrier

    carrier = common_carrier(a, b, feet)
    ta, tb = pose_track(a, carrier), pose_track(b, carrier)
    if min(ta.n_frames, tb.n_frames) < 2:
        raise InputError("both clips need at least 2 frames")
    fa, fb = _features_pair(ta, tb)
    na, nb = ta.n_frames, tb.n_frames
    if cyclic:
        na, nb = loop_frames(ta), loop_frames(tb)
        fa, fb = fa[:na], fb[:nb]
    info: dict[str, Any] = dict(cyclic=cyclic, frames=(na, nb),
                                frame_times=(a.frame_time, b.frame_time))
    n = solver_samples(a, b, (na, nb), n_samples, feet)

    if method in (BlendMethod.LINEAR, BlendMethod.ELASTIC):
        # no reparametrization: φ is affine (the identity on normalized time, or on the
        # overlap that free ends found)
        start = _time.perf_counter()
        win = _Window(0.0, na - 1.0, 0.0, nb - 1.0)
        if free_ends and method is BlendMethod.ELASTIC:
            win = _overlap(fa, fb, a.frame_time / b.frame_time, min_overlap)
        g = np.linspace(0.0, 1.0, n)
        grid = (win.a0 + g * (win.a1 - win.a0)) / _span(na, cyclic)
        warp = (win.b0 + g * (win.b1 - win.b0)) / _span(nb, cyclic)
        if cyclic:
            grid, warp = g, g.copy()
        energy = None
        if method is BlendMethod.ELASTIC:
            energy = _identity_energy(_window_curve(fa, win.a0, win.a1, n),
                                      _window_curve(fb, win.b0, win.b1, n), cyclic) \
                if not cyclic else _identity_energy(fa, fb, cyclic)
        return Alignment(method, grid, warp, None, None, _time.perf_counter() - start,
                         energy=energy, **info)

    import morph_app as ma  # the solver; imported here so reading BVH stays light

    start = _time.perf_counter()  # the overlap search and the pairing pass count too
    window = _Window(0.0, na - 1.0, 0.0, nb - 1.0)
    if free_ends:
        rate = a.frame_time / b.frame_time  # B frames per A frame at equal speed
        window = _overlap(fa, fb, rate, min_overlap)

    feats = None
    landmarks: list[tuple[float, float]] = []
    if method is BlendMethod.FEATURES:
        every = _auto(features) and not cyclic  # every crossing, paired below
        try:
            if every:
                feats = (feature_times(a, None, feet=feet), feature_times(b, None, feet=feet))
                if not (len(feats[0]) and len(feats[1])):
                    which = "A" if not len(feats[0]) else "B"
                    raise InputError(f"no knee crossings found in clip {which}")
            elif pair_by_time and not _auto(features):
                spec = parse_feature_spec(features) if isinstance(features, str) else features
                feats = (_given_times(a, spec[0], "A"), _given_times(b, spec[1], "B"))
            else:
                feats = resolve_features(a, b, features, feet=feet)
        except InputError as exc:
            if not _auto(features):
                raise
            warnings.warn(f"{exc}; aligning without features (reparam)", stacklevel=2)
            feats = None
        if feats is not None and (every or pair_by_time) and not cyclic:
            feats = _pair_features(feats, window if free_ends else None, (na, nb),
                                   "detected" if every else "given")
        if feats is not None:
            landmarks = [(float(s0), float(s1)) for s0, s1 in
                         zip(feats[0].params, feats[1].params, strict=True)]

    if cyclic and feats is not None:  # a loop's parameter is time over its period
        landmarks = [(float(x) % 1.0, float(y) % 1.0) for x, y in zip(
            feats[0].times / (na * a.frame_time), feats[1].times / (nb * b.frame_time),
            strict=True)]
    marks = list(enumerate(landmarks))  # (feature index, landmark): dropping one drops both
    if free_ends:
        marks = _landmarks_in_window(landmarks, window, na, nb)

    def solve(lms):
        if cyclic:
            return _match_cyclic(ma, fa, fb, lms, lam, landmark_mode, n, neighborhood, cancel)
        return _match_window(ma, fa, fb, window, na, nb, lms, lam, landmark_mode, n,
                             neighborhood, cancel)

    (grid, warp, res), kept = _match_dropping(solve, marks,
                                              droppable=_auto(features) or pair_by_time)
    if kept < len(marks):
        assert feats is not None  # the marks are the features' landmarks
        feats = _kept_features(feats, [i for i, _ in marks[:kept]], len(marks), neighborhood)
    seconds = _time.perf_counter() - start
    energy = float(getattr(res, "energy", np.nan))
    return Alignment(method, grid, warp, feats, res, seconds, energy=energy, **info)


GAP_RATIO = 1.5  # a spacing this many times a clip's usual one has a crossing missing


def _usual_spacing(times: np.ndarray) -> float | None:
    """A clip's usual time between features (lower quartile), None under three features."""
    return float(np.percentile(np.diff(times), 25)) if len(times) >= 3 else None


def _with_gaps(times: np.ndarray, usual: float | None) -> np.ndarray:
    """One clip's feature times with NaN where one is missing: a spacing of about k times
    ``usual`` has k − 1 features missing."""
    times = np.asarray(times, float)
    if usual is None or usual <= 0 or len(times) < 2:
        return times
    out = [times[0]]
    for gap, nxt in zip(np.diff(times), times[1:], strict=True):
        if gap > GAP_RATIO * usual:
            out.extend([np.nan] * (int(round(gap / usual)) - 1))
        out.append(nxt)
    return np.asarray(out, float)


def pair_in_order(fa: FeatureTimes, fb: FeatureTimes) -> tuple[FeatureTimes, FeatureTimes]:
    """Feature times of two clips that start at the same instant of the motion, paired in
    order — the k-th step with the k-th — except that a step one clip missed (a spacing
    about twice its usual one, or the other clip's when it has fewer than three) pairs
    with nothing, so it does not shift the later pairs; extra steps at the end of the
    longer clip drop out."""
    ua, ub = _usual_spacing(fa.times), _usual_spacing(fb.times)
    ga = _with_gaps(fa.times, ua if ua is not None else ub)
    gb = _with_gaps(fb.times, ub if ub is not None else ua)
    m = min(len(ga), len(gb))
    ok = np.isfinite(ga[:m]) & np.isfinite(gb[:m])
    ia = np.searchsorted(fa.times, ga[:m][ok])
    ib = np.searchsorted(fb.times, gb[:m][ok])
    return (FeatureTimes(fa.times[ia], fa.params[ia]), FeatureTimes(fb.times[ib], fb.params[ib]))


def _pair_features(feats, window: _Window | None, frames: tuple[int, int], which: str):
    """Pairs of feature times (in order, or by time across the free-ends overlap), with a
    warning when some inside the aligned span drop out; None if none pair."""
    na, nb = frames
    fa, fb = feats
    if window is None:
        paired = pair_in_order(fa, fb)
        expect = min(len(fa), len(fb))
    else:
        ends_a = np.array([window.a0, window.a1])
        ends_b = np.array([window.b0, window.b1])
        paired = pair_by_alignment(fa, fb, ends_a, ends_b, frames)
        xa, xb = fa.params * (na - 1), fb.params * (nb - 1)
        expect = min(int(np.sum((xa >= window.a0) & (xa <= window.a1))),
                     int(np.sum((xb >= window.b0) & (xb <= window.b1))))
    if not len(paired[0]):
        warnings.warn(f"the {which} feature times of the two clips ({len(fa)} and {len(fb)}) "
                      "pair with none of each other; aligning without features (reparam)",
                      stacklevel=3)
        return None
    if len(paired[0]) < expect or (which == "given" and len(fa) != len(fb)):
        warnings.warn(f"clip A has {len(fa)} {which} feature times, clip B {len(fb)}: "
                      f"using {len(paired[0])} pairs, in order (a step one clip lacks "
                      "pairs with nothing)", stacklevel=3)
    return paired


SAMPLES_PER_STRIDE = 32     # the default grid: this many samples per step of the motion
SHORT_TAKE = 240            # clips up to this many frames are solved frame by frame
MAX_DEFAULT_SAMPLES = 2400  # the default grid's cap (DP: ~n² · neighbourhood² work)
MIN_SAMPLES_PER_STRIDE = 8  # a coarser grid than this misses steps: a warning says so


def _stride_frames(m: Motion, feet) -> float | None:
    """Frames per step of ``m`` (the median time between knee crossings), None without."""
    crossings = feature_times(m, None, feet=feet).times
    return float(np.median(np.diff(crossings))) / m.frame_time if len(crossings) >= 2 \
        else None


def solver_samples(a: Motion, b: Motion, frames: tuple[int, int], n_samples: int | None,
                   feet=None) -> int:
    """The solver grid of an alignment: given, or following the content of the clips.

    Clips of up to ``SHORT_TAKE`` frames get one sample per frame. A longer take gets
    ``SAMPLES_PER_STRIDE`` samples per step (knee crossings; one per frame up to
    ``MAX_DEFAULT_SAMPLES`` where none are found), at most one per frame, so a 10 000-frame
    take is not read on a grid of one sample per 40 frames against a 66-frame stride. A
    grid with fewer than ``MIN_SAMPLES_PER_STRIDE`` samples per step (given, or at the
    cap) is a one-line warning.
    """
    from ..core.options import BOUNDS

    lo = BOUNDS["n_samples"][0]
    longest = max(frames)
    strides = [(f / st) for m, f in zip((a, b), frames, strict=True)
               if f > SHORT_TAKE and (st := _stride_frames(m, feet)) is not None]
    steps = max(strides, default=0.0)  # steps in the clip with the most of them
    if n_samples is None:
        if longest <= SHORT_TAKE:
            return max(lo, longest)
        want = int(np.ceil(steps * SAMPLES_PER_STRIDE)) if steps else longest
        n_samples = int(np.clip(want, SHORT_TAKE, min(longest, MAX_DEFAULT_SAMPLES)))
    if steps and n_samples < MIN_SAMPLES_PER_STRIDE * steps:
        warnings.warn(f"the solver grid of {n_samples} samples is coarse for this motion: "
                      f"{n_samples / steps:.1f} samples per step over {steps:.0f} steps "
                      f"(at least {MIN_SAMPLES_PER_STRIDE}: --samples "
                      f"{int(np.ceil(MIN_SAMPLES_PER_STRIDE * steps))})", stacklevel=3)
    return n_samples


def _span(n: int, cyclic: bool) -> float:
    return float(n if cyclic else n - 1)


def _identity_energy(fa: np.ndarray, fb: np.ndarray, cyclic: bool) -> float:
    """Elastic (SRV) energy of the identity warp, as ``morph_app.core.energy`` defines it."""
    from ..core.curve import Curve
    from ..core.energy import evaluate_energy
    from ..core.sampling import matching_grid, sample_for_matching
    from ..core.warp import Warp

    grid = matching_grid(min(max(len(fa), len(fb)), 240), cyclic)
    src = sample_for_matching(Curve(fa, closed=cyclic), grid)
    tgt = sample_for_matching(Curve(fb, closed=cyclic), grid)
    return float(evaluate_energy(src, tgt, Warp.identity(closed=cyclic)).total)


def _landmarks_in_window(landmarks, window: _Window, na, nb):
    """``(index, landmark)`` of the landmarks inside the window, in its parameters."""
    a0, a1, b0, b1 = window.a0, window.a1, window.b0, window.b1
    out = []
    for i, (s0, s1) in enumerate(landmarks):
        x, y = s0 * (na - 1), s1 * (nb - 1)
        if a0 <= x <= a1 and b0 <= y <= b1:
            out.append((i, ((x - a0) / (a1 - a0), (y - b0) / (b1 - b0))))
    return out


def _match_dropping(solve, marks, droppable: bool):
    """``(solve(landmarks), kept)``: all the landmarks of ``marks`` ((index, landmark)
    pairs), or — when they admit no warp and may be dropped — the first ``kept``.

    Detected features of clips with different numbers of steps can ask for slopes the DP
    does not reach; the first pairs are the surest (both clips start there). Without
    landmarks a warp always exists, so any other error still reaches the caller.
    """
    kept = len(marks)
    while True:
        try:
            return solve([lm for _, lm in marks[:kept]]), kept
        except InputError:
            if not (droppable and kept > 0):
                raise
            kept -= 1


def _auto(features) -> bool:
    return isinstance(features, str) and features == "auto"


def _kept_features(feats: tuple[FeatureTimes, FeatureTimes], kept: list[int], tried: int,
                   neighborhood: int) -> tuple[FeatureTimes, FeatureTimes] | None:
    """The feature pairs still used after the last ones were dropped, with one warning."""
    msg = (f"the detected features of the two clips admit no warp with slopes up to the "
           f"neighbourhood ({neighborhood})")
    if not kept:
        warnings.warn(f"{msg}; aligning without features (reparam)", stacklevel=3)
        return None
    warnings.warn(f"{msg}; aligning on the first {len(kept)} of {tried}", stacklevel=3)
    idx = np.asarray(kept)
    fa, fb = feats
    return (FeatureTimes(fa.times[idx], fa.params[idx]),
            FeatureTimes(fb.times[idx], fb.params[idx]))


def _window_curve(f: np.ndarray, lo: float, hi: float, m: int) -> np.ndarray:
    x = np.linspace(lo, hi, m)
    idx = np.arange(len(f))
    return np.stack([np.interp(x, idx, f[:, c]) for c in range(f.shape[1])], axis=1)


def _match_window(ma, fa, fb, window, na, nb, landmarks, lam, mode, n, neighborhood,
                  cancel):
    a0, a1, b0, b1 = window.a0, window.a1, window.b0, window.b1
    ma_n = max(int(round(a1 - a0)) + 1, 2)
    mb_n = max(int(round(b1 - b0)) + 1, 2)
    ca = ma.Curve(_window_curve(fa, a0, a1, ma_n), closed=False)
    cb = ma.Curve(_window_curve(fb, b0, b1, mb_n), closed=False)
    res = ma.match(ca, cb, landmarks=landmarks, lam=lam if landmarks else 0.0, method="dp",
                   landmark_mode=mode if landmarks else "soft", n_samples=n,
                   neighborhood=neighborhood, cancel=cancel)
    g = np.linspace(0.0, 1.0, n)
    w = np.clip(np.maximum.accumulate(np.asarray(res.warp(g), dtype=float)), 0.0, 1.0)
    w[0], w[-1] = 0.0, 1.0
    grid = (a0 + g * (a1 - a0)) / (na - 1)
    warp = (b0 + w * (b1 - b0)) / (nb - 1)
    return grid, warp, res


def _match_cyclic(ma, fa, fb, landmarks, lam, mode, n, neighborhood, cancel):
    ca = ma.Curve(fa, closed=True)
    cb = ma.Curve(fb, closed=True)
    res = ma.match(ca, cb, landmarks=landmarks, lam=lam if landmarks else 0.0, method="dp",
                   landmark_mode=mode if landmarks else "soft", n_samples=n,
                   neighborhood=neighborhood, rotation=False, cancel=cancel)
    grid = np.linspace(0.0, 1.0, n)
    warp = np.maximum.accumulate(np.asarray(res.warp(grid), dtype=float))
    warp[-1] = warp[0] + 1.0  # one full period of B against one of A
    return grid, warp, res
