"""Keyframe chains: one morph through three or more keys with one correspondence.

``match_chain([A, B, C, ...])`` matches each consecutive pair (A with B, B with C, ...) and
composes their warps: with ``φ_k`` the warp of pair ``k`` (``key_{k+1} ∘ φ_k ≈ key_k``), the
material point ``s`` of the first key sits at ``Φ_k(s) = φ_{k-1}(… φ_0(s))`` on key ``k``.
Every frame samples the same material points ``s``, so point ``i`` of every frame is the same
point of the drawing from the first key to the last (a mark painted on A travels through B
and C). Between keys ``k`` and ``k + 1`` the frames follow the elastic geodesic of that pair
(the one :meth:`MatchResult.path` draws), resampled at the composed correspondence; at its
key time a frame is that key, sampled at ``Φ_k(s)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import InputError, InternalError
from .geodesic import OpenGeodesic
from .match import match
from .options import SolveOptions, resolve_options
from .problem import MatchResult, as_curve, check_times
from .warp import Warp

__all__ = ["ChainMatch", "match_chain"]


@dataclass(frozen=True)
class _KeyStep:
    """How a parameter of key ``k`` moves to key ``k + 1``: the pair's warp, then back to the
    next key's own parameter when its reversed traversal won."""

    warp: Warp
    reversed: bool
    closed: bool

    def __call__(self, s: np.ndarray) -> np.ndarray:
        out = self.warp(s)
        if self.closed:
            out = np.mod(out, 1.0)
            return np.mod(1.0 - out, 1.0) if self.reversed else out
        return 1.0 - out if self.reversed else out


class _Resampled:
    """A key seen through the chain's correspondence: ``sample(s)`` is the key at ``Φ_k(s)``
    for the chain's material grid ``s`` (what the geodesics sample, nothing else)."""

    def __init__(self, curve, grid: np.ndarray, params: np.ndarray):
        self._curve = curve
        self._grid = grid
        self._params = params

    def sample(self, s) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        n = len(self._grid)
        # the geodesics sample the grid, a closed one with its closing point 1 ≡ 0 appended
        closing = self._curve.closed and len(s) == n + 1 and s[-1] == 1.0
        if not np.array_equal(s[:n], self._grid) or len(s) != n + closing:
            raise InternalError("a chain's key is sampled off the chain's material grid")
        params = np.append(self._params, self._params[0]) if closing else self._params
        return self._curve.sample(params)


@dataclass
class ChainMatch:
    """What :func:`match_chain` returns.

    Attributes
    ----------
    keys : list of Curve
        The keys in chain order.
    key_times : (m,) array
        Path time of each key: 0 for the first, 1 for the last, strictly increasing.
    matches : list of MatchResult
        The match of each consecutive pair (``matches[k]``: key ``k`` to key ``k + 1``).
    frame_params : (n,) array
        The material grid: parameters of the first key sampled by every frame.
    key_params : list of (n,) arrays
        ``key_params[k]``: the parameter on key ``k`` of each material point
        (``Φ_k(frame_params)``; the first is ``frame_params``).
    energy : float
        Sum of the pairs' energies.
    """

    keys: list
    key_times: np.ndarray
    matches: list
    frame_params: np.ndarray
    key_params: list
    energy: float
    _geodesics: list = field(default_factory=list, repr=False)

    def path(self, n_frames: int = 20) -> np.ndarray:
        """``(n_frames, n, d)`` frames evenly spaced in time from the first key to the last."""
        n_frames = int(n_frames)
        if n_frames < 2:
            raise InputError(f"a path needs at least 2 frames, got {n_frames}")
        return self.path_at(np.linspace(0.0, 1.0, n_frames))

    def path_at(self, times) -> np.ndarray:
        """Frames at chain times ``times`` in [0, 1].

        Parameters
        ----------
        times : (K,) array_like
            Any order, repeats allowed; at ``key_times[k]`` the frame is key ``k``.

        Returns
        -------
        (K, n, d) array
            Row ``i`` of every frame is the same material point.
        """
        taus = check_times(times)
        n_keys = len(self.keys)
        out = np.empty((len(taus), len(self.frame_params), self.keys[0].dim))
        segment = np.clip(np.searchsorted(self.key_times, taus, side="right") - 1,
                          0, n_keys - 2)
        for k in np.unique(segment).tolist():
            rows = np.flatnonzero(segment == k)
            t0, t1 = self.key_times[k], self.key_times[k + 1]
            out[rows] = self._geodesics[k].frames_at((taus[rows] - t0) / (t1 - t0))
        for k, t in enumerate(self.key_times.tolist()):  # each key exactly at its time
            at = taus == t
            if at.any():
                out[at] = self.key_frame(k)
        return out

    def key_frame(self, k: int) -> np.ndarray:
        """``(n, d)``: key ``k`` at the material points (the frame at ``key_times[k]``)."""
        return self.keys[k].sample(self.key_params[k])

    def as_dict(self) -> dict:
        """JSON-ready summary: key times, energies and each pair's summary."""
        return {"key_times": self.key_times.tolist(), "energy": self.energy,
                "matches": [m.as_dict() for m in self.matches]}


def match_chain(keys, landmarks=None, *, key_times=None, options: SolveOptions | None = None,
                cancel=None, **settings) -> ChainMatch:
    """Morph through ``keys`` in order with one correspondence (see the module docstring).

    Parameters
    ----------
    keys : sequence of Curve or (N, d) array_like
        Two or more keys, all open or all closed, of one dimension.
    landmarks : sequence of (L, 2) array_like or None, optional
        One entry per consecutive pair (``len(keys) - 1``): the landmarks of key ``k`` to
        key ``k + 1`` in those keys' own parameters, or None.
    key_times : (m,) array_like, optional
        Time of each key, strictly increasing from 0 to 1; default evenly spaced.
    options : SolveOptions, optional
        Settings of every pair's match; or give them as keywords (``lam``, ``n_samples``,
        ...), as for :func:`~morph_app.core.match.match`.
    cancel : object with ``is_set()``, optional

    Returns
    -------
    ChainMatch

    Examples
    --------
    >>> import numpy as np, morph_app as ma
    >>> t = np.linspace(0, 1, 50)
    >>> keys = [np.c_[t, a * np.sin(np.pi * t)] for a in (0.2, 0.6, 0.1)]
    >>> chain = ma.match_chain(keys, n_samples=50)
    >>> frames = chain.path_at(chain.key_times)
    >>> bool(np.allclose(frames[1], chain.keys[1].sample(chain.key_params[1])))
    True
    """
    if isinstance(keys, np.ndarray) or not hasattr(keys, "__len__"):
        raise InputError(f"keys must be a sequence of curves (a list), got {type(keys).__name__}")
    if len(keys) < 2:
        raise InputError(f"a chain needs at least 2 keys, got {len(keys)}")
    curves = [as_curve(c, f"key {k}") for k, c in enumerate(keys)]
    options = resolve_options(options, settings)
    times = _key_times(key_times, len(curves))
    per_pair = _pair_landmarks(landmarks, len(curves))

    matches: list[MatchResult] = [
        match(curves[k], curves[k + 1], per_pair[k], options=options, cancel=cancel)
        for k in range(len(curves) - 1)]
    grid = np.asarray(matches[0].frame_params, dtype=float)
    key_params = [grid]
    for m in matches:
        step = _KeyStep(m.warp, m.reversed, m.closed)
        key_params.append(step(key_params[-1]))
    geodesics = [_segment_geodesic(curves[k], curves[k + 1], key_params[k], key_params[k + 1],
                                   matches[k], grid, cancel)
                 for k in range(len(matches))]
    return ChainMatch(keys=curves, key_times=times, matches=matches, frame_params=grid,
                      key_params=key_params, energy=float(sum(m.energy for m in matches)),
                      _geodesics=geodesics)


def _segment_geodesic(a, b, params_a, params_b, result: MatchResult, grid, cancel):
    """The geodesic of pair ``(a, b)`` sampled at the chain's correspondence (identity warp
    between the two resampled keys, the pair's rotation)."""
    src, tgt = _Resampled(a, grid, params_a), _Resampled(b, grid, params_b)
    if not result.closed:
        return OpenGeodesic(src, tgt, Warp.identity(), result.rotation, grid)
    from .closed.geodesic import ClosedGeodesic

    # the resampled target is known on the material grid only (its closing node included)
    return ClosedGeodesic(src, tgt, Warp.identity(closed=True), result.rotation, grid,
                          target_params=np.append(grid, 1.0), cancel=cancel)


def _key_times(key_times, n_keys: int) -> np.ndarray:
    if key_times is None:
        return np.linspace(0.0, 1.0, n_keys)
    times = check_times(key_times)
    if len(times) != n_keys:
        raise InputError(f"{len(times)} key times given for {n_keys} keys")
    if times[0] != 0.0 or times[-1] != 1.0 or np.any(np.diff(times) <= 0):
        raise InputError("key times must increase strictly from 0 (the first key) to 1 "
                         "(the last)")
    return times


def _pair_landmarks(landmarks, n_keys: int) -> list:
    if landmarks is None:
        return [None] * (n_keys - 1)
    if isinstance(landmarks, np.ndarray) or not hasattr(landmarks, "__len__"):
        raise InputError("chain landmarks must be a list with one entry (or None) per "
                         "consecutive pair of keys")
    if len(landmarks) != n_keys - 1:
        raise InputError(f"chain landmarks need one entry per consecutive pair of keys "
                         f"({n_keys - 1}), got {len(landmarks)}")
    return list(landmarks)
