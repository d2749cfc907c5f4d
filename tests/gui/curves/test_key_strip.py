"""The strip of keys in Curves mode: a keyframe chain from the targets (issue 31)."""

from __future__ import annotations

import numpy as np
import pytest
from app_driver import SOLVE_MS, load_pair
from PySide6.QtCore import Qt

import morph_app as ma
from morph_app.model.curves import edits

T = np.linspace(0, 1, 50)


def key(a):
    return ma.Curve(np.c_[T, a * np.sin(np.pi * T)])


@pytest.fixture
def strip(window, qtbot):
    load_pair(qtbot, window, key(0.2), key(0.6), n_samples=40, lam=5.0)
    window.push(edits.add_landmark(window.doc, 0.3, 0.4))
    return window.key_strip


def click(qtbot, button):
    assert button.isEnabled()
    qtbot.mouseClick(button, Qt.MouseButton.LeftButton)


def test_keys_from_targets_morph_through_the_chain(window, strip, qtbot, tmp_path):
    assert "Keys" in window.docks and window.docks["Keys"].widget() is strip
    source, target = window.doc.source, window.doc.target
    click(qtbot, strip.add_button)            # the source and the target: two keys
    assert strip.chain.keys == (source, target) and strip.chain.landmark_counts() == [1]
    np.testing.assert_array_equal(strip.chain.landmarks(0), [[0.3, 0.4]])
    # the target is now the source, and its landmarks are gone with the old pair
    assert window.doc.source is target and window.doc.landmarks == ()
    with qtbot.waitSignal(strip.failed, timeout=SOLVE_MS) as blocker:
        click(qtbot, strip.add_button)        # the same target again: nothing added
    assert "already the last key" in blocker.args[0] and len(strip.chain) == 2
    qtbot.waitUntil(lambda: strip.result is not None and not strip.busy(), timeout=SOLVE_MS)
    third = key(0.1)
    window.push(edits.set_curve(window.doc, "target", third))
    window.push(edits.add_landmark(window.doc, 0.5, 0.55))
    with qtbot.waitSignal(strip.solved, timeout=SOLVE_MS):
        click(qtbot, strip.add_button)
    assert len(strip.chain) == 3 and strip.chain.landmark_counts() == [1, 1]
    assert strip.list.count() == 3 and "1 lm" in strip.list.item(0).text()
    res = strip.result
    want = ma.match_chain([source, target, third], [np.array([[0.3, 0.4]]),
                                                    np.array([[0.5, 0.55]])],
                          options=window.doc.settings)
    np.testing.assert_allclose(res.path(9), want.path(9), atol=1e-12)
    # the chain passes through every key; the slider scrubs the whole chain
    frames = res.path_at(res.key_times)
    for k in range(3):
        np.testing.assert_allclose(frames[k], strip.chain.keys[k].sample(res.key_params[k]),
                                   atol=1e-9)
    strip.slider.setValue(1000)
    x, y = strip._morph_item.getData()
    np.testing.assert_allclose(np.c_[x, y], frames[2], atol=1e-12)
    # export over the whole chain
    from PIL import Image

    written = strip.export(tmp_path / "chain.gif", n_frames=6, size=(80, 60))
    with Image.open(written[0]) as im:
        assert im.n_frames == 6


def test_reorder_and_remove_keys(window, strip, qtbot):
    click(qtbot, strip.add_button)
    window.push(edits.set_curve(window.doc, "target", key(0.1)))
    with qtbot.waitSignal(strip.solved, timeout=SOLVE_MS):
        click(qtbot, strip.add_button)        # no landmarks on the second pair
    ids = strip.chain.ids
    strip.list.setCurrentRow(0)
    assert not strip.left_button.isEnabled()
    with qtbot.waitSignal(strip.solved, timeout=SOLVE_MS):
        click(qtbot, strip.right_button)      # key 0 after key 1: the pair turns round
    assert strip.chain.ids == (ids[1], ids[0], ids[2]) and strip.list.currentRow() == 1
    np.testing.assert_array_equal(strip.chain.landmarks(0), [[0.4, 0.3]])
    assert strip.chain.landmark_counts() == [1, 0]
    with qtbot.waitSignal(strip.solved, timeout=SOLVE_MS):
        click(qtbot, strip.remove_button)     # the moved key goes
    assert strip.chain.ids == (ids[1], ids[2]) and strip.list.count() == 2
    strip.list.setCurrentRow(1)
    click(qtbot, strip.remove_button)
    assert len(strip.chain) == 1 and strip.result is None
    assert "one key" in strip.status.text() and not strip.export_button.isEnabled()


def test_a_key_of_another_kind_is_refused(window, strip, qtbot):
    click(qtbot, strip.add_button)
    t = np.linspace(0, 2 * np.pi, 30, endpoint=False)
    window.push(edits.set_curve(window.doc, "target",
                                ma.Curve(np.c_[np.cos(t), np.sin(t)], closed=True)))
    with qtbot.waitSignal(strip.failed, timeout=SOLVE_MS) as blocker:
        click(qtbot, strip.add_button)
    assert "keys are open" in blocker.args[0] and len(strip.chain) == 2


def test_adding_a_key_is_one_undo_step(window, strip, qtbot):
    source, target, landmarks = window.doc.source, window.doc.target, window.doc.landmarks
    click(qtbot, strip.add_button)
    assert len(strip.chain) == 2 and window.doc.source is target
    assert window.menus.undo.isEnabled()
    window.undo_stack.undo()
    assert len(strip.chain) == 0 and strip.list.count() == 0
    assert window.doc.source is source and window.doc.landmarks == landmarks
    window.undo_stack.redo()
    assert len(strip.chain) == 2 and strip.list.count() == 2


def test_the_chain_is_saved_and_opened_with_the_project(window, strip, qtbot, tmp_path):
    click(qtbot, strip.add_button)
    window.push(edits.set_curve(window.doc, "target", key(0.1)))
    with qtbot.waitSignal(strip.solved, timeout=SOLVE_MS):
        click(qtbot, strip.add_button)
    keys, counts = strip.chain.keys, strip.chain.landmark_counts()
    assert window.modified
    path = tmp_path / "chain.morph.json"
    assert window.save_to(str(path))
    assert window.new_document() and len(strip.chain) == 0
    with qtbot.waitSignal(strip.solved, timeout=SOLVE_MS):
        assert window.open_project(str(path))
    assert strip.chain.landmark_counts() == counts and len(strip.chain) == 3
    for a, b in zip(strip.chain.keys, keys, strict=True):
        assert np.array_equal(a.points, b.points) and np.array_equal(a.params, b.params)
    np.testing.assert_array_equal(strip.chain.landmarks(0), [[0.3, 0.4]])
