"""Updating a ``pg.ScatterPlotItem``'s points in place of ``setData``.

``setData`` rebuilds every point: it makes a new record array, wraps each brush, looks
every point's symbol up in the item's symbol atlas again and drops the cached spot items
(a thousand landmark markers: 5-10 ms, on every edit, in each view that shows them).
:func:`set_points` gives the item the same points, with the same record fields, and keeps
the atlas coordinates of the points whose look did not change: only a new look is looked
up. What it draws is what ``setData`` would draw (``tests/gui/common/test_scatter_points.py``
compares the records).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyqtgraph as pg

__all__ = ["set_points"]


def set_points(item: pg.ScatterPlotItem, pos: np.ndarray, data=None, brush=None) -> None:
    """What ``item.setData(pos=pos, data=data, brush=brush)`` does, reusing the looks of
    the points it shows.

    Parameters
    ----------
    item : pyqtgraph.ScatterPlotItem
        An item in pixel mode whose points have no symbol, size or pen of their own (the
        item's are used), as ``setData`` with these arguments leaves them.
    pos : (m, 2) array
        The points.
    data : sequence, optional
        Each point's data (``setData``'s ``data``).
    brush : list or object array of QBrush, optional
        Each point's brush; None: the item's brush for all.
    """
    pos = np.asarray(pos, dtype=float).reshape(-1, 2)
    old: Any = getattr(item, "data", None)
    if not _reusable(item, old, brush):
        kwargs = {} if brush is None else {"brush": brush}
        if data is not None:
            kwargs["data"] = data
        item.setData(pos=pos, **kwargs)
        return
    m = len(pos)
    # zeros, then None in the object fields: what np.empty gives (setData's), 20 times
    # quicker (np.empty fills a record array with object fields element by element)
    new: Any = np.zeros(m, dtype=old.dtype)
    for name in _OBJECT_FIELDS:
        new[name] = None
    new["x"] = pos[:, 0]
    new["y"] = pos[:, 1]
    new["size"] = -1
    new["visible"] = True
    if data is not None:
        if len(data) != m:
            raise ValueError(f"{len(data)} data for {m} points")
        new["data"] = data
    if brush is not None:
        if len(brush) != m:
            raise ValueError(f"{len(brush)} brushes for {m} points")
        # through fromiter: numpy looks into a list's every Qt object for a sequence
        new["brush"] = brush if isinstance(brush, np.ndarray) else \
            np.fromiter(brush, dtype=object, count=m)
    # the atlas coordinates of each look shown now (a look: the brush, the rest is the
    # item's); a point of a new look keeps w = 0, and updateSpots looks it up
    rects = old["sourceRect"]
    shown = rects["w"] != 0
    if brush is None:
        if m and np.any(shown):
            new["sourceRect"] = rects[np.argmax(shown)]
    elif m and np.any(shown):
        rect_of = {id(b): k for k, b in zip(np.flatnonzero(shown).tolist(),
                                            old["brush"][shown].tolist(), strict=True)}
        src = np.fromiter((rect_of.get(id(b), -1) for b in brush), np.int64, m)
        known = src >= 0
        new["sourceRect"][known] = rects[src[known]]
    old["item"][...] = None  # spot items refer to the old records (setData drops them too)
    item.data = new
    item.prepareGeometryChange()
    item.informViewBoundsChanged()
    item.bounds = [None, None]
    item.invalidate()
    item.updateSpots()
    item.sigPlotChanged.emit(item)


_OBJECT_FIELDS = ("symbol", "pen", "brush", "data", "item")


def _reusable(item, old: Any, brush) -> bool:
    """Whether the item's records are those :func:`set_points` knows how to keep."""
    if old is None or old.dtype.names is None or not hasattr(item, "fragmentAtlas"):
        return False
    names = set(old.dtype.names)
    if not {"x", "y", "size", "visible", "hovered", "sourceRect", *_OBJECT_FIELDS} <= names \
            or any(old.dtype[name] != np.dtype(object) for name in _OBJECT_FIELDS):
        return False
    opts = getattr(item, "opts", {})
    if not (opts.get("pxMode") and opts.get("useCache")) or opts.get("hoverable"):
        return False
    if not len(old):
        return True
    if not (np.all(old["size"] == -1) and _all_none(old["symbol"])
            and _all_none(old["pen"])):
        return False
    # the points had brushes of their own exactly when they get them now
    return _all_none(old["brush"]) == (brush is None)


def _all_none(values: Any) -> bool:
    """Whether every entry of an object array is None."""
    return values.tolist().count(None) == len(values)
