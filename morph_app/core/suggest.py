"""Suggested landmark pairs: salient points paired through the elastic match (issue 20).

Each curve's salient points (curvature extrema at a noise-robust scale, and corners, see
``salient.py``) are found on its own. A source point ``p`` is paired with the target's salient
point ``p'`` of the same kind nearest to where the current match sends it, and kept only if
the pairing is mutual (the match sends ``p'`` back nearer to ``p`` than to any other source
point of that kind). The suggested ``s1`` is the target feature's own parameter, not ``φ(s0)``:
the pair rests on the shapes, not on arc length or on the match's resolution.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .landmarks import as_landmark_array, crossing_pairs
from .match import match
from .options import SolveOptions, check_int, resolve_options
from .problem import as_curve
from .salient import DEFAULT_SCALE, SalientPoint, salient_points

if TYPE_CHECKING:  # the result type only annotates here
    from .match import MatchResult

__all__ = ["Suggestion", "suggest_landmarks", "MATCH_RADIUS", "MAX_SUGGESTIONS"]

# A target feature farther than this (fraction of the target's length) from where the match
# sends a source feature is not its partner: the match and the shapes disagree there.
MATCH_RADIUS = 0.05
MAX_SUGGESTIONS = 100
# A turning of half a turn (a fingertip, a hairpin) is as salient as a feature gets.
_FULL_SALIENCE = np.pi


@dataclass(frozen=True)
class Suggestion:
    """A suggested landmark pair (φ(s0) ≈ s1).

    Attributes
    ----------
    s0, s1 : float
        Reference parameters on the source and the target.
    confidence : float
        In [0, 1]: agreement of the match with the target feature × similarity of the two
        features' turning × their salience (see :func:`suggest_landmarks`).
    source_point, target_point : (d,) arrays
        Where the pair sits on each curve.
    corner : bool
        Both ends are corners.
    offset : float
        Distance, as a fraction of the target's length, between ``s1`` and where the match
        sends ``s0``.
    """

    s0: float
    s1: float
    confidence: float
    source_point: np.ndarray
    target_point: np.ndarray
    corner: bool
    offset: float

    def as_pair(self) -> tuple[float, float]:
        """``(s0, s1)``, ready to append to the landmarks."""
        return (self.s0, self.s1)

    def as_dict(self) -> dict:
        return {"s0": self.s0, "s1": self.s1, "confidence": self.confidence,
                "corner": self.corner, "offset": self.offset}


@dataclass(frozen=True)
class _Frame:
    """The match seen from the target as given (undoing a reversal)."""

    result: MatchResult

    def forward(self, s0) -> np.ndarray:
        """Target parameters where the match sends source parameters ``s0``."""
        u = np.asarray(self.result.warp(s0), dtype=float)
        if self.result.reversed:
            u = 1.0 - u
        return np.mod(u, 1.0) if self.result.closed else np.clip(u, 0.0, 1.0)

    def backward(self, s1) -> np.ndarray:
        """Source parameters the match sends to target parameters ``s1``."""
        u = np.asarray(s1, dtype=float)
        if self.result.reversed:
            u = 1.0 - u
        inv = self.result.warp.inverse()
        if self.result.closed:
            # the circle map's inverse covers [φ(0), φ(0) + 1): lift u into it
            lo = float(self.result.warp.values[0])
            u = lo + np.mod(u - lo, 1.0)
            return np.mod(inv(u), 1.0)
        return np.clip(inv(u), 0.0, 1.0)

    def same_kind(self, a: SalientPoint, b: SalientPoint) -> bool:
        """Whether source feature ``a`` and target feature ``b`` bend the same way."""
        sign_b = -b.sign if self.result.reversed else b.sign
        return a.sign == sign_b


def _arc_distance(a, b, closed: bool) -> np.ndarray:
    d = np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))
    return np.minimum(d, 1.0 - d) if closed else d


def _nearest(arc: float, points: list[SalientPoint], allowed, closed: bool):
    """Index of the allowed point nearest to ``arc`` and its distance (None, inf if none)."""
    best, best_d = None, np.inf
    for j, p in enumerate(points):
        if not allowed(p):
            continue
        d = float(_arc_distance(arc, p.arc, closed))
        if d < best_d:
            best, best_d = j, d
    return best, best_d


def suggest_landmarks(source, target, k: int = 4, existing=(), *,
                      options: SolveOptions | None = None, scale: float = DEFAULT_SCALE,
                      cancel=None, **settings) -> list[Suggestion]:
    """Suggest up to ``k`` landmark pairs, most confident first.

    1. Salient points of each curve on its own (:func:`~morph_app.core.salient.salient_points`
       at ``scale``: curvature extrema that survive smoothing, and corners).
    2. The current elastic match with the ``existing`` pairs and the given settings.
    3. Each source feature ``p`` is paired with the target feature ``p'`` that bends the same
       way and lies nearest to where the match sends ``p``, within ``MATCH_RADIUS`` of the
       target's length; the pairing must be mutual (``p'`` sent back lands nearest to ``p``).
    4. ``confidence = (1 − offset / MATCH_RADIUS) · min(|τ|, |τ'|) / max(|τ|, |τ'|) ·
       min(1, min(|τ|, |τ'|) / π)`` with τ, τ' the features' turning angles: the match
       agrees, the features look alike, and they are features worth pinning.
    5. Pairs near an existing one (within ``MATCH_RADIUS`` on either curve) are left out;
       the rest are taken most confident first, skipping any that would cross an existing
       or an already chosen pair.

    Parameters
    ----------
    source, target : Curve or (N, d) array_like
        As for :func:`~morph_app.core.match.match`.
    k : int
        At most this many suggestions (1 … ``MAX_SUGGESTIONS``).
    existing : (L, 2) array_like
        The landmark pairs already placed (used by the match, never suggested again).
    options : SolveOptions, optional
        Solver settings; or give them as keywords (those of ``match``).
    scale : float
        Smoothing width of the salient points, a fraction of each curve's length.
    cancel : object with ``is_set()``, optional
        Passed to the match.
    **settings
        Keyword settings of ``match``, validated by :class:`SolveOptions` before any work.

    Returns
    -------
    list of Suggestion
        Most confident first; fewer than ``k`` (possibly none) when the shapes offer fewer
        features on which the match and both curves agree.
    """
    opts = resolve_options(options, settings)
    k = check_int("k", k, 1, MAX_SUGGESTIONS)
    pairs = as_landmark_array(existing)
    source, target = as_curve(source, "source"), as_curve(target, "target")
    result = match(source, target, pairs, options=opts, cancel=cancel)
    closed = result.closed
    frame = _Frame(result)
    feats0 = salient_points(source, scale)
    feats1 = salient_points(target, scale)
    arc0, arc1 = source.arclength_map(), target.arclength_map()
    used0 = arc0(pairs[:, 0]) if len(pairs) else np.zeros(0)
    used1 = arc1(pairs[:, 1]) if len(pairs) else np.zeros(0)
    candidates = []
    for p in feats0:
        if np.any(_arc_distance(used0, p.arc, closed) < MATCH_RADIUS):
            continue
        sent = float(arc1(frame.forward(p.s)))
        j, offset = _nearest(sent, feats1, lambda q, p=p: frame.same_kind(p, q), closed)
        if j is None or offset >= MATCH_RADIUS:
            continue
        q = feats1[j]
        if np.any(_arc_distance(used1, q.arc, closed) < MATCH_RADIUS):
            continue
        back = float(arc0(frame.backward(q.s)))
        i, _ = _nearest(back, feats0, lambda r, q=q: frame.same_kind(r, q), closed)
        if i is None or feats0[i] is not p:
            continue  # not mutual: the target feature belongs to another source feature
        t0, t1 = abs(p.turning), abs(q.turning)
        weaker, stronger = min(t0, t1), max(t0, t1)
        confidence = ((1.0 - offset / MATCH_RADIUS) * (weaker / stronger)
                      * min(1.0, weaker / _FULL_SALIENCE))
        candidates.append(Suggestion(s0=p.s, s1=q.s, confidence=float(confidence),
                                     source_point=p.point, target_point=q.point,
                                     corner=p.corner and q.corner, offset=offset))
    candidates.sort(key=lambda c: -c.confidence)
    chosen: list[Suggestion] = []
    for cand in candidates:
        if len(chosen) == k:
            break
        trial = np.vstack([pairs, np.reshape([c.as_pair() for c in chosen], (-1, 2)),
                           [cand.as_pair()]])
        if not crossing_pairs(trial, closed=closed):
            chosen.append(cand)
    return chosen
