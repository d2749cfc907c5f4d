"""A collection of curves or clips, validated once before any pair is solved.

Every collection function (distances, retrieval, means) starts here: each item becomes a
:class:`~morph_app.Curve` once (arrays with the collection's ``closed`` flag, clips through
their joint-space curve, ``collections/motions.py``), the per-curve landmarks are checked,
and the solver settings become one :class:`~morph_app.core.options.SolveOptions`, so a bad
collection or a bad option fails before any work starts.

Landmark rule (docs/design.md §4, issue 18): ``landmarks[i]`` maps a label to a reference parameter
of curve ``i``; a pair of curves uses the labels **both** curves carry, as ``(s_i, s_j)``
pairs in the order of the source curve's parameters. A curve without labels is matched
without landmarks.

Shapes of several parts (issue 31): an item that is a sequence of Curves (or has
``.parts``, as :func:`~morph_app.io.load_shape` gives) is one shape of several parts
(:class:`PartsItem`); a collection holding one treats its single curves as shapes of one
part, and its pairs are solved with :func:`~morph_app.core.parts.match_shapes` (the
distance: :attr:`~morph_app.core.parts.ShapeMatch.distance`, whatever order the parts are
listed in).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..core.curve import Curve
from ..core.errors import InputError
from ..core.landmarks import crossing_pairs
from ..core.options import MAX_LANDMARKS, LandmarkMode, SolveOptions, resolve_options

__all__ = ["Collection", "Named", "PartsItem", "is_parts_item", "as_collection",
           "solve_options", "pair_landmarks", "curve_key", "check_hard_pairs",
           "duplicate_groups", "warn_duplicates", "DuplicateCurvesWarning", "looks_closed",
           "warn_open_outlines", "OpenOutlinesWarning"]


@dataclass(frozen=True)
class Named:
    """An item of a collection with the name its messages use (the CLI: its file name).

    ``as_collection`` unwraps it, so every collection function takes it in place of the
    item: ``distance_matrix([Named(curve, "a.csv"), ...])`` reports "a.csv", not "curve 0".
    """

    item: object
    name: str


@dataclass(frozen=True, eq=False)
class PartsItem:
    """One item of a collection that is a shape of several parts.

    Attributes
    ----------
    parts : tuple of Curve
        Outlines, holes and open strokes, in the order given (the distance does not depend
        on it).
    """

    parts: tuple

    @property
    def closed(self) -> bool:
        """Whether every part is closed."""
        return all(p.closed for p in self.parts)

    @property
    def dim(self) -> int:
        return self.parts[0].dim

    def __len__(self) -> int:
        return len(self.parts)


def is_parts_item(item) -> bool:
    """Whether ``item`` is a shape of several parts: a :class:`PartsItem`, an object with
    ``.parts`` (``ShapeParts``), or a non-empty list or tuple of Curves."""
    if isinstance(item, Named):
        item = item.item
    if isinstance(item, PartsItem) or (hasattr(item, "parts") and not isinstance(item, Curve)):
        return True
    return (isinstance(item, list | tuple) and len(item) > 0
            and all(isinstance(p, Curve) for p in item))


def _as_parts_item(item, name: str) -> PartsItem:
    if isinstance(item, PartsItem):
        return item
    if isinstance(item, Curve):
        return PartsItem(parts=(item,))
    parts = list(item.parts if hasattr(item, "parts") else item)
    if not parts:
        raise InputError(f"{name} has no parts")
    if not all(isinstance(p, Curve) for p in parts):
        raise InputError(f"{name}: the parts of a shape must all be Curves")
    dims = {p.dim for p in parts}
    if len(dims) > 1:
        raise InputError(f"{name}: its parts mix dimensions {sorted(dims)}")
    return PartsItem(parts=tuple(parts))


def solve_options(options: Mapping) -> SolveOptions:
    """One validated :class:`SolveOptions` from ``match``'s keyword settings.

    Unknown names and bad values raise :class:`InputError` with ``SolveOptions``' words.
    """
    settings = dict(options)
    return resolve_options(settings.pop("options", None), settings)


@dataclass(frozen=True, eq=False)
class Collection:
    """Validated curves of one kind, with their labels and content keys.

    Attributes
    ----------
    curves : tuple of Curve
        All open or all closed, one dimension ``d``.
    labels : tuple of dict
        ``labels[i]``: label → reference parameter of ``curves[i]`` (possibly empty).
    keys : tuple of str
        A content hash per curve (points, parameters, closedness, labels): the cache key.
    names : tuple of str
        What messages call each item (``"curve 3"``, or a file name).
    clips : bool
        Whether the items were motion clips (their joint-space curves are in ``curves``).
    parts : bool
        Whether the items are shapes of several parts (:class:`PartsItem` in ``curves``,
        single curves among them as shapes of one part).
    """

    curves: tuple
    labels: tuple
    keys: tuple
    names: tuple
    clips: bool = False
    parts: bool = False

    def __len__(self) -> int:
        return len(self.curves)

    @property
    def closed(self) -> bool:
        return self.curves[0].closed

    @property
    def dim(self) -> int:
        return self.curves[0].dim

    def common_labels(self) -> list[str]:
        """Labels every curve carries, sorted."""
        common = set(self.labels[0])
        for lab in self.labels[1:]:
            common &= set(lab)
        return sorted(common)


def curve_key(curve: Curve | PartsItem, labels: Mapping[str, float]) -> str:
    """Hash of a curve's data and labels (hex, 32 characters): equal data, equal key.

    A :class:`PartsItem` hashes its parts in order (with a tag of its own, so a shape of one
    part and the curve itself have different keys).
    """
    h = hashlib.blake2b(digest_size=16)
    if isinstance(curve, PartsItem):
        h.update(b"parts")
        for part in curve.parts:
            h.update(curve_key(part, {}).encode("ascii"))
        return h.hexdigest()
    h.update(b"closed" if curve.closed else b"open")
    h.update(np.int64(curve.dim).tobytes())
    h.update(np.ascontiguousarray(curve.points, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(curve.params, dtype="<f8").tobytes())
    for name in sorted(labels):
        h.update(name.encode("utf-8") + b"\0" + np.float64(labels[name]).tobytes())
    return h.hexdigest()


def _is_clip(item) -> bool:
    from ..motion.skeleton import Motion

    return isinstance(item, Motion)


def _as_curve(item, closed: bool | None, name: str) -> Curve:
    if isinstance(item, Curve):
        if closed is not None and item.closed != closed:
            kind = "closed" if item.closed else "open"
            raise InputError(f"{name} is {kind} but closed={closed} was asked for")
        return item
    try:
        return Curve(item, closed=bool(closed))
    except InputError as exc:
        raise InputError(f"{name}: {exc}") from None


def _check_labels(labels, curve: Curve, name: str) -> dict[str, float]:
    if labels is None:
        return {}
    if not isinstance(labels, Mapping):
        raise InputError(f"landmarks of {name} must map labels to parameters, e.g. "
                         f"{{'nose': 0.25}}; got {type(labels).__name__}")
    if len(labels) > MAX_LANDMARKS:
        raise InputError(f"{name}: at most {MAX_LANDMARKS} landmarks, got {len(labels)}")
    out = {}
    top = "1)" if curve.closed else "1]"
    for label, value in labels.items():
        if not isinstance(label, str) or not label:
            raise InputError(f"landmark labels of {name} must be non-empty strings, "
                             f"got {label!r}")
        try:
            s = float(value)
        except (TypeError, ValueError):
            raise InputError(f"landmark {label!r} of {name} must be a number, got "
                             f"{value!r}") from None
        if not math.isfinite(s) or s < 0.0 or s > 1.0 or (curve.closed and s >= 1.0):
            raise InputError(f"landmark {label!r} of {name} is {value!r}, outside the "
                             f"reference parameter range [0, {top}")
        out[label] = s
    return out


def as_collection(items, *, landmarks=None, closed: bool | None = None, min_size: int = 1,
                  names: Sequence[str] | None = None, what: str = "collection",
                  allow_parts: bool = False) -> Collection:
    """Validate ``items`` (curves, ``(N, d)`` arrays or motion clips) as one collection.

    Parameters
    ----------
    items : sequence of Curve, (N, d) array_like, Motion, or shapes of several parts
        A shape of several parts is a list or tuple of Curves, an object with ``.parts``
        or a :class:`PartsItem` (only with ``allow_parts``).
    landmarks : sequence of mapping or None, optional
        One ``{label: parameter}`` (or None) per item.
    closed : bool, optional
        Closedness for array items; a Curve that disagrees is an error. Default: open.
    min_size : int
        Fewest items accepted.
    names : sequence of str, optional
        Item names for messages (file names in the CLI).
    what : str
        What the collection is called in messages.
    allow_parts : bool
        Whether shapes of several parts are accepted (distances and retrieval: yes; means
        and modes of them are not defined).

    Raises
    ------
    InputError
        Empty or too small, mixed open and closed, mixed dimensions, mixed clips and curves,
        clips on different skeletons, bad landmarks.
    """
    if isinstance(items, np.ndarray) and items.ndim == 3:
        items = list(items)
    if isinstance(items, Curve | str | bytes) or not isinstance(items, Sequence):
        raise InputError(f"the {what} must be a sequence (list) of curves or clips, got "
                         f"{type(items).__name__}")
    items = list(items)
    if not items:
        raise InputError(f"the {what} is empty")
    if len(items) < min_size:
        raise InputError(f"the {what} needs at least {min_size} curves, got {len(items)}")
    carried = [item.name if isinstance(item, Named) else f"curve {i}"
               for i, item in enumerate(items)]
    items = [item.item if isinstance(item, Named) else item for item in items]
    names = tuple(names) if names is not None else tuple(carried)
    if len(names) != len(items):
        raise InputError(f"{len(names)} names given for {len(items)} items")
    if landmarks is not None:
        if isinstance(landmarks, Mapping) or not isinstance(landmarks, Sequence):
            raise InputError("landmarks must be a list with one {label: parameter} mapping "
                             "(or None) per curve")
        if len(landmarks) != len(items):
            raise InputError(f"landmarks are given for {len(landmarks)} curves but the "
                             f"{what} has {len(items)}")
    if any(is_parts_item(item) for item in items):
        return _parts_collection(items, names, landmarks, closed, allow_parts, what)
    clip_flags = [_is_clip(item) for item in items]
    clips = all(clip_flags)
    if any(clip_flags) and not clips:
        raise InputError(f"the {what} mixes motion clips and curves; use one kind")
    if clips:
        if closed:
            raise InputError("motion clips are open curves in joint space; drop closed=True")
        from .motions import clip_curves

        curves = clip_curves(items, names)
    else:
        curves = [_as_curve(item, closed, name) for item, name in zip(items, names,
                                                                     strict=True)]
    first = curves[0]
    for curve, name in zip(curves, names, strict=True):
        if curve.closed != first.closed:
            raise InputError(f"the {what} mixes open and closed curves ({names[0]} is "
                             f"{'closed' if first.closed else 'open'}, {name} is not)")
        if curve.dim != first.dim:
            raise InputError(f"the {what} mixes dimensions: {names[0]} is {first.dim}-D, "
                             f"{name} is {curve.dim}-D")
        if curve.closed and len(np.unique(curve.points, axis=0)) < 3:
            raise InputError(f"{name}: a closed curve needs at least 3 distinct points, got "
                             f"{len(np.unique(curve.points, axis=0))}")
    given = landmarks if landmarks is not None else [None] * len(curves)
    labels = tuple(_check_labels(lab, c, name)
                   for lab, c, name in zip(given, curves, names, strict=True))
    keys = tuple(curve_key(c, lab) for c, lab in zip(curves, labels, strict=True))
    return Collection(curves=tuple(curves), labels=labels, keys=keys, names=names,
                      clips=clips)


def _parts_collection(items, names, landmarks, closed, allow_parts: bool,
                      what: str) -> Collection:
    """A collection of shapes of several parts (single curves among them: one part)."""
    several = next(name for item, name in zip(items, names, strict=True)
                   if is_parts_item(item))
    if not allow_parts:
        raise InputError(f"{several} is a shape of several parts: the {what} can use "
                         "distances and nearest neighbours of such shapes, not this "
                         "(give it one curve per item)")
    if landmarks is not None and any(lab for lab in landmarks):
        raise InputError(f"landmark labels are per curve, and {several} is a shape of "
                         "several parts: match such shapes without labels")
    out = []
    for item, name in zip(items, names, strict=True):
        if _is_clip(item):
            raise InputError(f"the {what} mixes motion clips and shapes of several parts")
        if not isinstance(item, Curve | PartsItem) and not is_parts_item(item):
            item = _as_curve(item, closed, name)
        out.append(_as_parts_item(item, name))
    first = out[0]
    for item, name in zip(out, names, strict=True):
        if item.dim != first.dim:
            raise InputError(f"the {what} mixes dimensions: {names[0]} is {first.dim}-D, "
                             f"{name} is {item.dim}-D")
    labels: tuple[dict[str, float], ...] = tuple({} for _ in out)
    keys = tuple(curve_key(c, {}) for c in out)
    return Collection(curves=tuple(out), labels=labels, keys=keys, names=names, parts=True)


def pair_landmarks(source: Mapping[str, float], target: Mapping[str, float]) -> np.ndarray:
    """``(L, 2)`` pairs ``(s_source, s_target)`` for the labels both carry, by ``s_source``."""
    common = [k for k in source if k in target]
    if not common:
        return np.zeros((0, 2))
    pairs = np.array([(source[k], target[k]) for k in common], dtype=float)
    return pairs[np.argsort(pairs[:, 0], kind="stable")]


#: distinct label orders up to which the crossing check of hard landmarks is remembered
#: per pair of orders (at most this squared answers held)
_ORDERS_REMEMBERED = 1000


def _label_order(labels: Mapping[str, float]) -> tuple:
    """The labels by parameter, those at one parameter grouped: all a crossing depends on."""
    groups: dict[float, list[str]] = {}
    for name, s in labels.items():
        groups.setdefault(s, []).append(name)
    return tuple(tuple(sorted(groups[s])) for s in sorted(groups))


def check_hard_pairs(collection: Collection, options: SolveOptions, pairs) -> None:
    """Hard landmarks must not cross in any pair to be solved: said before any work.

    ``pairs`` is an iterable of ``(source, target)`` or a pair table
    (``collections/pairs.py``). Whether two curves' landmarks cross depends only on the
    order of their labels, so a table is asked for one pair per pair of label orders it
    joins (:meth:`~morph_app.collections.pairs.PairTable.group_pairs`: for a distance
    matrix, ``O(orders²)`` pairs whatever the number of items), and answers are remembered
    per pair of orders.
    """
    if options.landmark_mode is not LandmarkMode.HARD:
        return
    orders = [_label_order(lab) for lab in collection.labels]
    distinct = {order: k for k, order in enumerate(dict.fromkeys(orders))}
    if hasattr(pairs, "group_pairs"):
        pairs = pairs.group_pairs([distinct[o] for o in orders])
    memo: dict | None = {} if len(distinct) <= _ORDERS_REMEMBERED else None
    for i, j in pairs:
        key = (orders[i], orders[j])
        crossed = memo.get(key) if memo is not None else None
        if crossed is None:
            lm = pair_landmarks(collection.labels[i], collection.labels[j])
            crossed = bool(len(lm) > 1 and crossing_pairs(lm, closed=collection.closed))
            if memo is not None:
                memo[key] = crossed
        if crossed:
            raise InputError(f"hard landmarks of {collection.names[i]} and "
                             f"{collection.names[j]} are in different orders, so no warp "
                             "honours them all; use soft landmarks or fix the labels")


class DuplicateCurvesWarning(UserWarning):
    """Some items of a collection are the same curve (their distances are 0)."""


def duplicate_groups(collection: Collection) -> list[tuple[str, ...]]:
    """Names of the items that share their points (and closedness), groups of two or more."""
    groups: dict[str, list[str]] = {}
    for curve, name in zip(collection.curves, collection.names, strict=True):
        groups.setdefault(curve_key(curve, {}), []).append(name)
    return [tuple(g) for g in groups.values() if len(g) > 1]


def warn_duplicates(collection: Collection, stacklevel: int = 3) -> None:
    """Say (a :class:`DuplicateCurvesWarning`) which items are the same curve."""
    groups = duplicate_groups(collection)
    if groups:
        import warnings

        said = "; ".join(" = ".join(g) for g in groups[:5])
        more = f" and {len(groups) - 5} more groups" if len(groups) > 5 else ""
        warnings.warn(f"identical curves in the collection: {said}{more}",
                      DuplicateCurvesWarning, stacklevel=stacklevel)


class OpenOutlinesWarning(UserWarning):
    """Every curve ends where it starts but the collection is matched as open curves."""


def looks_closed(curve: Curve) -> bool:
    """Whether an open curve ends where it starts: the gap from its last point back to its
    first is at most twice its median step (an outline whose closing segment is implied)."""
    pts = curve.points
    if curve.closed or len(pts) < 4:
        return False
    steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    return bool(np.linalg.norm(pts[-1] - pts[0]) <= 2.0 * np.median(steps))


def warn_open_outlines(collection: Collection, stacklevel: int = 3) -> None:
    """Warn when every item of an open collection looks like a closed outline (closed=True,
    ``--closed``, gives the distances of closed curves: seed and rotation searched)."""
    if collection.clips or collection.parts or collection.closed or len(collection) < 2:
        return
    if all(looks_closed(c) for c in collection.curves):
        import warnings

        warnings.warn(f"all {len(collection)} curves end where they start, like closed "
                      "outlines, but are matched as open curves; pass closed=True (the CLI: "
                      "--closed) for the distances of closed curves", OpenOutlinesWarning,
                      stacklevel=stacklevel)
