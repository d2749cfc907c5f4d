"""The landmark audit of shapes of several parts: counts and costs per pair of parts.

A part landmark ``((i, s0), (j, s1))`` belongs to one pair of parts — it pins source part
``i`` to target part ``j`` (:func:`~morph_app.core.parts.match_shapes`) and enters only
that pair's match. So a pair's landmarks are audited against that pair's match alone
(:func:`~morph_app.core.audit.audit_landmarks` on the two parts, same settings: what each
landmark costs in the pair's optimal energy, how well it is met, whether it contradicts
the two parts' shapes), and the counts are per part.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .audit import LandmarkAudit, audit_landmarks
from .errors import InputError
from .options import resolve_options
from .parts import check_pairing
from .problem import as_curve

__all__ = ["PartAudit", "ShapeAudit", "audit_shape_landmarks"]


@dataclass(frozen=True)
class PartAudit:
    """The audit of one pair of parts' landmarks.

    Attributes
    ----------
    source_part, target_part : int
        The pair: source part ``i`` becomes target part ``j``.
    rows : tuple of int
        Positions, in the landmark list given, of this pair's landmarks (the order of
        ``audit.rows``).
    audit : LandmarkAudit
        :func:`~morph_app.core.audit.audit_landmarks` of the two parts with these
        landmarks (``audit.rows[k]`` is landmark ``rows[k]``).
    """

    source_part: int
    target_part: int
    rows: tuple
    audit: LandmarkAudit

    @property
    def pair(self) -> tuple[int, int]:
        return (self.source_part, self.target_part)

    @property
    def count(self) -> int:
        """How many landmarks the pair has."""
        return len(self.rows)

    @property
    def costs(self) -> np.ndarray:
        """(count,) costs of the pair's landmarks, in ``rows`` order."""
        return self.audit.costs

    @property
    def total_cost(self) -> float:
        """The sum of the pair's landmark costs."""
        return float(self.audit.costs.sum())


@dataclass(frozen=True)
class ShapeAudit:
    """What :func:`audit_shape_landmarks` returns: one :class:`PartAudit` per pair of parts
    that has landmarks, by source part (then target part).

    Attributes
    ----------
    parts : tuple of PartAudit
    n_landmarks : int
        How many part landmarks were given.
    """

    parts: tuple
    n_landmarks: int

    def __len__(self) -> int:
        return len(self.parts)

    def __iter__(self):
        return iter(self.parts)

    def for_pair(self, pair) -> PartAudit | None:
        """The audit of pair ``(i, j)``, or None when it has no landmarks."""
        pair = tuple(pair)
        return next((p for p in self.parts if p.pair == pair), None)

    def counts(self) -> dict:
        """``{(i, j): number of landmarks}`` of the pairs that have any."""
        return {p.pair: p.count for p in self.parts}

    @property
    def costs(self) -> np.ndarray:
        """(L,) the landmarks' costs in the order given (each within its pair's match)."""
        out = np.zeros(self.n_landmarks)
        for p in self.parts:
            out[list(p.rows)] = p.costs
        return out

    @property
    def contradictory(self) -> list[int]:
        """Positions (in the order given) of the landmarks flagged contradictory."""
        return sorted(p.rows[k] for p in self.parts for k in p.audit.contradictory)

    def as_dict(self) -> dict:
        """JSON-ready: per pair its parts, landmark positions and audit."""
        return {"pairs": [{"pair": list(p.pair), "landmarks": list(p.rows),
                           "count": p.count, "total_cost": p.total_cost,
                           "audit": p.audit.as_dict()} for p in self.parts]}

    def table(self) -> str:
        """Plain text: a heading per pair of parts, then its audit's table."""
        blocks = []
        for p in self.parts:
            blocks.append(f"source part {p.source_part} -> target part {p.target_part}: "
                          f"{p.count} landmark{'s' if p.count != 1 else ''}, cost "
                          f"{p.total_cost:.5f}\n{p.audit.table()}")
        return "\n\n".join(blocks) if blocks else "no part landmarks"


def audit_shape_landmarks(source_parts, target_parts, landmarks, *, options=None,
                          jobs: int | None = None, cancel=None, **settings) -> ShapeAudit:
    """Audit part landmarks pair by pair of parts (see the module docstring).

    Parameters
    ----------
    source_parts, target_parts : sequence of Curve or (N, d) array_like
        The parts of each shape, as for :func:`~morph_app.core.parts.match_shapes`.
    landmarks : (L, 2, 2) array_like
        Rows ``((i, s0), (j, s1))``.
    options : SolveOptions, optional
        Settings of every pair's match (or as keywords, those of ``match``); as in
        ``match_shapes`` rotation is off unless asked for.
    jobs, cancel
        As for :func:`~morph_app.core.audit.audit_landmarks`.

    Returns
    -------
    ShapeAudit

    Raises
    ------
    InputError
        Bad parts, part numbers, parameters or settings (before any solve).

    Examples
    --------
    >>> import numpy as np, morph_app as ma
    >>> t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    >>> ring = lambda r, y: ma.Curve(np.c_[r * np.cos(t), y + r * np.sin(t)], closed=True)
    >>> a, b = [ring(2, 0), ring(0.5, 1)], [ring(2.2, 0), ring(0.6, 1)]
    >>> audit = audit_shape_landmarks(a, b, [((1, 0.0), (1, 0.0))], n_samples=40)
    >>> audit.counts()
    {(1, 1): 1}
    """
    sources = _parts(source_parts, "source")
    targets = _parts(target_parts, "target")
    opts = resolve_options(options, settings)
    if opts.rotation is None:  # as match_shapes: parts keep their orientation
        opts = replace(opts, rotation=False)
    try:
        rows = np.asarray(landmarks, dtype=float).reshape(-1, 2, 2)
    except (TypeError, ValueError):
        raise InputError("part landmarks must be rows ((part, s0), (part, s1)) of "
                         "numbers") from None
    check_pairing((), rows if len(rows) else None, len(sources), len(targets))
    groups: dict = {}
    for k, ((i, _), (j, _)) in enumerate(rows.tolist()):
        groups.setdefault((int(i), int(j)), []).append(k)
    out = []
    for (i, j) in sorted(groups):
        where = groups[(i, j)]
        pairs = rows[where][:, :, 1]               # (count, 2): s0, s1
        try:
            audit = audit_landmarks(sources[i], targets[j], pairs, options=opts, jobs=jobs,
                                    cancel=cancel)
        except InputError as exc:
            raise InputError(f"source part {i} -> target part {j}: {exc}") from None
        out.append(PartAudit(source_part=i, target_part=j, rows=tuple(where), audit=audit))
    return ShapeAudit(parts=tuple(out), n_landmarks=len(rows))


def _parts(parts, which: str) -> list:
    if isinstance(parts, np.ndarray) or not hasattr(parts, "__len__") or len(parts) == 0:
        raise InputError(f"{which}_parts must be a non-empty sequence of curves")
    return [as_curve(p, f"{which} part {k}") for k, p in enumerate(parts)]
