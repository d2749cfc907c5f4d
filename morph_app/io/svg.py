"""SVG shapes in and out, with svgelements.

Import applies group and element transforms and the root viewBox (svgelements composes
them into each shape's matrix), reads ``path``, ``polyline``, ``polygon``, ``circle``,
``ellipse``, ``rect`` and ``line``, and negates y (``y ↦ −y``, no offset) so that a shape
drawn upright in SVG's y-down page stands upright in the curve's y-up coordinates. A shape
made only of straight segments keeps exactly its vertices; one with curved segments is
sampled uniformly in arc length, each sample evaluated on the true curve.

:func:`curve_from_svg` reads one shape's first subpath as a Curve; :func:`shape_from_svg`
reads every subpath of every shape as the parts of one drawing (:class:`ShapeParts`), with
holes known by the fill rule (``evenodd``, or ``nonzero`` winding) and every closed part
oriented the same way: outlines counter-clockwise, holes clockwise (in y-up coordinates).
"""

from __future__ import annotations

import io
import warnings
from dataclasses import dataclass

import numpy as np
import svgelements as se

from ..core.curve import Curve
from ..core.errors import InputError
from ..core.options import check_int
from .svg_safety import check_svg_bytes

__all__ = ["curve_from_svg", "curve_to_svg", "svg_shapes", "shape_from_svg", "shape_to_svg",
           "ShapeParts",
           "MAX_SVG_SAMPLES", "MAX_SVG_PARTS"]

# the marker our writer puts on <svg>: coordinates are the curve's own, the viewBox is only
# a frame around them, so the loader undoes the viewBox translation (exact round trips)
_MARKER = "data-morph-app-coordinates"
_CLOSED_TYPES = (se.Polygon, se.Circle, se.Ellipse, se.Rect)
MAX_SVG_SAMPLES = 100_000  # points sampled on a curved shape
MAX_SVG_PARTS = 1000       # subpaths read as parts of one drawing


def svg_shapes(data: bytes) -> list:
    """The drawable shapes of an SVG document (after the safety pass), in document order."""
    root = check_svg_bytes(data)
    try:
        doc = se.SVG.parse(io.BytesIO(data), reify=True, on_error="ignore")
        shapes = [e for e in doc.elements() if isinstance(e, se.Shape)]
    except Exception as exc:  # svgelements raises many kinds on bad input
        raise InputError(f"cannot read the SVG ({type(exc).__name__}: {exc})") from None
    shapes = [s for s in shapes if _drawing_segments(s)]
    if _MARKER in root.attributes:
        _undo_viewbox_offset(shapes, root.attributes.get("viewBox", ""))
    return shapes


def curve_from_svg(data: bytes, *, element=None, samples: int = 200) -> Curve:
    """Read one shape of an SVG document as a Curve (see the module docstring).

    Parameters
    ----------
    data : bytes
        The SVG file's contents.
    element : str or int, optional
        The shape's ``id`` or its index among the document's shapes; default the first.
    samples : int
        Number of points, uniform in arc length, for shapes with curved segments.
    """
    samples = check_int("svg_samples", samples, 3, MAX_SVG_SAMPLES)
    shapes = svg_shapes(data)
    if not shapes:
        raise InputError("no shapes (path, polyline, polygon, circle, ellipse, rect) in the SVG")
    shape = _choose(shapes, element)
    segments = _drawing_segments(shape)
    n_moves = sum(isinstance(s, se.Move) for s in se.Path(shape).segments(transformed=False))
    if n_moves > 1:
        warnings.warn(f"SVG shape {shape.id or ''!r} has {n_moves} subpaths; using the first that "
                      "draws a line (every part: morph_app.io.load_shape)",
                      stacklevel=3)
    closed = isinstance(shape, _CLOSED_TYPES) or any(isinstance(s, se.Close) for s in segments)
    segments = [s for s in segments if not (isinstance(s, se.Close) and s.start == s.end)]
    if not segments:  # e.g. "M 10 10 Z": a point closed onto itself
        which = f"shape {shape.id!r}" if shape.id else "shape"
        raise InputError(f"the SVG {which} is a single point, not a curve")
    if all(isinstance(s, se.Linear) for s in segments):
        pts = np.array([segments[0].start] + [s.end for s in segments], dtype=float)
    else:
        pts = _sample_uniform(segments, samples, closed)
    pts[:, 1] = -pts[:, 1]
    return Curve(pts, closed=closed)


def curve_to_svg(curve: Curve) -> str:
    """One ``<path>`` (y negated back) in an ``<svg>`` whose viewBox fits it with a margin."""
    if curve.dim != 2:
        raise InputError(f"SVG holds 2-D curves only; this curve is {curve.dim}-D")
    pts = curve.points * np.array([1.0, -1.0])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    margin = 0.05 * max(float(np.max(hi - lo)), 1e-9)
    lo, size = (lo - margin).tolist(), ((hi - lo) + 2 * margin).tolist()
    d = "M " + " L ".join(f"{x!r} {y!r}" for x, y in pts.tolist())
    if curve.closed:
        d += " Z"
    stroke = max(max(size) / 200.0, 1e-12)
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<svg xmlns="http://www.w3.org/2000/svg" {_MARKER}="user" '
        f'viewBox="{lo[0]!r} {lo[1]!r} {size[0]!r} {size[1]!r}" '
        f'width="{size[0]!r}" height="{size[1]!r}">\n'
        f'  <path id="curve" fill="none" stroke="black" stroke-width="{stroke!r}" d="{d}"/>\n'
        "</svg>\n"
    )


@dataclass(frozen=True)
class ShapeParts:
    """The parts of one drawing: outlines, holes and open strokes.

    Attributes
    ----------
    parts : list of Curve
        Every subpath that draws a line, in document order (shape by shape, subpath by
        subpath). Closed outlines run counter-clockwise, holes clockwise (y up).
    holes : list of bool
        Whether each part is a hole of its filled shape (by its fill rule).
    elements : list of int
        Index, among the document's shapes, of the shape each part comes from.
    """

    parts: list
    holes: list
    elements: list

    def __len__(self) -> int:
        return len(self.parts)


def shape_from_svg(data: bytes, *, samples: int = 200) -> ShapeParts:
    """Read every subpath of every shape of an SVG document as parts of one drawing.

    Parameters
    ----------
    data : bytes
        The SVG file's contents.
    samples : int
        Points per part, uniform in arc length, for parts with curved segments.

    Returns
    -------
    ShapeParts
        A subpath inside an odd number of its shape's other subpaths (``evenodd``), or one
        that cancels the winding around it (``nonzero``, the SVG default), is a hole; an
        unfilled shape (``fill="none"``) has no holes. Subpaths of zero length are skipped.
    """
    samples = check_int("svg_samples", samples, 3, MAX_SVG_SAMPLES)
    shapes = svg_shapes(data)
    if not shapes:
        raise InputError("no shapes (path, polyline, polygon, circle, ellipse, rect) in the SVG")
    parts: list = []
    holes: list = []
    elements: list = []
    for index, shape in enumerate(shapes):
        curves = [c for c in (_subpath_curve(segs, shape, samples)
                              for segs in _subpaths(shape)) if c is not None]
        if len(parts) + len(curves) > MAX_SVG_PARTS:
            raise InputError(f"the SVG has more than {MAX_SVG_PARTS} parts (subpaths)")
        flags = _hole_flags(curves, _fill_rule(shape)) if _filled(shape) else [False] * len(curves)
        for curve, hole in zip(curves, flags, strict=True):
            if curve.closed and (_signed_area(curve.points) > 0) == hole:
                curve = curve.reversed()  # outlines counter-clockwise, holes clockwise
            parts.append(curve)
            holes.append(bool(hole))
            elements.append(index)
    if not parts:
        raise InputError("the SVG's shapes draw no line (every subpath is a single point)")
    return ShapeParts(parts=parts, holes=holes, elements=elements)


def _subpaths(shape) -> list[list]:
    """The transformed segments of each subpath of ``shape`` (Move segments dropped)."""
    try:
        segs = list(se.Path(shape).segments(transformed=True))
    except Exception:  # a degenerate shape: nothing to read
        return []
    out: list[list] = [[]]
    for s in segs:
        if isinstance(s, se.Move):
            if out[-1]:
                out.append([])
            continue
        if s.start is None or s.end is None:
            continue
        out[-1].append(s)
    return [o for o in out if o]


def _subpath_curve(segments: list, shape, samples: int) -> Curve | None:
    """One subpath as a y-up Curve, or None when it draws no line."""
    closed = isinstance(shape, _CLOSED_TYPES) or any(isinstance(s, se.Close) for s in segments)
    segments = [s for s in segments if not (isinstance(s, se.Close) and s.start == s.end)]
    if not segments:
        return None
    try:
        if all(isinstance(s, se.Linear) for s in segments):
            pts = np.array([segments[0].start] + [s.end for s in segments], dtype=float)
        else:
            pts = _sample_uniform(segments, samples, closed)
        pts[:, 1] = -pts[:, 1]
        return Curve(pts, closed=closed and len(pts) > 2)
    except InputError:
        return None  # a subpath of zero length


def _filled(shape) -> bool:
    fill = getattr(shape, "fill", None)
    return fill is not None and getattr(fill, "value", None) is not None


def _fill_rule(shape) -> str:
    rule = str(shape.values.get("fill-rule", "nonzero")).strip().lower()
    return "evenodd" if rule == "evenodd" else "nonzero"


def _hole_flags(curves: list, rule: str) -> list[bool]:
    """Whether each closed curve bounds a hole of the shape drawn with fill ``rule``."""
    closed = [c for c in curves if c.closed]
    out = []
    for c in curves:
        if not c.closed:
            out.append(False)
            continue
        probe = 0.5 * (c.points[0] + c.points[1])
        around = sum(_winding(o.points, probe) for o in closed if o is not c)
        if rule == "evenodd":
            out.append(around % 2 == 1)
        else:
            own = 1 if _signed_area(c.points) > 0 else -1
            out.append(around != 0 and around + own == 0)
    return out


def _signed_area(points: np.ndarray) -> float:
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _winding(polygon: np.ndarray, point: np.ndarray) -> int:
    """Winding number of the closed polygon around ``point`` (crossings of a ray to +x)."""
    a = polygon - point
    b = np.roll(a, -1, axis=0)
    cross = a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]
    up = (a[:, 1] <= 0) & (b[:, 1] > 0) & (cross > 0)
    down = (a[:, 1] > 0) & (b[:, 1] <= 0) & (cross < 0)
    return int(up.sum() - down.sum())


def shape_to_svg(parts) -> str:
    """A drawing of several parts: the closed ones as one even-odd filled ``<path>`` (holes
    stay holes), each open one as a stroked ``<path>``; y negated back, as
    :func:`curve_to_svg`. :func:`shape_from_svg` reads it back part for part (the closed
    parts first, in their order, then the open ones)."""
    parts = list(parts)
    if not parts or any(not isinstance(c, Curve) or c.dim != 2 for c in parts):
        raise InputError("shape_to_svg needs a non-empty list of 2-D Curves")
    flipped = [c.points * np.array([1.0, -1.0]) for c in parts]
    everything = np.vstack(flipped)
    lo, hi = everything.min(axis=0), everything.max(axis=0)
    margin = 0.05 * max(float(np.max(hi - lo)), 1e-9)
    lo, size = (lo - margin).tolist(), ((hi - lo) + 2 * margin).tolist()
    stroke = max(max(size) / 200.0, 1e-12)

    def d(pts, closed):
        return "M " + " L ".join(f"{x!r} {y!r}" for x, y in pts.tolist()) + (" Z" if closed
                                                                              else "")

    shut = " ".join(d(p, True) for p, c in zip(flipped, parts, strict=True) if c.closed)
    body = []
    if shut:
        body.append(f'  <path id="parts" fill="black" fill-rule="evenodd" d="{shut}"/>')
    for k, (p, c) in enumerate(zip(flipped, parts, strict=True)):
        if not c.closed:
            body.append(f'  <path id="stroke-{k}" fill="none" stroke="black" '
                        f'stroke-width="{stroke!r}" d="{d(p, False)}"/>')
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            f'<svg xmlns="http://www.w3.org/2000/svg" {_MARKER}="user" '
            f'viewBox="{lo[0]!r} {lo[1]!r} {size[0]!r} {size[1]!r}" '
            f'width="{size[0]!r}" height="{size[1]!r}">\n' + "\n".join(body) + "\n</svg>\n")


# -- helpers --------------------------------------------------------------------------
def _drawing_segments(shape) -> list:
    """The segments of the shape's first subpath that draws something (transformed),
    without Move segments."""
    try:
        segs = list(se.Path(shape).segments(transformed=True))
    except Exception:  # a degenerate shape: skip it
        return []
    out: list = []
    point: list = []
    for s in segs:
        if isinstance(s, se.Move):
            if out:
                break
            continue
        if s.start is None or s.end is None:
            continue
        if isinstance(s, se.Close) and s.start == s.end and not out:
            # "M x y Z": a subpath of one point draws nothing, the next one counts (kept
            # aside, so a shape that is only a point is still called one)
            point = point or [s]
            continue
        out.append(s)
    if not out:
        out = point
    pts = np.array([[*s.start] for s in out] + [[*s.end] for s in out[-1:]], dtype=float)
    if len(pts) < 2 or not np.all(np.isfinite(pts)):
        return []
    return out


def _choose(shapes: list, element):
    if element is None:
        return shapes[0]
    if isinstance(element, bool) or not isinstance(element, int | str):
        raise InputError(f"svg_element must be an id (str) or an index (int), got {element!r}")
    if isinstance(element, int):
        if not -len(shapes) <= element < len(shapes):
            raise InputError(f"shape index {element} out of range: the SVG has "
                             f"{len(shapes)} shape(s)")
        return shapes[element]
    for s in shapes:
        if s.id == element:
            return s
    ids = [s.id for s in shapes if s.id]
    listed = ", ".join(repr(i) for i in ids[:20]) or "none have an id"
    raise InputError(f"no shape with id {element!r}; available ids: {listed}")


def _sample_uniform(segments: list, samples: int, closed: bool) -> np.ndarray:
    """``samples`` points uniform in arc length, each evaluated on its true segment.

    A dense polyline (nodes at known segment parameters) gives the arc length; each target
    arc length is located on it and mapped back to its segment's own parameter.
    """
    lengths = _segment_lengths(segments)
    total = lengths.sum()
    if not np.isfinite(total) or total <= 0:
        raise InputError("the SVG shape has zero length")
    idx_parts: list[np.ndarray] = []
    t_parts: list[np.ndarray] = []
    for k, (s, ell) in enumerate(zip(segments, lengths, strict=True)):
        m = 1 if isinstance(s, se.Linear) else int(np.clip(np.ceil(8 * samples * ell / total),
                                                           16, 4000))
        idx_parts.append(np.full(m, k))
        t_parts.append(np.arange(m) / m)
    idx_parts.append(np.array([len(segments) - 1]))
    t_parts.append(np.array([1.0]))
    seg_idx, seg_t = np.concatenate(idx_parts).astype(int), np.concatenate(t_parts)
    dense = _evaluate(segments, seg_idx, seg_t)
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    if not (np.isfinite(cum[-1]) and cum[-1] > 0):
        raise InputError("the SVG shape has zero length")
    targets = np.linspace(0.0, cum[-1], samples, endpoint=not closed)
    j = np.clip(np.searchsorted(cum, targets, side="right") - 1, 0, len(cum) - 2)
    span = cum[j + 1] - cum[j]
    frac = np.where(span > 0, (targets - cum[j]) / np.where(span > 0, span, 1.0), 0.0)
    same = seg_idx[j + 1] == seg_idx[j]
    t_end = np.where(same, seg_t[j + 1], 1.0)
    t = seg_t[j] + frac * (t_end - seg_t[j])
    return _evaluate(segments, seg_idx[j], t)


_PROBE_T = np.linspace(0.0, 1.0, 17)


def _segment_lengths(segments: list) -> np.ndarray:
    """Lengths of the segments: exact for lines, a 16-chord polyline for curves.

    They only share out the dense samples among segments; svgelements' own ``length()``
    integrates adaptively and costs milliseconds a segment (minutes for a large drawing).
    """
    out = np.empty(len(segments))
    for k, s in enumerate(segments):
        if isinstance(s, se.Linear):
            out[k] = float(np.hypot(s.end[0] - s.start[0], s.end[1] - s.start[1]))
        else:
            pts = np.asarray(s.npoint(_PROBE_T), dtype=float)
            out[k] = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    return out


def _evaluate(segments: list, idx: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points ``segments[idx[i]]`` at ``t[i]``; ``idx`` runs through each segment in turn."""
    out = np.empty((len(idx), 2))
    starts = np.flatnonzero(np.r_[True, idx[1:] != idx[:-1]])
    ends = np.r_[starts[1:], len(idx)]
    for a, b in zip(starts.tolist(), ends.tolist(), strict=True):
        out[a:b] = np.asarray(segments[idx[a]].npoint(t[a:b]), dtype=float)
    return out


def _undo_viewbox_offset(shapes: list, viewbox: str) -> None:
    try:
        min_x, min_y = (float(v) for v in viewbox.replace(",", " ").split()[:2])
    except ValueError:
        return
    for s in shapes:
        s *= se.Matrix(f"translate({min_x!r}, {min_y!r})")
