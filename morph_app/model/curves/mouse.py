"""Mouse interactions of the editing canvas as plain generators (Qt-free).

napari's habit (``layers/points/_points_mouse_bindings.py``): an interaction is a generator
called with the press event; it ``yield``s, receives each move event (``event = yield``),
and ends at the release. The canvas turns Qt mouse events into :class:`MouseEvent` values
in data coordinates and feeds them through a :class:`MouseDispatcher`; tests feed fake
events the same way and look at the document.

The generators talk to the canvas through a small context (see :class:`CanvasContext`):
``ctx.doc``, ``ctx.push(edit)``, ``ctx.preview(points)``, ``ctx.hit_marker(pos)`` and a few
settings. Nothing here imports Qt.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ...core.errors import InputError
from ..palette import label_for
from . import edits
from .document import Document
from .stroke import stroke_to_curve

__all__ = [
    "MouseEvent",
    "CanvasContext",
    "MouseDispatcher",
    "PolylineBuilder",
    "TOOLS",
    "freehand_stroke",
    "drag_marker",
    "add_landmark_drag",
    "partner_pair",
    "transform_drag",
]

TOOLS = ("edit", "draw", "polyline", "landmark", "move", "rotate", "scale", "start")


@dataclass
class MouseEvent:
    """A mouse event in data coordinates: ``type`` is "press", "move" or "release"."""

    type: str
    pos: tuple[float, float]
    button: str = "left"
    double: bool = False
    modifiers: frozenset = field(default_factory=frozenset)


class CanvasContext(Protocol):
    # read-only here (the canvas may compute them): the interactions never set them
    @property
    def doc(self) -> Document: ...

    @property
    def tool(self) -> str: ...

    @property
    def role(self) -> str:  # the curve being drawn/edited: "source" or "target"
        ...

    @property
    def closed(self) -> bool:  # whether newly drawn curves are closed
        ...

    @property
    def n_points(self) -> int: ...

    @property
    def smoothing(self) -> float: ...

    @property
    def pick_radius(self) -> float:  # in data units
        ...

    @property
    def selected_landmark(self) -> int | None:  # the pair selected in the list, if any
        ...

    def push(self, edit: edits.Edit) -> None: ...

    def preview(self, points) -> None: ...

    def hit_marker(self, pos) -> tuple[int, int] | None: ...

    def report(self, message: str) -> None: ...


Interaction = Generator[None, MouseEvent, None]


def _dist_to_curve(curve, pos) -> float:
    s = curve.project(pos)
    return float(np.linalg.norm(curve.sample([s])[0] - np.asarray(pos, dtype=float)))


def nearest_role(ctx: CanvasContext, pos, prefer: str | None = None) -> str | None:
    """The curve under ``pos`` (within the pick radius), or None."""
    best, best_d = None, math.inf
    for role in ("source", "target"):
        c = ctx.doc.curve(role)
        if c is None:
            continue
        d = _dist_to_curve(c, pos)
        if d < best_d or (d == best_d and role == prefer):
            best, best_d = role, d
    return best if best_d <= ctx.pick_radius else None


# -- interactions --------------------------------------------------------------------------
def freehand_stroke(ctx: CanvasContext, event: MouseEvent) -> Interaction:
    """Press, drag, release: the stroke becomes ``ctx.role``'s curve (smoothed, resampled)."""
    pts = [tuple(event.pos)]
    event = yield
    while event.type == "move":
        if tuple(event.pos) != pts[-1]:
            pts.append(tuple(event.pos))
            ctx.preview(pts)
        event = yield
    ctx.preview(None)
    if len(pts) < 3:
        ctx.report("stroke too short: press and drag to draw a curve")
        return
    try:
        curve = stroke_to_curve(pts, ctx.closed, ctx.n_points, ctx.smoothing)
    except InputError as exc:
        ctx.report(f"could not use the stroke: {exc}")
        return
    ctx.push(edits.set_curve(ctx.doc, ctx.role, curve, f"Draw {ctx.role}"))


def drag_marker(ctx: CanvasContext, event: MouseEvent, i: int, side: int) -> Interaction:
    """Drag marker ``side`` of pair ``i`` along its curve (one undo step for the drag).

    A click on the predicted partner of an unmatched pair, without moving, matches it
    where it is.
    """
    role = "source" if side == 0 else "target"
    curve = ctx.doc.curve(role)
    key = edits.new_merge_key()
    moved = False
    event = yield
    while event.type == "move":
        if curve is not None:
            s = curve.project(event.pos)
            ctx.push(edits.move_landmark(ctx.doc, i, side, s, key))
            moved = True
        event = yield
    if not moved and side == 1 and not ctx.doc.landmarks[i].matched:
        s1 = ctx.doc.pair_params(i)[1]
        ctx.push(edits.move_landmark(ctx.doc, i, 1, s1, key))


def partner_pair(ctx: CanvasContext) -> int | None:
    """The pair a click on the target places the partner of: the selected, else the newest."""
    n = len(ctx.doc.landmarks)
    i = ctx.selected_landmark
    if i is not None and 0 <= i < n:
        return i
    return n - 1 if n else None


def add_landmark_drag(ctx: CanvasContext, event: MouseEvent) -> Interaction:
    """Press on the source adds a pair there (partner predicted); dragging slides it.

    A press on the target places (or moves) the partner of the selected pair, or of the
    newest one, there; dragging slides it along the target.
    """
    src = ctx.doc.source
    if src is None:
        ctx.report("add a source curve first, then click on it to place a landmark")
        return
    if nearest_role(ctx, event.pos, prefer="source") == "target":
        yield from _place_partner(ctx, event)
        return
    if _dist_to_curve(src, event.pos) > ctx.pick_radius:
        ctx.report("click on the source curve to place a landmark (then on the target to "
                   "place its partner)")
        return
    key = edits.new_merge_key()
    ed = edits.add_landmark(ctx.doc, src.project(event.pos))
    ctx.push(edits.Edit(ed.kind, ed.text, ed.changes, key))
    i = len(ctx.doc.landmarks) - 1
    event = yield
    while event.type == "move":
        ctx.push(edits.move_landmark(ctx.doc, i, 0, src.project(event.pos), key))
        event = yield


def _place_partner(ctx: CanvasContext, event: MouseEvent) -> Interaction:
    tgt = ctx.doc.target
    i = partner_pair(ctx)
    if i is None:
        ctx.report("click on the source first to place a landmark, then here on the target "
                   "to place its partner")
        return
    key = edits.new_merge_key()
    ed = edits.move_landmark(ctx.doc, i, 1, tgt.project(event.pos), key)
    ctx.push(edits.Edit(ed.kind, f"Place partner of landmark {label_for(i)}", ed.changes, key))
    event = yield
    while event.type == "move":
        ctx.push(edits.move_landmark(ctx.doc, i, 1, tgt.project(event.pos), key))
        event = yield


def transform_drag(ctx: CanvasContext, event: MouseEvent, role: str, mode: str) -> Interaction:
    """Move, rotate (about the centroid) or scale (about the centroid) a whole curve."""
    base = ctx.doc.curve(role)
    if base is None:
        return
    c0 = base.centroid()
    p0 = np.asarray(event.pos, dtype=float)
    r0 = p0 - c0
    key = edits.new_merge_key()
    text = {"move": "Move", "rotate": "Rotate", "scale": "Scale"}[mode]
    event = yield
    while event.type == "move":
        p = np.asarray(event.pos, dtype=float)
        if mode == "move":
            ctx.push(edits.transform_curve(ctx.doc, role, base, None, p - p0, text, key))
        else:
            r = p - c0
            if np.linalg.norm(r0) > 1e-12 and np.linalg.norm(r) > 1e-12:
                if mode == "rotate":
                    ang = math.atan2(r[1], r[0]) - math.atan2(r0[1], r0[0])
                    m, off = edits.rotation_about(c0, ang)
                else:
                    m, off = edits.rotation_about(c0, 0.0,
                                                   float(np.linalg.norm(r) / np.linalg.norm(r0)))
                ctx.push(edits.transform_curve(ctx.doc, role, base, m, off, text, key))
        event = yield


def _click(ctx: CanvasContext, event: MouseEvent, action) -> Interaction:
    """A click-only tool: act at the press, swallow the drag."""
    action(event)
    event = yield
    while event.type == "move":
        event = yield


class PolylineBuilder:
    """Click-by-click drawing: each click adds a vertex; a double-click, a click on the
    first vertex or :meth:`finish` (Enter) ends the curve, Escape (:meth:`cancel`) drops it.
    """

    def __init__(self, ctx: CanvasContext):
        self.ctx = ctx
        self.points: list[tuple[float, float]] = []

    def click(self, pos, double: bool = False) -> None:
        pos = (float(pos[0]), float(pos[1]))
        if (len(self.points) >= 3
                and np.linalg.norm(np.subtract(pos, self.points[0])) <= self.ctx.pick_radius):
            self.finish(closed=True)
            return
        if not self.points or pos != self.points[-1]:
            self.points.append(pos)
        if double:
            self.finish()
            return
        self.ctx.preview(self.points)

    def finish(self, closed: bool | None = None) -> None:
        pts, self.points = self.points, []
        self.ctx.preview(None)
        if len(pts) < 2:
            if pts:
                self.ctx.report("a curve needs at least two clicked points")
            return
        closed = self.ctx.closed if closed is None else closed
        if closed and len(pts) < 3:
            self.ctx.report("a closed curve needs at least three clicked points")
            return
        try:
            curve = stroke_to_curve(pts, closed, self.ctx.n_points, 0.0)
        except InputError as exc:
            self.ctx.report(f"could not use the clicked points: {exc}")
            return
        self.ctx.push(edits.set_curve(self.ctx.doc, self.ctx.role, curve, f"Draw {self.ctx.role}"))

    def cancel(self) -> None:
        self.points = []
        self.ctx.preview(None)


class MouseDispatcher:
    """Routes press/move/release to the interaction the current tool and position pick."""

    def __init__(self, ctx: CanvasContext):
        self.ctx = ctx
        self.polyline = PolylineBuilder(ctx)
        self._active: Interaction | None = None
        self.on_finish: list = []  # called with no arguments when a drag ends

    @property
    def busy(self) -> bool:
        return self._active is not None

    def _start(self, event: MouseEvent) -> Interaction | None:
        ctx = self.ctx
        tool = ctx.tool
        if tool == "polyline":
            return _click(ctx, event, lambda e: self.polyline.click(e.pos, e.double))
        hit = ctx.hit_marker(event.pos) if tool in ("edit", "landmark") else None
        if hit is not None:
            return drag_marker(ctx, event, *hit)
        if tool == "draw":
            return freehand_stroke(ctx, event)
        if tool == "landmark":
            return add_landmark_drag(ctx, event)
        if tool in ("move", "rotate", "scale"):
            role = nearest_role(ctx, event.pos, prefer=ctx.role) or ctx.role
            return transform_drag(ctx, event, role, tool)
        if tool == "start":
            def act(e):
                role = nearest_role(ctx, e.pos, prefer=ctx.role)
                c = ctx.doc.curve(role) if role else None
                if c is None:
                    ctx.report("click on a closed curve to make that point its start")
                elif not c.closed:
                    ctx.report(f"the {role} curve is open: only closed curves have a movable start")
                else:
                    ctx.push(edits.set_start(ctx.doc, role, c.project(e.pos)))
            return _click(ctx, event, act)
        return None  # "edit" on empty space: the view pans

    def press(self, event: MouseEvent) -> bool:
        """Start an interaction; False if the press is not ours (let the view pan)."""
        self._active = None
        gen = self._start(event)
        if gen is None:
            return False
        try:
            next(gen)
        except StopIteration:
            return True
        self._active = gen
        return True

    def move(self, event: MouseEvent) -> None:
        if self._active is None:
            return
        try:
            self._active.send(event)
        except StopIteration:
            self._active = None

    def release(self, event: MouseEvent) -> None:
        gen, self._active = self._active, None
        if gen is None:
            return
        try:
            gen.send(event)
        except StopIteration:
            pass
        for cb in list(self.on_finish):
            cb()
