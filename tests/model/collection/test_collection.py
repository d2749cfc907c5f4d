"""Collection mode's model (Qt-free): folder loading, MDS, the growing matrix, the mean."""

import json

import numpy as np
import pytest

import morph_app as ma
from morph_app import InputError
from morph_app.collections import distance_matrix
from morph_app.core.synthetic import random_smooth_curve
from morph_app.io import save_curve
from morph_app.model.collection.jobs import (
    MeanOutput,
    PairDistance,
    row_pairs,
    run_distances,
    run_mean,
)
from morph_app.model.collection.map import align_coords, classical_mds, thumbnail_points
from morph_app.model.collection.shapes import LANDMARKS_FILE, Shape, load_folder
from morph_app.model.collection.state import CollectionModel

N = 32  # grid size: small, the entries are compared with match at the same settings


def _closed(rng, n=60):
    return ma.Curve(random_smooth_curve(rng, n=n, modes=3, closed=True), closed=True)


def _rigid(rng, xy):
    a = rng.uniform(0, 2 * np.pi)
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return xy @ R.T + rng.normal(size=2)


def _dist(xy):
    return np.linalg.norm(xy[:, None] - xy[None], axis=-1)


# -- MDS ------------------------------------------------------------------------------------
def test_mds_recovers_planar_points_up_to_rigid_motion(rng):
    xy = rng.normal(size=(15, 2)) * [3.0, 1.0]
    got = classical_mds(_dist(xy)).coords
    np.testing.assert_allclose(_dist(got), _dist(xy), atol=1e-9)
    # and a rigid motion of the truth lands on it exactly
    np.testing.assert_allclose(align_coords(xy, got), xy, atol=1e-9)
    assert np.all(np.diff(classical_mds(_dist(xy)).eigenvalues) <= 0)


def test_mds_of_three_dimensional_points_keeps_the_two_largest_axes(rng):
    xyz = rng.normal(size=(20, 3)) * [5.0, 2.0, 0.01]
    got = classical_mds(_dist(xyz)).coords
    np.testing.assert_allclose(_dist(got), _dist(xyz[:, :2]), atol=0.05)


def test_mds_handles_two_points_and_rejects_bad_matrices():
    got = classical_mds([[0.0, 2.0], [2.0, 0.0]]).coords
    assert got.shape == (2, 2)
    assert np.linalg.norm(got[0] - got[1]) == pytest.approx(2.0)
    with pytest.raises(InputError, match="NaN"):
        classical_mds([[0.0, np.nan], [np.nan, 0.0]])
    with pytest.raises(InputError, match="symmetric"):
        classical_mds([[0.0, 1.0], [2.0, 0.0]])
    with pytest.raises(InputError, match="square"):
        classical_mds(np.zeros((2, 3)))


def test_align_coords_undoes_a_rotation_and_a_mirror(rng):
    xy = rng.normal(size=(8, 2))
    moved = _rigid(rng, xy) * [1.0, -1.0]
    np.testing.assert_allclose(align_coords(xy, moved), xy, atol=1e-9)


# -- the progressive map ------------------------------------------------------------------
def _point_model(rng, n=7):
    xy = rng.normal(size=(n, 2))
    curves = [_closed(rng) for _ in range(n)]
    model = CollectionModel()
    model.set_shapes([Shape(f"s{i}", None, c) for i, c in enumerate(curves)])
    return model, _dist(xy)


def test_shapes_join_the_map_row_by_row_and_the_map_never_jumps(rng):
    model, D = _point_model(rng)
    maps = []
    model.events.map.connect(lambda xy: maps.append(xy.copy()))
    assert model.placed() == [0]
    for k, row in enumerate(row_pairs(len(model)), start=1):
        for i, j in row[:-1]:  # a partial row places nothing new
            model.add_distances([PairDistance(i, j, D[i, j])])
            assert model.placed() == list(range(k))
        i, j = row[-1]
        model.add_distances([PairDistance(i, j, D[i, j])])
        assert model.placed() == list(range(k + 1))
        xy = model.coords[: k + 1]
        np.testing.assert_allclose(_dist(xy), D[: k + 1, : k + 1], atol=1e-9)
        assert np.all(np.isnan(model.coords[k + 1:]))
    assert model.complete and model.n_known == model.n_pairs
    # from three points on the map is fixed: later maps keep earlier points in place
    for before, after in zip(maps[3:], maps[4:], strict=False):
        both = np.all(np.isfinite(before), axis=1)
        np.testing.assert_allclose(after[both], before[both], atol=1e-9)


def test_a_foreign_pair_is_a_bug(rng):
    model, _ = _point_model(rng, n=3)
    with pytest.raises(ma.core.errors.InternalError):
        model.add_distances([PairDistance(1, 3, 0.5)])


# -- the distances are match's ------------------------------------------------------------
def test_matrix_entries_are_match_distances(rng):
    curves = [_closed(rng) for _ in range(4)]
    model = CollectionModel()
    model.set_shapes([Shape(f"s{i}", None, c) for i, c in enumerate(curves)], n_samples=N)
    seen = []
    out = run_distances(model.distance_request(), progress=seen.append)
    assert [(p.i, p.j) for p in seen] == [p for row in row_pairs(4) for p in row]
    model.add_distances(out.pairs)
    assert model.complete
    for i in range(4):
        for j in range(i + 1, 4):
            want = ma.match(curves[i], curves[j], n_samples=N).distance
            assert model.distances[i, j] == pytest.approx(want, rel=1e-12)
            assert model.distances[j, i] == model.distances[i, j]
    np.testing.assert_allclose(model.distances, distance_matrix(curves, n_samples=N, jobs=1),
                               rtol=1e-12)
    assert model.distance_request().pairs == ()


def test_a_cancelled_distance_job_stops(rng):
    import threading

    model, _ = _point_model(rng, n=3)
    cancel = threading.Event()
    cancel.set()
    with pytest.raises(ma.Cancelled):
        run_distances(model.distance_request(), cancel=cancel)


# -- folders ------------------------------------------------------------------------------
def _folder(tmp_path, rng, n=4, closed=True):
    for k in range(n):
        c = _closed(rng) if closed else ma.Curve(random_smooth_curve(rng, n=40))
        save_curve(tmp_path / f"shape{k:02d}.json", c)
    return tmp_path


def test_load_folder_reads_curve_files_by_name_with_landmarks(tmp_path, rng):
    folder = _folder(tmp_path, rng)
    (folder / "notes.md").write_text("not a shape")
    (folder / LANDMARKS_FILE).write_text(json.dumps({"shape00.json": {"tip": 0.25},
                                                     "shape02.json": {"tip": 0.5}}))
    shapes = load_folder(folder)
    assert [s.name for s in shapes] == [f"shape{k:02d}.json" for k in range(4)]
    assert all(s.curve.closed for s in shapes)
    assert shapes[0].labels == {"tip": 0.25} and shapes[1].labels == {}
    model = CollectionModel()
    model.open_folder(folder)
    assert model.options.lam == 10.0 and model.options.n_samples == 64


def test_load_folder_says_what_is_wrong(tmp_path, rng):
    with pytest.raises(InputError, match="not a folder"):
        load_folder(tmp_path / "nope")
    with pytest.raises(InputError, match="at least two curve files"):
        load_folder(tmp_path)
    _folder(tmp_path, rng, n=2)
    save_curve(tmp_path / "open.json", ma.Curve(random_smooth_curve(rng, n=30)))
    with pytest.raises(InputError, match="mixes open and closed"):
        load_folder(tmp_path)
    (tmp_path / "open.json").write_text("{not json")
    with pytest.raises(InputError, match="open.json"):
        load_folder(tmp_path)
    (tmp_path / "open.json").unlink()
    (tmp_path / LANDMARKS_FILE).write_text(json.dumps({"other.json": {"a": 0.1}}))
    with pytest.raises(InputError, match="not a shape of this folder"):
        load_folder(tmp_path)


# -- selection ----------------------------------------------------------------------------
def test_selection_keeps_the_two_newest_picks(rng):
    model, _ = _point_model(rng, n=4)
    with pytest.raises(InputError, match="pick two"):
        model.selected_pair()
    model.toggle(2)
    model.toggle(0)
    assert [s.name for s in model.selected_pair()] == ["s2", "s0"]
    model.toggle(3)
    assert model.selection == (0, 3)
    model.toggle(0)
    assert model.selection == (3,)
    with pytest.raises(InputError, match="no shape 9"):
        model.toggle(9)


# -- mean and modes ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def mean_model():
    rng = np.random.default_rng(7)
    base = random_smooth_curve(rng, n=60, modes=3, closed=True)
    curves = [ma.Curve(base * [1.0 + 0.3 * rng.normal(), 1.0] + 0.02 * rng.normal(size=2),
                       closed=True) for _ in range(4)]
    labels = [{"a": 0.1, "b": 0.6}] * 4
    model = CollectionModel()
    model.set_shapes([Shape(f"s{i}", None, c, lab)
                      for i, (c, lab) in enumerate(zip(curves, labels, strict=True))],
                     n_samples=N)
    out = run_mean(model.mean_request())
    model.set_result(out)
    return model, out


def test_mean_view_carries_the_mean_and_its_landmarks(mean_model):
    model, out = mean_model
    assert isinstance(out, MeanOutput)
    view = model.view()
    np.testing.assert_allclose(view.curve.points, out.mean.mean.points)
    assert view.labels == ("a", "b") and view.landmarks.shape == (2, 2)
    want = out.mean.mean.sample([out.mean.landmarks["a"], out.mean.landmarks["b"]])
    np.testing.assert_allclose(view.landmarks, want)
    assert model.n_modes == 3


def test_moving_along_a_mode_moves_the_shape(mean_model):
    model, out = mean_model
    views = []
    model.events.mode.connect(views.append)
    plus = model.set_mode(0, 1.5)
    assert views[-1] is plus
    np.testing.assert_allclose(plus.curve.points, out.modes.along(0, 1.5).points)
    mean = out.mean.mean.points
    assert np.max(np.linalg.norm(plus.curve.points - mean, axis=1)) > 1e-3
    minus = model.set_sigma(-1.5)
    # opposite sides of the mean
    assert np.sum((plus.curve.points - mean) * (minus.curve.points - mean)) < 0
    assert "mode 1" in minus.caption
    with pytest.raises(InputError, match="sigma"):
        model.set_sigma(3.0)
    with pytest.raises(InputError, match="mode 5"):
        model.set_mode(5)
    model.set_mode(0, 0.0)


def test_thumbnail_is_centred_and_sized(rng):
    pts = thumbnail_points(_closed(rng), center=(2.0, -1.0), size=0.5)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    np.testing.assert_allclose(0.5 * (lo + hi), [2.0, -1.0])
    assert np.max(hi - lo) == pytest.approx(0.5)
    np.testing.assert_allclose(pts[0], pts[-1])  # closed: drawn round


def test_labels_not_on_every_shape_are_left_out_of_the_mean_and_said(rng):
    curves = [_closed(rng) for _ in range(3)]
    labels = [{"a": 0.1, "b": 0.5}, {"a": 0.2}, {"a": 0.3, "b": 0.6}]
    model = CollectionModel()
    model.set_shapes([Shape(f"s{i}", None, c, lab)
                      for i, (c, lab) in enumerate(zip(curves, labels, strict=True))],
                     n_samples=24)
    out = run_mean(model.mean_request())
    assert out.dropped == ("b",) and set(out.mean.landmarks) == {"a"}
    model.set_result(out)
    assert model.view().labels == ("a",)
