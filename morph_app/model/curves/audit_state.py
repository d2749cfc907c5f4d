"""The landmark audit as the app shows it: a request per solve, a row per pair (Qt-free).

After each (full, not preview) solve the app audits the solve's matched pairs in the
background (:func:`morph_app.core.audit.audit_landmarks`, same settings as the solve) and
shows a cost bar beside each pair. :class:`AuditRequest` is the snapshot the job reads;
:func:`run_audit` turns it into an :class:`AuditView` whose rows are keyed by the
document's pair indices (unmatched pairs are not solved, so they have no row).

**The costliest-pair flag** (:func:`costliest_outlier`): the costliest pair is flagged when
it costs more than ``OUTLIER_RATIO`` (3) times the median cost of the other pairs *and* more
than ``OUTLIER_SHARE`` (10 %) of the solve's energy — far more than the others, and enough
to matter. It needs at least two pairs (one pair has nothing to be compared with). The
core's *contradictory* verdict (the pair against the shapes alone) is shown beside it.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...core.curve import Curve
from ...core.options import SolveOptions
from ..palette import label_for

__all__ = ["OUTLIER_RATIO", "OUTLIER_SHARE", "AuditRequest", "AuditRow", "AuditView",
           "audit_request", "costliest_outlier", "run_audit"]

OUTLIER_RATIO = 3.0
OUTLIER_SHARE = 0.10


@dataclass(frozen=True)
class AuditRequest:
    """What to audit: the solve's curves, settings and matched pairs.

    Attributes
    ----------
    request_id : int
        The solve it follows (the views show an audit only for the result they show).
    source, target : Curve
    pairs : tuple of (s0, s1)
        The matched pairs, in document order.
    indices : tuple of int
        The document index of each pair.
    options : SolveOptions
        Exactly what the solve ran with.
    """

    request_id: int
    source: Curve
    target: Curve
    pairs: tuple[tuple[float, float], ...]
    indices: tuple[int, ...]
    options: SolveOptions


@dataclass(frozen=True)
class AuditRow:
    """One pair's line in the landmark list.

    Attributes
    ----------
    index : int
        Document index of the pair.
    cost, residual, share, cost_alone, residual_free : float
        The core's numbers (:class:`~morph_app.core.audit.PairAudit`).
    contradictory : bool
        The core's rule (the pair against the shapes alone).
    fraction : float
        ``cost / max(cost)`` in [0, 1]: the bar's length (0 when no pair costs anything).
    flagged : bool
        The costliest pair, when :func:`costliest_outlier` says it costs far more.
    """

    index: int
    cost: float
    residual: float
    share: float
    cost_alone: float
    residual_free: float
    contradictory: bool
    fraction: float
    flagged: bool

    def tooltip(self, energy: float) -> str:
        """The numbers behind the bar, and the rules."""
        pct = self.cost / energy if energy > 0 else 0.0
        lines = [f"pair {label_for(self.index)}: costs {self.cost:.5g} "
                 f"({pct:.0%} of the energy {energy:.5g})",
                 "cost = optimal energy with all pairs − without this pair",
                 f"residual |φ(s0) − s1| = {self.residual:.4f}, share of the landmark term "
                 f"{self.share:.0%}",
                 f"alone it costs {self.cost_alone:.5g}; the shapes alone send s0 "
                 f"{self.residual_free:.4f} away from s1"]
        if self.flagged:
            lines.append(f"flagged: costs more than {OUTLIER_RATIO:g}× the median of the "
                         f"other pairs and more than {OUTLIER_SHARE:.0%} of the energy")
        if self.contradictory:
            lines.append("contradictory: the shapes alone send s0 far from s1, and on its "
                         "own the pair raises the energy by more than half the landmark-free "
                         "energy — check where it is placed")
        return "\n".join(lines)


@dataclass(frozen=True)
class AuditView:
    """An audit as the landmark list shows it.

    Attributes
    ----------
    request_id : int
    pairs : tuple of (s0, s1)
        The pairs audited (the view is current while the document's matched pairs equal
        these).
    rows : dict
        Document pair index → :class:`AuditRow`.
    energy : float
        The energy with all pairs.
    seconds : float
    warnings : tuple of str
    """

    request_id: int
    pairs: tuple[tuple[float, float], ...]
    rows: dict[int, AuditRow]
    energy: float
    seconds: float
    warnings: tuple[str, ...] = ()

    def row(self, index: int) -> AuditRow | None:
        return self.rows.get(index)

    def flagged(self) -> int | None:
        """The document index of the flagged pair, or None."""
        return next((i for i, r in self.rows.items() if r.flagged), None)


def audit_request(output, doc_landmarks) -> AuditRequest | None:
    """The audit of a :class:`~morph_app.model.curves.solve.SolveOutput`, or None.

    None for a drag preview (coarse and soon replaced) and when the solve had no pairs.
    ``doc_landmarks`` are the document's pairs when the output arrives; the solve's pairs
    are its matched ones in order.
    """
    from .solve import request_options

    req = output.request
    if req.preview or not req.landmarks:
        return None
    indices = tuple(i for i, p in enumerate(doc_landmarks) if p.matched)
    current = tuple((doc_landmarks[i].s0, doc_landmarks[i].s1) for i in indices)
    if current != tuple(req.landmarks):
        return None  # the document moved on; its own solve will come
    return AuditRequest(request_id=output.request_id, source=req.source, target=req.target,
                        pairs=tuple(req.landmarks), indices=indices,
                        options=request_options(req))


def costliest_outlier(costs, energy: float) -> int | None:
    """Position of the costliest pair if it costs far more than the others, else None.

    Parameters
    ----------
    costs : (L,) array_like
        Each pair's cost.
    energy : float
        The optimal energy with all pairs.

    Returns
    -------
    int or None
        ``argmax(costs)`` when ``L ≥ 2``, ``max > OUTLIER_RATIO · median(others)`` and
        ``max > OUTLIER_SHARE · energy``.
    """
    c = np.asarray(costs, dtype=float).reshape(-1)
    if len(c) < 2:
        return None
    k = int(np.argmax(c))
    others = np.delete(c, k)
    top = c[k]
    if top > OUTLIER_RATIO * max(float(np.median(others)), 0.0) and top > OUTLIER_SHARE * energy:
        return k
    return None


def run_audit(request: AuditRequest, cancel=None,
              audit: Callable | None = None) -> AuditView:
    """Audit ``request`` (the job body's work); ``audit`` replaces the core's (tests)."""
    if audit is None:
        from ...core.audit import audit_landmarks

        audit = audit_landmarks
    result = audit(request.source, request.target, np.array(request.pairs, dtype=float),
                   options=request.options, cancel=cancel)
    costs = np.array([r.cost for r in result.rows], dtype=float)
    top = float(costs.max()) if len(costs) else 0.0
    flag = costliest_outlier(costs, result.energy)
    rows = {}
    for k, r in enumerate(result.rows):
        frac = max(r.cost, 0.0) / top if top > 0.0 else 0.0
        rows[request.indices[k]] = AuditRow(
            index=request.indices[k], cost=float(r.cost), residual=float(r.residual),
            share=float(r.share), cost_alone=float(r.cost_alone),
            residual_free=float(r.residual_free), contradictory=bool(r.contradictory),
            fraction=float(min(frac, 1.0)), flagged=flag == k)
    return AuditView(request_id=request.request_id, pairs=request.pairs, rows=rows,
                     energy=float(result.energy), seconds=float(result.seconds),
                     warnings=tuple(result.warnings))


# leave a core to the window and the solver process
AUDIT_JOBS = max(1, (os.cpu_count() or 2) - 1)


def run_audit_parallel(request: AuditRequest, cancel=None) -> AuditView:
    """:func:`run_audit` with the leave-one-out solves on :data:`AUDIT_JOBS` threads (what
    the app's background process runs: a module-level function, so it can be sent there)."""
    from ...core.audit import audit_landmarks

    return run_audit(request, cancel=cancel,
                     audit=functools.partial(audit_landmarks, jobs=AUDIT_JOBS))
