"""set_points gives a scatter item the records setData gives it (what is drawn), keeping the
atlas look-ups of the points it showed already."""

import numpy as np
import pyqtgraph as pg
import pytest

from morph_app.gui.common.scatter_points import set_points

FIELDS = ("x", "y", "size", "symbol", "pen", "brush", "visible", "data", "hovered")


def _records(item):
    d = item.data
    out = {name: d[name].tolist() for name in FIELDS if name not in ("pen", "brush")}
    out["pen"] = [id(p) if p is not None else None for p in d["pen"].tolist()]
    out["brush"] = [id(b) if b is not None else None for b in d["brush"].tolist()]
    out["sourceRect"] = d["sourceRect"].tolist()
    return out


def _check_same_as_set_data(item, pos, data=None, brush=None):
    set_points(item, pos, data=data, brush=brush)
    mine = _records(item)
    bounds = (item.dataBounds(0), item.dataBounds(1))
    assert all(w > 0 for _x, _y, w, _h in mine["sourceRect"])  # every look looked up
    kwargs = {"pos": pos}
    if data is not None:
        kwargs["data"] = data
    if brush is not None:
        kwargs["brush"] = brush
    item.setData(**kwargs)
    assert mine == _records(item)
    assert bounds == (item.dataBounds(0), item.dataBounds(1))


@pytest.fixture
def brushes():
    return [pg.mkBrush(int(v), 255 - int(v), 90) for v in np.linspace(0, 255, 12)]


def test_the_records_of_set_data_through_edits(qtbot, rng, brushes):
    item = pg.ScatterPlotItem(size=9, pxMode=True, pen=pg.mkPen("k"), symbol="t")
    pos = rng.normal(size=(40, 2))
    idx = np.arange(40)
    _check_same_as_set_data(item, pos, data=idx)
    _check_same_as_set_data(item, np.vstack([pos, [[0.5, 0.5]]]), data=np.arange(41))
    _check_same_as_set_data(item, np.delete(pos, 17, axis=0), data=np.arange(39))
    moved = pos.copy()
    moved[3] += 0.1
    _check_same_as_set_data(item, moved, data=idx)
    _check_same_as_set_data(item, np.zeros((0, 2)), data=np.arange(0))
    _check_same_as_set_data(item, pos, data=idx)


def test_per_point_brushes(qtbot, rng, brushes):
    item = pg.ScatterPlotItem(size=9, pxMode=True, pen=pg.mkPen("k"))
    pos = rng.normal(size=(12, 2))
    _check_same_as_set_data(item, pos, brush=list(brushes))
    new = [pg.mkBrush(1, 2, 3)] + brushes[1:]  # one look new, the others kept
    _check_same_as_set_data(item, pos, brush=new)
    _check_same_as_set_data(item, pos[:-1], brush=brushes[:-1])
    # from per-point brushes to the item's brush, and back
    _check_same_as_set_data(item, pos)
    _check_same_as_set_data(item, pos, brush=list(brushes))


def test_spot_items_follow_the_new_points(qtbot, rng):
    item = pg.ScatterPlotItem(size=9, pxMode=True)
    set_points(item, rng.normal(size=(5, 2)), data=np.arange(5))
    assert [int(s.data()) for s in item.points()] == [0, 1, 2, 3, 4]
    pos = rng.normal(size=(3, 2))
    set_points(item, pos, data=np.arange(10, 13))
    assert [int(s.data()) for s in item.points()] == [10, 11, 12]
    np.testing.assert_array_equal([[s.pos().x(), s.pos().y()] for s in item.points()], pos)


def test_wrong_lengths_are_refused(qtbot):
    item = pg.ScatterPlotItem(size=9, pxMode=True)
    with pytest.raises(ValueError):
        set_points(item, np.zeros((3, 2)), data=[1, 2])
