"""Collection mode: the map fills in while the matrix is computed, picking two shapes opens
them in Curves mode, the mode slider moves the shown shape."""

import json

import numpy as np
import pytest

import morph_app as ma
from morph_app.core.synthetic import random_smooth_curve
from morph_app.io import save_curve
from morph_app.model.collection.map import thumbnail_points
from morph_app.model.curves import edits

N = 24  # small grids: the test is about the panel, the entries are checked in the model


@pytest.fixture
def folder(tmp_path):
    rng = np.random.default_rng(3)
    base = random_smooth_curve(rng, n=50, modes=3, closed=True)
    for k in range(5):
        pts = base * [1.0 + 0.25 * k, 1.0] + 0.03 * rng.normal(size=base.shape)
        save_curve(tmp_path / f"blob{k}.json", ma.Curve(pts, closed=True))
    return tmp_path


@pytest.fixture
def panel(qtbot):
    from morph_app.gui.collection.panel import CollectionPanel

    p = CollectionPanel()
    # before pytest-qt closes and deletes the panel: its jobs stop while it exists
    qtbot.addWidget(p, before_close_func=lambda w: w.shutdown(5.0))
    p.resize(1100, 600)
    p.show()
    return p


def _placed(panel):
    return len(panel.map.positions())


def test_the_map_fills_in_progressively_then_the_mean_shows(qtbot, panel, folder):
    counts, drawn = [], []
    panel.model.events.map.connect(lambda xy: counts.append(int(np.isfinite(xy[:, 0]).sum())))
    # after the map's own handler: thumbnails drawn while pairs were still unknown
    panel.model.events.map.connect(lambda _xy: drawn.append((_placed(panel),
                                                             panel.model.n_known)))
    assert panel.progress.text() == "no shapes yet"  # not "0 / 1 pairs" before a folder
    panel.open_folder(folder, n_samples=N)
    assert panel.progress.maximum() == 10 and panel.progress.format() == "%v / %m pairs"
    qtbot.waitUntil(lambda: _placed(panel) >= 3, timeout=60000)
    qtbot.waitUntil(lambda: panel.model.result is not None and not panel.busy,
                    timeout=120000)
    # the map grew shape by shape (rows finished together may arrive in one batch), never
    # shrinking, from the first shape to all five, through at least one partial map
    assert counts[0] <= 2 and counts[-1] == 5 and counts == sorted(counts)
    assert any(1 < c < 5 for c in counts)
    assert panel.progress.value() == 10 and _placed(panel) == 5
    # pairs arrive in batches: a shape is drawn only once its row is known, and some map
    # was drawn while pairs were still unknown
    assert all(n_known >= p * (p - 1) // 2 for p, n_known in drawn)
    assert any(1 < p < 5 and n_known < 10 for p, n_known in drawn)
    # each thumbnail is its shape's outline, at its shape's MDS point
    where = panel.map.positions()
    for i in range(5):
        np.testing.assert_allclose(where[i], panel.model.coords[i], atol=1e-9)
        want = thumbnail_points(panel.model.shapes[i].curve, (0.0, 0.0), 1.0)
        np.testing.assert_allclose(panel.map.thumbnail(i)[:len(want)], want, atol=1e-9)
    np.testing.assert_allclose(panel.shown_points()[:-1],
                               panel.model.result.mean.mean.points[:, :2])
    assert panel.mode_combo.count() == 3 and panel.slider.isEnabled()


def _click(qtbot, panel, i):
    """A real mouse click on shape ``i``'s thumbnail."""
    from PySide6.QtCore import QPointF, Qt

    view = panel.map.widget
    x, y = panel.map.positions()[i]
    scene = panel.map.plot.getViewBox().mapViewToScene(QPointF(float(x), float(y)))
    qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton,
                     pos=view.mapFromScene(scene))


def test_picking_two_shapes_sends_them_as_a_pair(qtbot, panel, folder):
    panel.open_folder(folder, n_samples=N)
    # every job done, so the map no longer moves under the mouse
    qtbot.waitUntil(lambda: panel.model.result is not None and not panel.busy,
                    timeout=120000)
    assert _placed(panel) == 5 and not panel.pair_button.isEnabled()
    # a click on a thumbnail's hit target toggles that shape
    _click(qtbot, panel, 3)
    panel.pick(1)
    assert panel.model.selection == (3, 1) and panel.pair_button.isEnabled()
    assert "blob3.json" in panel.map_title.text() and "blob1.json" in panel.map_title.text()
    with qtbot.waitSignal(panel.sigOpenPair, timeout=5000) as sig:
        panel.pair_button.click()
    a, b = sig.args
    assert (a.name, b.name) == ("blob3.json", "blob1.json")
    panel.cancel()


def test_the_mode_slider_moves_the_shown_shape(qtbot, panel, folder):
    panel.open_folder(folder, n_samples=N)
    qtbot.waitUntil(lambda: panel.model.result is not None and not panel.busy,
                    timeout=120000)
    mean = panel.shown_points().copy()
    panel.slider.setValue(panel.slider.maximum())
    moved = panel.shown_points()
    want = panel.model.result.modes.along(0, 2.0).nodes()[0][:, :2]
    np.testing.assert_allclose(moved, want)
    assert np.max(np.linalg.norm(moved - mean, axis=1)) > 1e-3
    assert "+2.0 σ" in panel.mean_caption.text()
    panel.mode_combo.setCurrentIndex(1)
    np.testing.assert_allclose(panel.shown_points(),
                               panel.model.result.modes.along(1, 2.0).nodes()[0][:, :2])
    panel.set_playing(True)
    qtbot.waitUntil(lambda: panel.slider.value() != panel.slider.maximum(), timeout=5000)
    panel.set_playing(False)
    assert panel.play_button.text() == "Play"


def test_a_bad_folder_is_said_and_nothing_runs(qtbot, panel, tmp_path):
    with pytest.raises(ma.InputError, match="at least two curve files"):
        panel.open_folder(tmp_path)
    assert not panel.busy


# -- in the window ----------------------------------------------------------------------------
def test_a_folder_opens_collection_mode_and_a_pair_goes_to_curves_mode(qtbot, window,
                                                                        folder):
    (folder / "landmarks.json").write_text(json.dumps(
        {"blob0.json": {"tip": 0.2, "tail": 0.7}, "blob4.json": {"tip": 0.3, "tail": 0.6,
                                                                 "fin": 0.1}}))
    window.push(edits.add_landmark(window.doc, 0.5))  # a pair of the old document
    assert window.open_paths([folder])
    assert window.in_collection_mode and window.tabs.tabText(2) == "Collection"
    panel = window.collection_panel
    assert not window.menus.undo.isEnabled()  # Collection mode makes no edits
    # the panel's own small grid for speed: reopen with it (supersedes the running job)
    panel.open_folder(folder, n_samples=N)
    qtbot.waitUntil(lambda: _placed(panel) == 5, timeout=120000)
    panel.pick(0)
    panel.pick(4)
    panel.open_pair()
    assert not window.in_collection_mode and not window.in_motion_mode
    np.testing.assert_allclose(window.doc.source.points, panel.model.shapes[0].curve.points)
    np.testing.assert_allclose(window.doc.target.points, panel.model.shapes[4].curve.points)
    # the labels both carry became the landmark pairs; the old pair is gone
    assert [(p.s0, p.s1) for p in window.doc.landmarks] == [(0.2, 0.3), (0.7, 0.6)]
    assert panel.model.options.lam == 10.0
    panel.cancel()
    qtbot.waitUntil(lambda: not panel.busy, timeout=30000)


def test_a_folder_with_other_files_or_without_shapes_is_refused(window, folder, tmp_path):
    window.no_prompts = True
    assert not window.open_paths([folder, folder / "blob0.json"])
    assert "one folder at a time" in window.last_error
    empty = tmp_path / "empty"
    empty.mkdir()
    assert not window.open_paths([empty])
    assert "at least two curve files" in window.last_error


def _run_cli(args, tmp_path):
    import os
    import subprocess
    import sys

    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", MORPH_APP_NO_SETTINGS="1",
               MORPH_APP_RECOVERY_DIR=str(tmp_path / "recovery"))
    return subprocess.run([sys.executable, "-m", "morph_app", *map(str, args)], env=env,
                          capture_output=True, text=True, timeout=600, cwd=tmp_path)


def test_screenshot_of_collection_mode(tmp_path):
    from PIL import Image

    from morph_app.model.palette import SOURCE_COLOR, TARGET_COLOR

    shapes = tmp_path / "shapes"
    shapes.mkdir()
    rng = np.random.default_rng(5)
    for k in range(4):
        pts = random_smooth_curve(rng, n=40, modes=2, closed=True)
        save_curve(shapes / f"s{k}.json", ma.Curve(pts, closed=True))
    out = tmp_path / "collection.png"
    proc = _run_cli([shapes, "--screenshot", out], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == str(out)
    im = np.asarray(Image.open(out).convert("RGB")).astype(int)
    assert im.shape[:2] == (800, 1280)
    # the picked pair (source blue, target orange) and the mean (blue) are drawn
    for color in (SOURCE_COLOR, TARGET_COLOR):
        rgb = np.array([round(255 * c) for c in color[:3]])
        assert int((np.abs(im - rgb).max(axis=2) < 40).sum()) > 100
