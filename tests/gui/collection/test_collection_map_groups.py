"""Collection mode on real outlines: the planted shape is ringed as an outlier once the
matrix is complete, and the Clusters box colours the map by the model's clusters."""

import pytest
from mpeg7_sets import outlines

import morph_app as ma
from morph_app.io import save_curve

N = 24  # small grids: the classes of these outlines separate already


@pytest.fixture
def folder(tmp_path):
    curves = outlines()
    items = [curves[2, s] for s in range(5)] + [curves[9, 0]]
    for k, pts in enumerate(items):
        save_curve(tmp_path / f"shape{k}.json", ma.Curve(pts, closed=True))
    return tmp_path


@pytest.fixture
def panel(qtbot):
    from morph_app.gui.collection.panel import CollectionPanel

    p = CollectionPanel()
    qtbot.addWidget(p, before_close_func=lambda w: w.shutdown(5.0))
    p.resize(1100, 600)
    p.show()
    return p


def test_outlier_ringed_and_clusters_coloured(qtbot, panel, folder):
    from morph_app.gui.collection.map import CLUSTER_COLORS, OUTLIER_COLOR

    panel.open_folder(folder, n_samples=N)
    qtbot.waitUntil(lambda: panel.model.depth is not None, timeout=120000)
    assert panel.model.outliers()[:1] == [5]
    assert 5 in panel.map.ringed()
    assert "shape5.json" in panel.groups_label.text()
    ring_pen = panel.map.rings.opts["pen"].color().getRgb()[:3]
    assert ring_pen == tuple(round(255 * c) for c in OUTLIER_COLOR[:3])
    # no clusters asked: grey outlines
    assert len(set(panel.map.pen_colors().values())) == 1
    panel.set_clusters(2)
    labels = panel.model.clusters.labels
    for i, rgb in panel.map.pen_colors().items():
        assert rgb == tuple(round(255 * c) for c in CLUSTER_COLORS[labels[i]][:3])
    assert len(set(panel.map.pen_colors().values())) == 2
    assert "2 clusters" in panel.groups_label.text()
    panel.set_clusters(0)
    assert panel.model.clusters is None
    assert len(set(panel.map.pen_colors().values())) == 1
    panel.cancel()  # the mean job is not what this test is about
    qtbot.waitUntil(lambda: not panel.busy, timeout=60000)


def test_identical_files_are_said_on_opening(qtbot, panel, tmp_path):
    curves = outlines()
    for name, pts in (("a.json", curves[0, 0]), ("b.json", curves[1, 0]),
                      ("a_copy.json", curves[0, 0])):
        save_curve(tmp_path / name, ma.Curve(pts, closed=True))
    panel.open_folder(tmp_path, n_samples=16)
    assert "identical: a.json = a_copy.json" in panel.folder_label.text()
    panel.cancel()
    qtbot.waitUntil(lambda: not panel.busy, timeout=60000)
