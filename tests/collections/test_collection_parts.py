"""Collections whose items are shapes of several parts (letters with holes, issue 31):
distances by ``match_shapes``, whatever order a file lists the parts in."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np
import pytest

import morph_app as ma
from morph_app.collections import distance_matrix, nearest
from morph_app.collections.inputs import PartsItem, as_collection
from morph_app.core.parts import part_placements, placement_cost
from morph_app.io.svg import shape_to_svg

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))
from letter_shapes import digit_8, letter_b, letter_i, letter_o  # noqa: E402

N = 32


def curves(parts):
    return [ma.Curve(p, closed=True) for p in parts]


@pytest.fixture(scope="module")
def letters():
    """B, 8, O and a moved, larger B: each a list of Curves (outline first)."""
    return {"B": curves(letter_b()), "8": curves(digit_8()), "O": curves(letter_o()),
            "B2": curves(letter_b(x=3.0, y=-1.0, scale=1.4))}


def reordered(parts):
    """The same shape listed in another order: holes swapped, the outline last."""
    return list(parts[1:][::-1]) + [parts[0]]


@pytest.fixture(scope="module")
def matrix(letters):
    return distance_matrix(list(letters.values()), names=list(letters), n_samples=N, jobs=1)


def test_the_matrix_is_symmetric_with_a_zero_diagonal(matrix):
    D = np.asarray(matrix)
    assert D.shape == (4, 4)
    np.testing.assert_array_equal(D, D.T)
    np.testing.assert_array_equal(np.diag(D), 0.0)
    assert np.all(D[~np.eye(4, dtype=bool)] > 0)
    assert list(matrix.names) == ["B", "8", "O", "B2"]


def test_distances_do_not_depend_on_the_order_of_the_parts(letters, matrix):
    shuffled = [reordered(p) for p in letters.values()]
    D = distance_matrix(shuffled, n_samples=N, jobs=1)
    np.testing.assert_allclose(D, matrix, rtol=1e-12, atol=1e-15)


def test_an_entry_is_the_shapes_distance_computed_by_hand(letters, matrix):
    b, eight = letters["B"], letters["8"]
    res = ma.match_shapes(b, eight, n_samples=N)
    assert matrix[0, 1] == pytest.approx(res.distance, rel=1e-12)
    # independently: each matched pair's elastic distance and placement, 1 per lonely part
    where_b, where_8 = part_placements(b), part_placements(eight)
    by_hand = 0.0
    for i, j in res.pairs:
        if i is None or j is None:
            by_hand += 1.0
        else:
            pair = ma.match(b[i], eight[j], n_samples=N, rotation=False).distance
            by_hand += pair + placement_cost(where_b[i], where_8[j])
    assert res.distance == pytest.approx(by_hand, rel=1e-12)
    # B to O: one hole has nowhere to go, so it costs its vanishing
    res_bo = ma.match_shapes(b, letters["O"], n_samples=N)
    assert sum(1 for p in res_bo.pairs if None in p) >= 1
    assert matrix[0, 2] == pytest.approx(res_bo.distance, rel=1e-12)


def test_a_moved_and_scaled_letter_is_nearest_its_own_kind(letters, matrix):
    D = np.asarray(matrix)
    assert D[0, 3] < min(D[0, 1], D[0, 2])        # B is nearest the other B
    hits = nearest(reordered(letters["B2"]), list(letters.values())[:3], k=3, n_samples=N,
                   jobs=1)
    assert [h.index for h in hits][0] == 0
    # the query's distances are the matrix's row (the query listed in another order)
    np.testing.assert_allclose(sorted(h.distance for h in hits), sorted(D[3, :3]),
                               rtol=1e-9)


def test_single_curves_are_shapes_of_one_part(letters):
    i_letter = curves(letter_i())
    stem = i_letter[0]
    D = distance_matrix([i_letter, stem, letters["O"]], n_samples=N, jobs=1)
    res = ma.match_shapes(i_letter, [stem], n_samples=N)
    assert D[0, 1] == pytest.approx(res.distance, rel=1e-12)
    assert res.pairs == [(0, 0), (1, None)]        # the dot vanishes
    coll = as_collection([i_letter, stem], allow_parts=True)
    assert coll.parts and all(isinstance(c, PartsItem) for c in coll.curves)
    assert coll.keys[0] != coll.keys[1] and coll.curves[1].parts == (stem,)


@pytest.mark.parametrize("call, words", [
    (lambda L: ma.collections.elastic_mean([L["B"], L["8"]], n_samples=N),
     "is a shape of several parts"),
    (lambda L: distance_matrix([L["B"], L["8"]], landmarks=[{"a": 0.1}, {"a": 0.2}],
                               n_samples=N, jobs=1), "landmark labels are per curve"),
    (lambda L: distance_matrix([L["B"], L["8"]], kind="phase", n_samples=N, jobs=1),
     "phase distances of shapes of several parts"),
    (lambda L: distance_matrix([L["B"], [ma.Curve(np.random.default_rng(0).normal(
        size=(20, 3)))]], n_samples=N, jobs=1), "mixes dimensions"),
])
def test_what_is_not_defined_for_shapes_is_refused(letters, call, words):
    with pytest.raises(ma.InputError, match=words):
        call(letters)


def _main(argv):
    from morph_app.cli import main

    return main(argv)


def test_distances_of_a_folder_of_multi_part_svgs(letters, tmp_path, capsys):
    folder = tmp_path / "letters"
    folder.mkdir()
    order = {"B": letters["B"], "eight": reordered(letters["8"]), "O": letters["O"]}
    for name, parts in order.items():
        (folder / f"{name}.svg").write_text(shape_to_svg(parts))
    out = tmp_path / "D.csv"
    assert _main(["distances", str(folder), "--samples", str(N), "--jobs", "1",
                  "--out", str(out)]) == 0
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["name", "B.svg", "O.svg", "eight.svg"]
    D = np.array([[float(x) for x in r[1:]] for r in rows[1:]])
    shapes = [ma.io.load_shape(folder / n).parts for n in ("B.svg", "O.svg", "eight.svg")]
    assert [len(s) for s in shapes] == [3, 2, 3]
    want = distance_matrix(shapes, n_samples=N, jobs=1)
    np.testing.assert_allclose(D, want, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(D, D.T)
    capsys.readouterr()
    assert _main(["nearest", str(folder / "B.svg"), str(folder / "O.svg"),
                  str(folder / "eight.svg"), "--samples", str(N), "--jobs", "1"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 3 and lines[1].split()[2] in ("O.svg", "eight.svg")


def test_the_mean_of_a_folder_with_a_multi_part_svg_exits_2(letters, tmp_path, capsys):
    folder = tmp_path / "m"
    folder.mkdir()
    (folder / "B.svg").write_text(shape_to_svg(letters["B"]))
    (folder / "O.svg").write_text(shape_to_svg(letters["O"]))
    rc = _main(["mean", str(folder), "--samples", str(N), "--out", str(tmp_path / "m.csv")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "B.svg is a shape of several parts" in err[0]
