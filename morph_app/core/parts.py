"""Shapes of several parts: pair the parts, match each pair, morph them all together.

A drawn shape is rarely one outline: a letter "B" is an outline and two holes, an icon is
several outlines and open strokes. :func:`match_shapes` pairs the parts of two shapes by an
assignment problem (``scipy.optimize.linear_sum_assignment``) whose cost for a pair is the
elastic distance of the two parts plus how far apart they sit in their shapes (relative
position and size), with a fixed cost for a part that vanishes or appears. Each pair is then
matched with :func:`~morph_app.core.match.match`; the frames of :meth:`ShapeMatch.path` hold
every part: a matched pair follows its geodesic, a vanishing part shrinks to a point where
it was (its centroid), an appearing part grows from a point where it will be.

Landmarks may name parts: a row ``((i, s0), (j, s1))`` asks that source part ``i`` go to
target part ``j`` (the pairing is pinned) with ``φ(s0) ≈ s1`` on that pair.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .errors import InputError
from .options import Method, SolveOptions, check_int, check_nonnegative, resolve_options
from .problem import as_curve, check_times

__all__ = ["ShapeMatch", "PartPlacement", "match_shapes", "part_placements", "placement_cost",
           "pairing_costs", "check_pairing"]

# a cost the assignment never picks while any other choice is left (finite, so that the
# solver never reports an infeasible matrix)
_FORBIDDEN = 1e12


@dataclass(frozen=True)
class PartPlacement:
    """Where a part sits in its shape, in the shape's own frame.

    Attributes
    ----------
    centre : (d,) array
        Arc-length centroid of the part, relative to the centre of the shape's bounding box
        and divided by the length of its diagonal.
    size : float
        Diagonal of the part's bounding box over the diagonal of the shape's (in (0, 1]).
    """

    centre: np.ndarray
    size: float


def part_placements(parts) -> list[PartPlacement]:
    """Relative position and size of each part of a shape (see :class:`PartPlacement`).

    Parameters
    ----------
    parts : sequence of Curve
        The parts of one shape, all of the same dimension.
    """
    everything = np.vstack([p.points for p in parts])
    lo, hi = everything.min(axis=0), everything.max(axis=0)
    centre = 0.5 * (lo + hi)
    diagonal = float(np.linalg.norm(hi - lo))
    out = []
    for p in parts:
        extent = float(np.linalg.norm(np.ptp(p.points, axis=0)))
        out.append(PartPlacement(centre=(p.centroid() - centre) / diagonal,
                                 size=max(extent / diagonal, 1e-12)))
    return out


def placement_cost(a: PartPlacement, b: PartPlacement) -> float:
    """Distance of the relative centres plus ``|log|`` of the ratio of relative sizes."""
    return float(np.linalg.norm(a.centre - b.centre) + abs(np.log(a.size / b.size)))


@dataclass
class ShapeMatch:
    """What :func:`match_shapes` returns.

    Attributes
    ----------
    source_parts, target_parts : list of Curve
        The parts as given (arrays made Curves).
    pairs : list of (int or None, int or None)
        ``(i, j)``: source part ``i`` becomes target part ``j``; ``(i, None)``: source part
        ``i`` vanishes; ``(None, j)``: target part ``j`` appears. Matched and vanishing
        parts come in source order, then the appearing ones in target order.
    matches : dict of (int, int) to MatchResult
        The match of each matched pair, keyed by the pair.
    energy : float
        Sum of the matched pairs' energies (``MatchResult.energy``).
    pairing_cost : float
        The assignment's optimum: the pair costs of the matched pairs plus
        ``unmatched_cost`` for every part that vanishes or appears.
    costs : (n_source, n_target) array
        The pair costs the assignment saw (elastic distance at the screening resolution
        plus ``placement_weight`` times the placement cost); a pair that cannot match
        (open with closed, or placed too far apart to ever win) holds ``inf``.
    unmatched_cost : float
        The cost of a part that vanishes or appears.
    distance : float
        The distance of the two shapes: over the matched pairs, each match's elastic
        distance (``MatchResult.distance``, at the match's resolution) plus
        ``placement_weight`` times the pair's placement cost, and ``unmatched_cost`` for
        every part that vanishes or appears. It does not depend on the order the parts are
        listed in; collections of shapes of several parts use it
        (:func:`~morph_app.collections.distances.distance_matrix`).
    """

    source_parts: list
    target_parts: list
    pairs: list
    matches: dict
    energy: float
    pairing_cost: float
    costs: np.ndarray = field(repr=False)
    unmatched_cost: float = 1.0
    _endpoints: dict = field(default_factory=dict, repr=False)
    distance: float = float("nan")

    def path(self, n_frames: int = 20) -> list[list[np.ndarray]]:
        """``n_frames`` frames from the source shape to the target shape.

        Returns
        -------
        list of list of (n_k, d) arrays
            Frame ``f`` holds one array per entry of :attr:`pairs`, in that order.
        """
        n_frames = int(n_frames)
        if n_frames < 2:
            raise InputError(f"a path needs at least 2 frames, got {n_frames}")
        return self.path_at(np.linspace(0.0, 1.0, n_frames))

    def path_at(self, times) -> list[list[np.ndarray]]:
        """Frames at path times ``times`` in [0, 1] (0: the source shape, 1: the target).

        Parameters
        ----------
        times : (K,) array_like

        Returns
        -------
        list of K lists of (n_k, d) arrays, one array per entry of :attr:`pairs`.
        """
        taus = check_times(times)
        per_pair = []
        for pair in self.pairs:
            if pair in self.matches:
                per_pair.append(list(self.matches[pair].path_at(taus)))
            else:
                part = self._endpoints[pair]
                points, centre = part.points, part.centroid()
                # vanishing: full size at 0, a point at 1; appearing: the reverse
                grow = taus if pair[0] is None else 1.0 - taus
                per_pair.append([centre + g * (points - centre) for g in grow])
        return [[frames[k] for frames in per_pair] for k in range(len(taus))]

    def as_dict(self) -> dict:
        """JSON-ready summary: the pairs, the energies and each matched pair's summary."""
        return {
            "pairs": [list(p) for p in self.pairs],
            "energy": self.energy,
            "pairing_cost": self.pairing_cost,
            "distance": self.distance,
            "unmatched_cost": self.unmatched_cost,
            "matches": [{"pair": list(p), **m.as_dict()} for p, m in self.matches.items()],
        }


def match_shapes(source_parts, target_parts, landmarks=None, *, pin=None,
                 placement_weight: float = 1.0, unmatched_cost: float = 1.0,
                 screen_samples: int = 64, options: SolveOptions | None = None,
                 cancel=None, **settings) -> ShapeMatch:
    """Pair the parts of two shapes and match each pair (see the module docstring).

    Parameters
    ----------
    source_parts, target_parts : sequence of Curve or (N, d) array_like
        The parts of each shape (outlines, holes, open strokes), all of one dimension.
    landmarks : (L, 2, 2) array_like, optional
        Rows ``((i, s0), (j, s1))``: source part ``i`` pairs with target part ``j`` and
        its match gets the landmark ``(s0, s1)`` (reference parameters in [0, 1]).
    pin : sequence of (int or None, int or None), optional
        Pairings to keep whatever they cost: ``(i, j)``, ``(i, None)`` (part ``i``
        vanishes) or ``(None, j)`` (part ``j`` appears); the rest is solved around them.
    placement_weight : float
        Weight of the placement cost (relative position and size in the shape) against
        the elastic distance in a pair's cost.
    unmatched_cost : float
        Cost of a part that vanishes or appears; a pair whose cost exceeds twice this is
        never matched.
    screen_samples : int
        Grid size of the DP solves that price the candidate pairs (at most the match's
        ``n_samples``); the chosen pairs are then matched with the given settings.
    options : SolveOptions, optional
        The settings of every pair's match; or give them as keywords (``lam``,
        ``n_samples``, ``method``, ...), as for :func:`~morph_app.core.match.match`.
        Unlike ``match``, rotation is off unless asked for (``rotation=True``): the parts
        of a drawing keep their orientation, so a hole never spins on its way.
    cancel : object with ``is_set()``, optional
        Stops the solves (:class:`~morph_app.Cancelled`).

    Returns
    -------
    ShapeMatch

    Examples
    --------
    >>> import numpy as np, morph_app as ma
    >>> t = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    >>> ring = lambda r, x, y: ma.Curve(np.c_[x + r * np.cos(t), y + r * np.sin(t)], closed=True)
    >>> eight = [ring(2, 0, 0), ring(0.6, 0, 1), ring(0.6, 0, -1)]
    >>> res = ma.match_shapes(eight, eight[::-1], n_samples=60)
    >>> res.pairs
    [(0, 2), (1, 1), (2, 0)]
    """
    from .match import match  # numba: loaded on first use, so files and --help stay light

    sources = _as_parts(source_parts, "source")
    targets = _as_parts(target_parts, "target")
    if sources[0].dim != targets[0].dim:
        raise InputError(f"the source parts are {sources[0].dim}-D and the target parts "
                         f"{targets[0].dim}-D")
    options = resolve_options(options, settings)
    if options.rotation is None:  # parts of an upright drawing keep their orientation
        options = replace(options, rotation=False)
    placement_weight = check_nonnegative("placement_weight", placement_weight)
    unmatched_cost = check_nonnegative("unmatched_cost", unmatched_cost)
    screen = _screen_options(options, screen_samples)
    part_landmarks = _part_landmarks(landmarks, len(sources), len(targets))
    pinned = _pins(pin, part_landmarks, len(sources), len(targets))

    costs = pairing_costs(sources, targets, placement_weight=placement_weight,
                          limit=2.0 * unmatched_cost, options=screen, cancel=cancel,
                          skip=pinned)
    pairs, total = _assign(costs, unmatched_cost, pinned)
    matches = {}
    for i, j in pairs:
        if i is not None and j is not None:
            matches[(i, j)] = match(sources[i], targets[j], part_landmarks.get((i, j)),
                                    options=options, cancel=cancel)
    endpoints = {}
    for i, j in pairs:
        if j is None:
            endpoints[(i, j)] = sources[i].resampled(options.n_samples)
        elif i is None:
            endpoints[(i, j)] = targets[j].resampled(options.n_samples)
    return ShapeMatch(source_parts=sources, target_parts=targets, pairs=pairs,
                      matches=matches,
                      energy=float(sum(m.energy for m in matches.values())),
                      pairing_cost=total, costs=costs, unmatched_cost=unmatched_cost,
                      _endpoints=endpoints,
                      distance=_shape_distance(sources, targets, pairs, matches,
                                               placement_weight, unmatched_cost))


def pairing_costs(sources, targets, *, placement_weight: float = 1.0,
                  limit: float = np.inf, options: SolveOptions | None = None,
                  cancel=None, skip=()) -> np.ndarray:
    """The cost of pairing each source part with each target part.

    Elastic distance (``MatchResult.distance``, solved with ``options``) plus
    ``placement_weight`` times :func:`placement_cost`; ``inf`` for a pair that cannot
    match (one open, one closed) or whose placement cost alone reaches ``limit`` (it is not
    solved). Pairs in ``skip`` (pinned ones) are not solved either and cost 0.

    Returns
    -------
    (n_source, n_target) array
    """
    from .match import match

    options = SolveOptions(method=Method.DP, n_samples=64) if options is None else options
    where_s, where_t = part_placements(sources), part_placements(targets)
    costs = np.full((len(sources), len(targets)), np.inf)
    skip = set(skip)
    for i, a in enumerate(sources):
        for j, b in enumerate(targets):
            if (i, j) in skip:
                costs[i, j] = 0.0
                continue
            if a.closed != b.closed:
                continue
            place = placement_weight * placement_cost(where_s[i], where_t[j])
            if place >= limit:
                continue
            costs[i, j] = match(a, b, options=options, cancel=cancel).distance + place
    return costs


# -- helpers ---------------------------------------------------------------------------------
def _shape_distance(sources, targets, pairs, matches, placement_weight: float,
                    unmatched_cost: float) -> float:
    """:attr:`ShapeMatch.distance`: matched pairs' distance and placement, plus the
    unmatched parts' cost."""
    where_s, where_t = part_placements(sources), part_placements(targets)
    total = 0.0
    for i, j in pairs:
        if i is None or j is None:
            total += unmatched_cost
        else:
            total += (matches[(i, j)].distance
                      + placement_weight * placement_cost(where_s[i], where_t[j]))
    return float(total)


def _as_parts(parts, which: str) -> list:
    if isinstance(parts, np.ndarray) or not hasattr(parts, "__len__"):
        raise InputError(f"{which}_parts must be a sequence of curves (a list), got "
                         f"{type(parts).__name__}")
    if len(parts) == 0:
        raise InputError(f"{which}_parts is empty: a shape needs at least one part")
    curves = [as_curve(p, f"{which} part {k}") for k, p in enumerate(parts)]
    dims = {c.dim for c in curves}
    if len(dims) > 1:
        raise InputError(f"the {which} parts mix dimensions {sorted(dims)}")
    return curves


def check_pairing(pin, landmarks, n_source: int, n_target: int) -> None:
    """Check pins and part landmarks as :func:`match_shapes` would, without solving.

    Parameters
    ----------
    pin : sequence of (int or None, int or None)
    landmarks : (L, 2, 2) array_like or None
        Rows ``((i, s0), (j, s1))``.
    n_source, n_target : int
        The number of parts of each shape.

    Raises
    ------
    InputError
        A part number out of range, a pin that names no part, or a part pinned twice
        (landmarks pin their parts' pairing).
    """
    _pins(pin, _part_landmarks(landmarks, n_source, n_target), n_source, n_target)


def _screen_options(options: SolveOptions, screen_samples) -> SolveOptions:
    n = check_int("screen_samples", screen_samples, 8, 100_000)
    return replace(options, method=Method.DP, n_samples=min(n, options.n_samples))


def _part_landmarks(landmarks, n_source: int, n_target: int) -> dict:
    """``{(i, j): (L, 2) array of (s0, s1)}`` from rows ``((i, s0), (j, s1))``."""
    if landmarks is None:
        return {}
    try:
        rows = np.asarray(landmarks, dtype=float)
    except (TypeError, ValueError):
        raise InputError("part landmarks must be rows ((part, s0), (part, s1)) of "
                         "numbers") from None
    if rows.size == 0:
        return {}
    if rows.ndim != 3 or rows.shape[1:] != (2, 2):
        raise InputError(f"part landmarks must have shape (L, 2, 2), rows ((part, s0), "
                         f"(part, s1)); got shape {rows.shape}")
    out: dict = {}
    for k, ((i, s0), (j, s1)) in enumerate(rows):
        for part, count, side in ((i, n_source, "source"), (j, n_target, "target")):
            if not (np.isfinite(part) and part == int(part) and 0 <= part < count):
                raise InputError(f"part landmark {k + 1}: {side} part {part:g} is not one "
                                 f"of 0..{count - 1}")
        out.setdefault((int(i), int(j)), []).append((s0, s1))
    return {key: np.array(v) for key, v in out.items()}


def _pins(pin, part_landmarks: dict, n_source: int, n_target: int) -> dict:
    """``{(i, j): True}`` of the pinned pairings (``None`` for vanish or appear), checked
    so that no part is pinned twice."""
    pinned = list(part_landmarks)
    for entry in pin or ():
        try:
            i, j = entry
        except (TypeError, ValueError):
            raise InputError(f"a pin must be a pair (i, j), got {entry!r}") from None
        for part, count, side in ((i, n_source, "source"), (j, n_target, "target")):
            whole = isinstance(part, int | np.integer) and not isinstance(part, bool)
            if part is not None and (not whole or not 0 <= part < count):
                raise InputError(f"pin {entry!r}: {side} part {part!r} is not one of "
                                 f"0..{count - 1} (or None)")
        if i is None and j is None:
            raise InputError("a pin (None, None) names no part")
        pinned.append((None if i is None else int(i), None if j is None else int(j)))
    pinned = list(dict.fromkeys(pinned))
    for end in (0, 1):
        seen: dict = {}
        for p in pinned:
            if p[end] is None:
                continue
            if p[end] in seen:
                which = "source" if end == 0 else "target"
                raise InputError(f"{which} part {p[end]} is pinned twice: {seen[p[end]]} "
                                 f"and {p} (landmarks pin their parts' pairing)")
            seen[p[end]] = p
    return dict.fromkeys(pinned, True)


def _assign(costs: np.ndarray, unmatched: float, pinned: dict):
    """Solve the assignment with a dummy column per source part (it vanishes) and a dummy
    row per target part (it appears); returns the pairs in :attr:`ShapeMatch.pairs` order and
    the optimum."""
    from scipy.optimize import linear_sum_assignment

    n, m = costs.shape
    big = np.full((n + m, m + n), _FORBIDDEN)
    big[:n, :m] = np.where(np.isfinite(costs), costs, _FORBIDDEN)
    big[np.arange(n), m + np.arange(n)] = unmatched          # source i vanishes
    big[n + np.arange(m), np.arange(m)] = unmatched          # target j appears
    big[n:, m:] = 0.0                                        # dummy with dummy
    for i, j in pinned:
        col = m + i if j is None else j
        row = n + j if i is None else i
        keep = big[row, col]
        big[row, :] = _FORBIDDEN
        big[:, col] = _FORBIDDEN
        big[row, col] = keep
    rows, cols = linear_sum_assignment(big)
    pairs, appear = [], []
    total = 0.0
    for r, c in zip(rows.tolist(), cols.tolist(), strict=True):
        total += float(big[r, c])
        if r < n:
            pairs.append((r, c if c < m else None))
        elif c < m:
            appear.append((None, c))
    pairs.sort(key=lambda p: p[0])
    appear.sort(key=lambda p: p[1])
    if total >= _FORBIDDEN:  # cannot happen with the dummies; said rather than hidden
        raise InputError("the pinned pairings leave no way to pair the other parts")
    return pairs + appear, total
