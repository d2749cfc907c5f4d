"""Project files keep shapes of several parts: parts, holes, pins, part landmarks (format 2)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import morph_app as ma
from morph_app.io import FORMAT_VERSION, Project, load_project, save_project
from morph_app.io import atomic as atomic_mod
from morph_app.io.project import ProjectShapes
from morph_app.io.svg import ShapeParts, shape_to_svg

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))
from letter_shapes import digit_8, letter_b  # noqa: E402

RESOURCES = Path(__file__).resolve().parents[2] / "resources" / "examples"


def shape(parts, holes, elements=None, warp=False):
    curves = []
    for k, p in enumerate(parts):
        params = None
        if warp:  # non-uniform reference parameters: they must come back as they were
            n = len(p)
            grid = np.sort(np.random.default_rng(k).uniform(0, 1, n - 1))
            params = np.concatenate([[0.0], grid])
        curves.append(ma.Curve(p, closed=True, params=params))
    return ShapeParts(parts=curves, holes=list(holes),
                      elements=list(elements or [0] * len(parts)))


@pytest.fixture
def shapes():
    return ProjectShapes(source=shape(letter_b(), [False, True, True], [0, 0, 1], warp=True),
                         target=shape(digit_8(scale=1.3), [False, True, True]),
                         pins=[(1, 2), (2, None), (None, 1)],
                         part_landmarks=[((0, 0.125), (0, 1 / 3)), ((0, 0.5), (0, 0.75))])


def assert_same_side(a: ShapeParts, b: ShapeParts):
    assert len(a) == len(b) and a.holes == b.holes and a.elements == b.elements
    for ca, cb in zip(a.parts, b.parts, strict=True):
        assert ca.closed == cb.closed
        assert np.array_equal(ca.points, cb.points)       # exactly, bit for bit
        assert np.array_equal(ca.params, cb.params)


def test_shapes_round_trip_exactly(tmp_path, shapes):
    path = tmp_path / "b8.morph.json"
    save_project(path, Project(shapes=shapes, settings={"n_samples": 48, "lam": 2.0},
                               name="B to 8"))
    back = load_project(path)
    assert_same_side(back.shapes.source, shapes.source)
    assert_same_side(back.shapes.target, shapes.target)
    assert back.shapes.pins == shapes.pins
    assert back.shapes.part_landmarks == shapes.part_landmarks
    assert back.settings == {"n_samples": 48, "lam": 2.0} and back.name == "B to 8"
    assert back.source is None and back.target is None
    # saved again, the file is the same bytes (nothing drifts through a round trip)
    again = tmp_path / "again.morph.json"
    save_project(again, back)
    assert again.read_bytes() == path.read_bytes()
    assert json.loads(path.read_text())["version"] == FORMAT_VERSION == 2


def test_numpy_indices_and_loaded_svgs_save(tmp_path):
    svg = tmp_path / "b.svg"
    svg.write_text(shape_to_svg([ma.Curve(p, closed=True) for p in letter_b()]))
    loaded = ma.io.load_shape(svg)
    assert loaded.holes == [False, True, True]
    shapes = ProjectShapes(source=loaded, target=loaded, pins=[(np.int64(0), np.int64(0))],
                           part_landmarks=[((np.int64(1), np.float64(0.25)), (1, 0.5))])
    save_project(tmp_path / "p.morph.json", Project(shapes=shapes))
    back = load_project(tmp_path / "p.morph.json").shapes
    assert back.pins == [(0, 0)] and back.part_landmarks == [((1, 0.25), (1, 0.5))]
    assert_same_side(back.source, loaded)


def test_a_project_of_two_curves_has_no_shapes(tmp_path, make_curve):
    p = Project(source=ma.Curve(make_curve(n=20)), target=ma.Curve(make_curve(n=25)))
    save_project(tmp_path / "c.morph.json", p)
    assert json.loads((tmp_path / "c.morph.json").read_text())["shapes"] is None
    assert load_project(tmp_path / "c.morph.json").shapes is None


def test_format_1_files_open_unchanged(tmp_path):
    """A format-1 file (no 'shapes') opens as before, and the bundled examples still do."""
    examples = sorted(RESOURCES.glob("*.morph.json"))
    assert examples
    for path in examples:
        doc = json.loads(path.read_text())
        assert doc["version"] == 1 and "shapes" not in doc
        p = load_project(path)
        assert p.shapes is None
        assert np.array_equal(p.source.points, np.array(doc["source"]["points"], dtype=float))
        assert p.landmarks == [tuple(lm) for lm in doc["landmarks"]]
    v1 = {"format": "morph_app project", "version": 1, "name": "old",
          "source": {"points": [[0, 0], [1, 0], [1, 1]], "closed": False},
          "target": None, "landmarks": [[0.25, 0.5]], "settings": {"lam": 3}}
    (tmp_path / "v1.morph.json").write_text(json.dumps(v1))
    p = load_project(tmp_path / "v1.morph.json")
    assert p.name == "old" and p.landmarks == [(0.25, 0.5)] and p.settings == {"lam": 3.0}
    assert p.shapes is None and p.target is None


@pytest.mark.parametrize("change, words", [
    (lambda d: d.update(shapes=5), "'shapes' must be an object"),
    (lambda d: d["shapes"].update(source=[]), "non-empty list of source parts"),
    (lambda d: d["shapes"]["target"][0].update(hole="yes"), "target part 0: 'hole'"),
    (lambda d: d["shapes"]["source"][1].update(element=-1), "source part 1: 'element'"),
    (lambda d: d["shapes"]["source"][2].update(points=[[0, 0]]), "source part 2"),
    (lambda d: d["shapes"].update(pins=[[0, 7]]), "target part 7 is not one of 0..2"),
    (lambda d: d["shapes"].update(pins=[[0.5, 1]]), "pin 0 must be [i, j]"),
    (lambda d: d["shapes"].update(pins=[[None, None]]), "names no part"),
    (lambda d: d["shapes"].update(pins=[[0, 1], [0, 2]]), "source part 0 is pinned twice"),
    (lambda d: d["shapes"].update(part_landmarks=[[[0, 1.5], [0, 0.5]]]), "[0, 1]"),
    (lambda d: d["shapes"].update(part_landmarks=[[0, 0.5]]), "part landmark 0 must be"),
    (lambda d: d["shapes"].update(part_landmarks=[[[4, 0.5], [0, 0.5]]]),
     "source part 4 is not one of 0..2"),
])
def test_bad_shapes_are_refused_with_the_file_named(tmp_path, shapes, change, words):
    path = tmp_path / "bad.morph.json"
    save_project(path, Project(shapes=ProjectShapes(shapes.source, shapes.target)))
    doc = json.loads(path.read_text())
    change(doc)
    path.write_text(json.dumps(doc))
    with pytest.raises(ma.InputError) as err:
        load_project(path)
    assert "bad.morph.json" in str(err.value) and words in str(err.value)


def test_saving_bad_shapes_writes_nothing(tmp_path, shapes):
    path = tmp_path / "p.morph.json"
    bad = ProjectShapes(shapes.source, shapes.target, pins=[(0, 9)])
    with pytest.raises(ma.InputError, match="target part 9"):
        save_project(path, Project(shapes=bad))
    lopsided = ShapeParts(parts=shapes.source.parts, holes=[False], elements=[0, 0, 0])
    with pytest.raises(ma.InputError, match="3 parts but 1 hole flags"):
        save_project(path, Project(shapes=ProjectShapes(lopsided, shapes.target)))
    assert not list(tmp_path.iterdir())


def test_an_interrupted_save_of_shapes_keeps_the_old_file(tmp_path, shapes, monkeypatch):
    path = tmp_path / "p.morph.json"
    save_project(path, Project(shapes=shapes))
    before = path.read_bytes()

    def boom(*args, **kwargs):
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(atomic_mod.os, "replace", boom)
    with pytest.raises(ma.InputError, match="disk full"):
        save_project(path, Project(shapes=ProjectShapes(shapes.target, shapes.source)))
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["p.morph.json"]


def test_the_saved_pairing_solves_as_pinned(tmp_path, shapes):
    """What the file keeps is what match_shapes takes: the pins and landmarks hold."""
    save_project(tmp_path / "p.morph.json", Project(shapes=shapes))
    back = load_project(tmp_path / "p.morph.json").shapes
    res = ma.match_shapes(back.source.parts, back.target.parts, back.part_landmarks,
                          pin=back.pins, n_samples=32)
    assert set(back.pins) <= set(res.pairs) and (0, 0) in res.pairs


# -- keyframe chains --------------------------------------------------------------------
def chain_keys():
    t = np.linspace(0, 1, 30)
    warped = np.r_[0.0, np.sort(np.random.default_rng(5).uniform(0, 1, 28)), 1.0]
    return [ma.Curve(np.c_[t, a * np.sin(np.pi * t)], params=warped if a == 0.6 else None)
            for a in (0.2, 0.6, 0.1)]


def test_a_chain_round_trips_exactly(tmp_path):
    from morph_app.io.project import ProjectChain

    chain = ProjectChain(keys=chain_keys(), landmarks=[[(0.3, 0.4), (0.5, 0.55)], []])
    path = tmp_path / "chain.morph.json"
    save_project(path, Project(source=chain.keys[2], chain=chain))
    back = load_project(path).chain
    assert back.landmarks == [[(0.3, 0.4), (0.5, 0.55)], []]
    for a, b in zip(back.keys, chain.keys, strict=True):
        assert np.array_equal(a.points, b.points) and np.array_equal(a.params, b.params)
    assert load_project(RESOURCES / "fig3-elastic.morph.json").chain is None


@pytest.mark.parametrize("change, words", [
    (lambda d: d.update(chain=[1]), "'chain' must be an object"),
    (lambda d: d["chain"].update(keys=[]), "non-empty list of 'keys'"),
    (lambda d: d["chain"].update(landmarks=[[]]), "one list per neighbouring pair (2)"),
    (lambda d: d["chain"]["landmarks"][1].append([0.2, 1.2]), "chain pair 1"),
    (lambda d: d["chain"]["keys"][2].update(closed=True, params=None),
     "chain key 2 is not of the first"),
    (lambda d: d["chain"]["keys"][0].update(points=[[0, 0]]), "chain key 0"),
])
def test_bad_chains_are_refused(tmp_path, change, words):
    from morph_app.io.project import ProjectChain

    path = tmp_path / "bad.morph.json"
    save_project(path, Project(chain=ProjectChain(keys=chain_keys(), landmarks=[[], []])))
    doc = json.loads(path.read_text())
    change(doc)
    path.write_text(json.dumps(doc))
    with pytest.raises(ma.InputError) as err:
        load_project(path)
    assert words in str(err.value)
