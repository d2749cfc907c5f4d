"""Keyframe chains of shapes with several parts: B -> 8 -> O, an icon through its poses.

``match_shape_chain([key_0, key_1, ...])`` pairs the parts of each consecutive pair of keys
(:func:`~morph_app.core.parts.match_shapes`) and follows each part through the chain as a
*track*: a part that pairs on continues its track, a vanishing part ends it, an appearing
part starts one. Along a track the correspondence is composed as in
:func:`~morph_app.core.chain.match_chain` (point ``i`` of a track is the same material point
in every frame where the track is drawn); every key is passed exactly at its time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .chain import _key_times, _KeyStep, _segment_geodesic
from .curve import uniform_params
from .errors import InputError
from .options import SolveOptions, resolve_options
from .parts import ShapeMatch, _as_parts, match_shapes
from .problem import check_times

__all__ = ["ShapeChain", "match_shape_chain"]


@dataclass
class ShapeChain:
    """What :func:`match_shape_chain` returns.

    Attributes
    ----------
    keys : list of list of Curve
        The parts of each key.
    key_times : (m,) array
        Time of each key, 0 for the first and 1 for the last.
    matches : list of ShapeMatch
        The pairing and matches of each consecutive pair of keys.
    tracks : list of list of (int or None)
        ``tracks[r][k]``: the part of key ``k`` on track ``r`` (None where the track is
        not in that key). Tracks come in order of their first key, then of their part.
    track_closed : list of bool
        Whether each track's parts are closed.
    energy : float
        Sum of the consecutive pairs' energies.
    key_params : list of list of ((n,) array or None)
        ``key_params[r][k]``: the parameter on its part of key ``k`` of each material point
        of track ``r`` (the composed warps; the track's first part is sampled uniformly).
        None where the track is not in key ``k``.
    """

    keys: list
    key_times: np.ndarray
    matches: list
    tracks: list
    track_closed: list
    energy: float
    key_params: list = field(default_factory=list, repr=False)
    _geodesics: dict = field(default_factory=dict, repr=False)   # (track, segment) -> geodesic

    def path(self, n_frames: int = 20) -> list:
        """``n_frames`` frames evenly spaced in time (see :meth:`path_at`)."""
        n_frames = int(n_frames)
        if n_frames < 2:
            raise InputError(f"a path needs at least 2 frames, got {n_frames}")
        return self.path_at(np.linspace(0.0, 1.0, n_frames))

    def path_at(self, times) -> list:
        """Frames at chain times ``times`` in [0, 1].

        Returns
        -------
        list of lists
            Per time, one entry per track: an ``(n, d)`` array, or None where the track is
            in neither key of that stretch of the chain (a part born later or gone).
        """
        taus = check_times(times)
        segment = np.clip(np.searchsorted(self.key_times, taus, side="right") - 1,
                          0, len(self.keys) - 2)
        out = []
        for tau, k in zip(taus.tolist(), segment.tolist(), strict=True):
            if tau in self.key_times:
                out.append(self.key_frame(int(np.flatnonzero(self.key_times == tau)[0])))
                continue
            u = (tau - self.key_times[k]) / (self.key_times[k + 1] - self.key_times[k])
            out.append([self._track_at(r, k, u) for r in range(len(self.tracks))])
        return out

    def key_frame(self, k: int) -> list:
        """Key ``k`` as a frame: each track's part at its material points (None if absent)."""
        return [None if track[k] is None else self._point(r, k) for r, track in
                enumerate(self.tracks)]

    def as_dict(self) -> dict:
        """JSON-ready summary: key times, tracks, energies and each pairing's summary."""
        return {"key_times": self.key_times.tolist(), "tracks": self.tracks,
                "energy": self.energy, "matches": [m.as_dict() for m in self.matches]}

    def _point(self, r: int, k: int) -> np.ndarray:
        return self.keys[k][self.tracks[r][k]].sample(self.key_params[r][k])

    def _track_at(self, r: int, k: int, u: float):
        here, there = self.tracks[r][k], self.tracks[r][k + 1]
        if here is not None and there is not None:
            return self._geodesics[(r, k)].frames_at(np.array([u]))[0]
        if here is None and there is None:
            return None
        # vanishing: full size at u = 0, a point at its centroid at 1; appearing: reverse
        key, grow = (k, 1.0 - u) if there is None else (k + 1, u)
        points = self._point(r, key)
        centre = self.keys[key][self.tracks[r][key]].centroid()
        return centre + grow * (points - centre)


def match_shape_chain(keys, *, key_times=None, pin=None, placement_weight: float = 1.0,
                      unmatched_cost: float = 1.0, screen_samples: int = 64,
                      options: SolveOptions | None = None, cancel=None,
                      **settings) -> ShapeChain:
    """Morph through shapes of several parts (see the module docstring).

    Parameters
    ----------
    keys : sequence of sequences of Curve
        Two or more keys, each a list of parts.
    key_times : (m,) array_like, optional
        Strictly increasing from 0 to 1; default evenly spaced.
    pin : sequence of (sequence of pins or None), optional
        Per consecutive pair, the ``pin`` of :func:`~morph_app.core.parts.match_shapes`.
    placement_weight, unmatched_cost, screen_samples, options, cancel, **settings
        As for :func:`~morph_app.core.parts.match_shapes`, for every pair.

    Returns
    -------
    ShapeChain

    Examples
    --------
    >>> import numpy as np, morph_app as ma
    >>> t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    >>> ring = lambda r, y: ma.Curve(np.c_[r * np.cos(t), y + r * np.sin(t)], closed=True)
    >>> keys = [[ring(2, 0), ring(0.5, 0)], [ring(2, 0)], [ring(2, 0), ring(0.5, 1)]]
    >>> chain = ma.match_shape_chain(keys, n_samples=40)
    >>> chain.tracks
    [[0, 0, 0], [1, None, None], [None, None, 1]]
    """
    if isinstance(keys, np.ndarray) or not hasattr(keys, "__len__") or len(keys) < 2:
        raise InputError("a chain needs a list of at least 2 keys, each a list of parts")
    shapes = [_as_parts(k, f"key {n}") for n, k in enumerate(keys)]
    options = resolve_options(options, settings)
    times = _key_times(key_times, len(shapes))
    pins = [None] * (len(shapes) - 1) if pin is None else list(pin)
    if len(pins) != len(shapes) - 1:
        raise InputError(f"pin needs one entry per consecutive pair of keys "
                         f"({len(shapes) - 1}), got {len(pins)}")
    matches: list[ShapeMatch] = [
        match_shapes(shapes[k], shapes[k + 1], pin=pins[k], placement_weight=placement_weight,
                     unmatched_cost=unmatched_cost, screen_samples=screen_samples,
                     options=options, cancel=cancel)
        for k in range(len(shapes) - 1)]
    tracks = _tracks(matches, [len(s) for s in shapes])
    n = options.n_samples
    params: list[list] = []
    geodesics: dict = {}
    closed = []
    for r, track in enumerate(tracks):
        first = next(k for k, p in enumerate(track) if p is not None)
        part = shapes[first][track[first]]
        closed.append(part.closed)
        row: list = [None] * len(shapes)
        row[first] = uniform_params(n, part.closed)
        for k in range(first, len(shapes) - 1):
            i, j = track[k], track[k + 1]
            if i is None or j is None:
                break
            result = matches[k].matches[(i, j)]
            row[k + 1] = _KeyStep(result.warp, result.reversed, result.closed)(row[k])
            geodesics[(r, k)] = _segment_geodesic(shapes[k][i], shapes[k + 1][j], row[k],
                                                  row[k + 1], result, row[first], cancel)
        params.append(row)
    return ShapeChain(keys=shapes, key_times=times, matches=matches, tracks=tracks,
                      track_closed=closed, energy=float(sum(m.energy for m in matches)),
                      key_params=params, _geodesics=geodesics)


def _tracks(matches: list, counts: list) -> list:
    """Follow each part through the pairings: ``tracks[r][k]`` is its part in key ``k``."""
    tracks = [[p] + [None] * (len(counts) - 1) for p in range(counts[0])]
    at = {p: p for p in range(counts[0])}        # part of key k -> its track
    for k, shape_match in enumerate(matches):
        nxt = {}
        for i, j in shape_match.pairs:
            if j is None:
                continue
            if i is None:
                tracks.append([None] * len(counts))
                r = len(tracks) - 1
            else:
                r = at[i]
            tracks[r][k + 1] = j
            nxt[j] = r
        at = nxt
    return tracks
