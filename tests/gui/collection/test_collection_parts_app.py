"""Collection mode with shapes of several parts (multi-part SVGs, issue 31): the map and
distances by match_shapes, no mean, a picked pair opens in a parts window."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import morph_app as ma
from morph_app.io.svg import shape_to_svg
from morph_app.model.collection.jobs import solve_pair
from morph_app.model.collection.map import thumbnail_parts
from morph_app.model.collection.shapes import load_folder

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "core"))
from letter_shapes import digit_8, letter_b, letter_o  # noqa: E402

N = 24


def curves(parts):
    return [ma.Curve(p, closed=True) for p in parts]


@pytest.fixture
def folder(tmp_path):
    d = tmp_path / "letters"
    d.mkdir()
    shapes = {"B.svg": curves(letter_b()), "eight.svg": curves(digit_8())[::-1],
              "O.svg": curves(letter_o())}
    for name, parts in shapes.items():
        (d / name).write_text(shape_to_svg(parts))
    # a single curve among them: a shape of one part
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    ma.io.save_curve(d / "ring.json", ma.Curve(np.c_[np.cos(t), 1 + np.sin(t)], closed=True))
    return d


def test_the_folder_loads_shapes_of_several_parts(folder):
    shapes = load_folder(folder)
    assert [s.name for s in shapes] == ["B.svg", "O.svg", "eight.svg", "ring.json"]
    assert [len(s.parts) for s in shapes] == [3, 2, 3, 1]
    assert [s.several for s in shapes] == [True, True, True, False]
    from morph_app.model.collection.state import CollectionModel

    model = CollectionModel()
    model.set_shapes(shapes, n_samples=N)
    assert model.has_parts
    req = model.distance_request()
    d = solve_pair(req, 0, 2)
    loaded = [ma.io.load_shape(folder / n).parts for n in ("B.svg", "eight.svg")]
    assert d == pytest.approx(ma.match_shapes(*loaded, options=model.options).distance,
                              rel=1e-12)
    # the same as the library's matrix over the same items
    D = ma.distance_matrix([list(s.parts) for s in shapes], options=model.options, jobs=1)
    assert D[0, 3] == pytest.approx(solve_pair(req, 0, 3), rel=1e-12)
    assert D[1, 2] == pytest.approx(solve_pair(req, 1, 2), rel=1e-12)
    with pytest.raises(ma.InputError, match="B.svg is a shape of several parts"):
        model.mean_request()
    thumbs = thumbnail_parts(shapes[0].parts, (0.0, 0.0), 1.0)
    assert len(thumbs) == 3
    everything = np.vstack(thumbs)
    assert np.ptp(everything, axis=0).max() == pytest.approx(1.0)


def test_landmark_labels_on_a_folder_of_several_parts_are_refused(folder):
    (folder / "landmarks.json").write_text('{"B.svg": {"tip": 0.2}}')
    with pytest.raises(ma.InputError, match="landmark labels are per curve"):
        load_folder(folder)


def test_collection_mode_maps_them_and_a_pair_opens_in_a_parts_window(qtbot, window,
                                                                     folder):
    assert window.open_paths([folder])
    panel = window.collection_panel
    panel.open_folder(folder, n_samples=N)
    qtbot.waitUntil(lambda: panel.model.complete and not panel.busy, timeout=240_000)
    assert panel.model.result is None and "no mean" in panel.status_text
    assert "not computed for shapes of several parts" in panel.mean_caption.text()
    D = np.asarray(panel.model.distances)
    np.testing.assert_array_equal(D, D.T)
    np.testing.assert_array_equal(np.diag(D), 0.0)
    assert len(panel.map.positions()) == 4
    panel.pick(0)
    panel.pick(2)
    panel.open_pair()
    assert len(window.parts_windows) == 1
    parts = window.parts_windows[0]
    qtbot.addWidget(parts)
    qtbot.waitUntil(lambda: parts.result is not None and not parts.view.busy(),
                    timeout=120_000)
    assert len(parts.view.source_parts) == 3 and len(parts.view.target_parts) == 3
    parts.close()
