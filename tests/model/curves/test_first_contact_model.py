"""The model side of the first-contact issue: anchors, label placement, predicted pairs
in project files, undo words, the partner click and the method that runs."""

import numpy as np
import pytest
from fake_canvas import FakeCanvas, line

from morph_app import Curve, InputError, SolveOptions
from morph_app.core.options import Method
from morph_app.model.curves import edits
from morph_app.model.curves.anchor import Anchor, anchor_frames
from morph_app.model.curves.document import Document, LandmarkPair, predicted_from_text
from morph_app.model.curves.mouse import MouseDispatcher, MouseEvent
from morph_app.model.curves.solve import method_run
from morph_app.model.labels import boxes_overlap, place_labels
from morph_app.model.words import SETTING_WORDS


class Ctx(FakeCanvas):
    """test_document's fake canvas, with no marker under the mouse: every click reaches
    the tool."""

    def hit_marker(self, pos):
        return None


# -- anchors ------------------------------------------------------------------------------
def _path(k=9, n=40, seed=0):
    """A made-up path whose frames drift and turn (the anchors must not care how)."""
    rng = np.random.default_rng(seed)
    x = np.linspace(0, 1, n)
    frames = []
    for j, t in enumerate(np.linspace(0, 1, k)):
        shape = np.stack([x, 0.3 * np.sin((2 + t) * np.pi * x)], axis=1)
        a = 0.4 * t + 0.05 * rng.standard_normal()
        rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        frames.append(shape @ rot.T * (1 + 0.3 * t) + [0.1 * j, -0.05 * j * j])
    return np.array(frames)


def _pairwise(f):
    return np.linalg.norm(f[:, None] - f[None], axis=-1)


@pytest.mark.parametrize("anchor", list(Anchor))
def test_anchors_keep_every_shape_and_the_keys(anchor):
    frames = _path()
    out = anchor_frames(frames, anchor, closed=False)
    assert out.shape == frames.shape
    np.testing.assert_allclose(out[0], frames[0], atol=1e-12)
    np.testing.assert_allclose(out[-1], frames[-1], atol=1e-12)
    for a, b in zip(frames, out, strict=True):  # a similarity: distances scale uniformly
        da, db = _pairwise(a), _pairwise(b)
        ratio = db[da > 0] / da[da > 0]
        np.testing.assert_allclose(ratio, ratio[0], rtol=1e-10)
        if anchor is not Anchor.ENDS:  # translations only
            np.testing.assert_allclose(ratio, 1.0, rtol=1e-10)


def test_first_point_and_both_ends_move_on_straight_lines():
    frames = _path()
    t = np.linspace(0, 1, len(frames))[:, None]
    first = anchor_frames(frames, "first", closed=False)
    np.testing.assert_allclose(first[:, 0], (1 - t) * frames[0, 0] + t * frames[-1, 0],
                               atol=1e-12)
    ends = anchor_frames(frames, "ends", closed=False)
    np.testing.assert_allclose(ends[:, 0], (1 - t) * frames[0, 0] + t * frames[-1, 0],
                               atol=1e-12)
    np.testing.assert_allclose(ends[:, -1], (1 - t) * frames[0, -1] + t * frames[-1, -1],
                               atol=1e-12)
    # the centroid is the geodesic as computed
    np.testing.assert_array_equal(anchor_frames(frames, "centroid", closed=False), frames)


def test_both_ends_of_a_closed_curve_is_its_start_point():
    frames = _path()
    np.testing.assert_allclose(anchor_frames(frames, "ends", closed=True),
                               anchor_frames(frames, "first", closed=True))


def test_anchor_refuses_what_it_cannot_do():
    with pytest.raises(InputError, match="anchor must be one of"):
        anchor_frames(_path(), "middle", closed=False)
    with pytest.raises(InputError, match="planar"):
        anchor_frames(np.zeros((3, 5, 3)) + np.arange(5)[None, :, None], "ends", closed=False)


# -- labels -------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(40))
def test_labels_never_overlap_each_other_or_a_marker(seed):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(1, 25))
    # clustered markers: pairs on nearly the same spot, as partners on touching curves
    pts = rng.uniform(0, 40, (m, 2))
    pts[1::2] = pts[::2][: len(pts[1::2])] + rng.uniform(-3, 3, (len(pts[1::2]), 2))
    sizes = np.stack([rng.uniform(8, 20, m), np.full(m, 16.0)], axis=1)
    r = 6.5
    corners = place_labels(pts, sizes, r)
    boxes = [(x, y, w, h) for (x, y), (w, h) in zip(corners, sizes, strict=True)]
    for i, b in enumerate(boxes):
        for c in boxes[i + 1:]:
            assert not boxes_overlap(b, c)
        for p in pts:
            assert not boxes_overlap(b, (p[0] - r, p[1] - r, 2 * r, 2 * r))


def test_a_lone_label_sits_right_next_to_its_marker():
    (x, y), = place_labels([[100.0, 50.0]], [[10.0, 14.0]], 6.5)
    assert 100 + 6.5 <= x <= 100 + 6.5 + 4 and y == pytest.approx(50 - 7)


# -- unmatched pairs survive a project file -----------------------------------------------
def test_predicted_pairs_stay_predicted_after_a_save_and_reopen(tmp_path):
    from morph_app.io import load_project, save_project

    doc = Document()
    doc.apply({"source": line(0.0), "target": line(0.3),
               "landmarks": (LandmarkPair(0.2, 0.25), LandmarkPair(0.5), LandmarkPair(0.8))})
    path = tmp_path / "p.morph.json"
    save_project(path, doc.to_project())
    project = load_project(path)
    assert len(project.landmarks) == 3  # other readers still see every pair
    back = Document()
    back.apply(back.project_changes(project))
    assert [p.matched for p in back.landmarks] == [True, False, False]
    assert back.landmarks[0] == LandmarkPair(0.2, 0.25)
    assert back.solve_request().landmarks == ((0.2, 0.25),)  # only matched pairs constrain


def test_a_bad_predicted_list_is_refused_in_words():
    assert predicted_from_text(None, 3) == frozenset()
    assert predicted_from_text("0, 2", 3) == {0, 2}
    for bad in ("3", "a", "-1", "0;1"):
        with pytest.raises(InputError, match="predicted_landmarks"):
            predicted_from_text(bad, 3)
    with pytest.raises(InputError, match="must be text"):
        predicted_from_text(2, 3)


# -- undo words ---------------------------------------------------------------------------
def test_every_setting_has_human_words_in_the_edit_menu():
    doc = Document()
    values = {"method": "dp+gradient", "lam": 2.5, "landmark_mode": "hard",
              "landmark_kind": "point", "symmetric": True, "n_samples": 120,
              "neighborhood": 5, "rotation": False, "allow_reversal": True, "max_iter": 50,
              "tol": 1e-4, "exact": True}
    assert set(values) == set(SolveOptions.names())
    for name, value in values.items():
        text = edits.change_settings(doc, **{name: value}).text
        assert "_" not in text, text
    assert edits.change_settings(doc, landmark_mode="hard").text == "Set landmarks to hard"
    assert edits.change_settings(doc, method="dp+gradient").text == "Set method to DP + gradient"
    assert edits.change_settings(doc, auto_solve=False).text == "Turn re-solve automatically off"
    assert "_" not in edits.change_settings(doc, lam=1.0, n_samples=50).text
    assert set(SETTING_WORDS) == set(SolveOptions.names()) | {"auto_solve"}


# -- a click on the target places the partner ---------------------------------------------
def _click(disp, pos):
    disp.press(MouseEvent("press", pos))
    disp.release(MouseEvent("release", pos))


def test_a_click_on_the_target_places_the_partner_of_the_newest_pair():
    doc = Document()
    doc.apply({"source": line(0.0), "target": line(0.5)})
    ctx = Ctx(doc)
    ctx.tool = "landmark"
    disp = MouseDispatcher(ctx)
    _click(disp, (0.3, 0.0))
    _click(disp, (0.6, 0.0))
    assert [p.matched for p in doc.landmarks] == [False, False]
    _click(disp, (0.7, 0.5))  # on the target: the newest pair (b) gets its partner there
    assert doc.landmarks[1].s1 == pytest.approx(0.7, abs=1e-9)
    assert not doc.landmarks[0].matched
    assert ctx.pushed[-1].text == "Place partner of landmark b"
    ctx.selected_landmark = 0  # a selected pair wins over the newest
    _click(disp, (0.2, 0.5))
    assert doc.landmarks[0].s1 == pytest.approx(0.2, abs=1e-9)
    _click(disp, (0.25, 0.5))  # a second click moves it
    assert doc.landmarks[0].s1 == pytest.approx(0.25, abs=1e-9)


def test_a_target_click_without_landmarks_says_what_to_do():
    doc = Document()
    doc.apply({"source": line(0.0), "target": line(0.5)})
    ctx = Ctx(doc)
    ctx.tool = "landmark"
    _click(MouseDispatcher(ctx), (0.5, 0.5))
    assert doc.landmarks == () and "source first" in ctx.reports[-1]


def test_hard_landmarks_solve_by_dp_whatever_the_method():
    hard = SolveOptions(method="dp+gradient", landmark_mode="hard")
    assert method_run(hard, has_landmarks=True) is Method.DP
    assert method_run(hard, has_landmarks=False) is Method.DP_GRADIENT
    assert method_run(SolveOptions(method="gradient"), True) is Method.GRADIENT


def test_the_core_runs_dp_for_hard_landmarks_as_the_app_says():
    """The app's claim checked on the core: the hard-landmark result is the DP's one."""
    import morph_app as ma

    x = np.linspace(0, 1, 60)
    src = Curve(np.stack([x, 0.3 * np.sin(3 * np.pi * x)], axis=1))
    tgt = Curve(np.stack([x, 0.3 * np.sin(2 * np.pi * x)], axis=1))
    lms = [(0.5, 0.6)]
    a = ma.match(src, tgt, landmarks=lms, landmark_mode="hard", method="dp+gradient",
                 n_samples=40)
    b = ma.match(src, tgt, landmarks=lms, landmark_mode="hard", method="dp", n_samples=40)
    np.testing.assert_allclose(a.warp.values, b.warp.values)
    assert a.energy == pytest.approx(b.energy)
