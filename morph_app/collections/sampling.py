"""How a collection's curves are sampled before their distances are solved (issue 34).

``match`` samples a curve evenly in its reference parameter (docs/design.md §2), so two
samplings of one outline are two curves to it: the DP's nodes are material points of each,
and where those of one fall between those of the other no grid path is exact. On MPEG-7
outlines with a point inserted on every edge — halfway on one copy, anywhere between 15 and
85 % on the other, the same polyline twice — the distance at the outlines' own 200 samples
is a median 0.172 (two different outlines of one class: 0.34; ``bench_sampling.py``).
``"arc-length"`` resamples every curve evenly in arc length to the grid's ``n_samples``
first (0.083 there) and carries each landmark label to the same material point; what it
gives up is the exact invariance under a re-seeded copy (rolled points sample the outline
at other arc positions), so it is a choice, not the default.
"""

from __future__ import annotations

from dataclasses import replace
from enum import StrEnum

from ..core.curve import Curve
from ..core.errors import InputError
from .inputs import Collection, PartsItem, curve_key

__all__ = ["Sampling", "resample_collection"]


class Sampling(StrEnum):
    """Which samples of each curve the distances are solved on."""

    AS_GIVEN = "as-given"      # the curve as given: its reference parameter (design §2)
    ARC_LENGTH = "arc-length"  # ``n_samples`` points evenly spaced in arc length


def resample_collection(coll: Collection, sampling: Sampling, n: int) -> Collection:
    """``coll`` with every curve (every part of a shape) resampled as ``sampling`` says.

    Parameters
    ----------
    coll : Collection
        Validated by :func:`~morph_app.collections.inputs.as_collection`.
    sampling : Sampling
        ``AS_GIVEN`` (the collection itself) or ``ARC_LENGTH``.
    n : int
        Points per resampled curve (the grid's ``n_samples``, so the grid's nodes are the
        resampled points).

    Returns
    -------
    Collection
        The same collection for ``AS_GIVEN``; else new curves, each label moved to the
        resampled curve's parameter of the same material point, and new keys (a cache
        keeps the two samplings apart).

    Raises
    ------
    InputError
        ``ARC_LENGTH`` on motion clips (their parameter is time, which the alignment
        warps), or where a curve cannot be resampled (named).
    """
    if sampling is Sampling.AS_GIVEN:
        return coll
    if coll.clips:
        raise InputError("arc-length sampling is for curves: motion clips are sampled in "
                         "time, which their alignment warps (sample them as given)")
    curves = tuple(_resampled_item(item, n, name)
                   for item, name in zip(coll.curves, coll.names, strict=True))
    labels = tuple(_moved_labels(item, lab)
                   for item, lab in zip(coll.curves, coll.labels, strict=True))
    keys = tuple(curve_key(c, lab) for c, lab in zip(curves, labels, strict=True))
    return replace(coll, curves=curves, labels=labels, keys=keys)


def _resampled_item(item, n: int, name: str):
    if isinstance(item, PartsItem):
        return PartsItem(tuple(_resampled_curve(part, n, name) for part in item.parts))
    return _resampled_curve(item, n, name)


def _resampled_curve(curve: Curve, n: int, name: str) -> Curve:
    try:
        return curve.resampled(n)
    except InputError as err:  # say which item
        raise InputError(f"{name}: {err}") from None


def _moved_labels(item, labels: dict[str, float]) -> dict[str, float]:
    if not labels:  # shapes of several parts carry none (as_collection)
        return labels
    to_arc = item.arclength_map()
    moved = {}
    for label, s in labels.items():
        t = float(to_arc(s))
        # a closed curve's parameter lives in [0, 1): its end is its start
        moved[label] = t % 1.0 if item.closed else min(max(t, 0.0), 1.0)
    return moved
