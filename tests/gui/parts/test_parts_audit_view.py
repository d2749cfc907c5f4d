"""The parts view's landmark audit: counts and costs per pair of parts (issue 31)."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import Qt

import morph_app as ma

T = np.linspace(0, 2 * np.pi, 40, endpoint=False)


def ring(r, x, y, cw=False, squash=1.0):
    t = -T if cw else T
    return ma.Curve(np.c_[x + r * np.cos(t), y + squash * r * np.sin(t)], closed=True)


def eight(scale=1.0):
    return [ring(1.0 * scale, 0, 0, squash=2.0), ring(0.4 * scale, 0, 0.9 * scale, cw=True),
            ring(0.5 * scale, 0, -0.9 * scale, cw=True)]


ROWS = [((0, 0.0), (0, 0.1)), ((0, 0.5), (0, 0.55)), ((1, 0.0), (1, 0.5))]
SETTINGS = dict(n_samples=24, lam=5.0)


@pytest.fixture
def view(qtbot):
    from morph_app.gui.parts.view import PartsView

    v = PartsView(eight(), eight(1.2), ROWS, **SETTINGS)
    qtbot.addWidget(v)
    v.resize(900, 420)
    v.show()
    qtbot.waitUntil(lambda: v.result is not None and not v.busy(), timeout=120_000)
    yield v
    v.close()


def test_the_audit_button_lists_each_pairs_count_and_cost(view, qtbot):
    assert view.audit_button.isEnabled()
    text = view.status.text()
    assert "0 → 0 (2 landmarks)" in text and "1 → 1 (1 landmark)" in text
    with qtbot.waitSignal(view.audited, timeout=120_000) as blocker:
        qtbot.mouseClick(view.audit_button, Qt.MouseButton.LeftButton)
    audit = blocker.args[0]
    want = ma.audit_shape_landmarks(eight(), eight(1.2), ROWS, **SETTINGS)
    assert audit.counts() == want.counts() == {(0, 0): 2, (1, 1): 1}
    np.testing.assert_allclose(audit.costs, want.costs, rtol=1e-9, atol=1e-12)
    text = view.status.text()
    for part in want:
        n = part.count
        words = f"{part.source_part} → {part.target_part} ({n} landmark{'s' if n != 1 else ''}"
        words += f", cost {part.total_cost:.3g}"
        assert words in text, (words, text)
    assert "2 → 2 (" not in text               # no landmarks, no audit words
    assert view.audit_button.isEnabled()


def test_re_pairing_a_part_drops_the_landmarks_of_its_old_pair(view, qtbot):
    with qtbot.waitSignal(view.audited, timeout=120_000):
        view.run_audit()
    lower = view.target_parts[2].points.mean(axis=0) + [view._offsets[2], 0.0]
    with qtbot.waitSignal(view.solved, timeout=120_000):
        view.drop_on(1, lower)                  # hole 1 was tied to hole 1 by a landmark
    assert (1, 2) in view.result.pairs and view.pins == [(1, 2)]
    assert view.part_landmarks() == ROWS[:2]    # the outline's landmarks stay
    assert view.audit is None and "1 → 2 (pinned)" in view.status.text()


def test_a_view_without_landmarks_has_nothing_to_audit(qtbot):
    from morph_app.gui.parts.view import PartsView

    v = PartsView(eight(), eight(1.1), n_samples=16)
    qtbot.addWidget(v)
    assert not v.audit_button.isEnabled()
    qtbot.waitUntil(lambda: v.result is not None, timeout=120_000)
    v.run_audit()
    assert v.status.text() == "no part landmarks to audit"
    v.close()


def _drag(view, src, dst, modifiers=Qt.KeyboardModifier.NoModifier):
    from PySide6.QtCore import QEvent, QPointF
    from PySide6.QtGui import QMouseEvent
    from PySide6.QtWidgets import QApplication

    widget = view.plot.viewport()

    def pixel(p):
        scene = view.view_box.mapViewToScene(QPointF(float(p[0]), float(p[1])))
        return QPointF(view.plot.mapFromScene(scene))

    a, b = pixel(src), pixel(dst)
    left = Qt.MouseButton.LeftButton
    app = QApplication.instance()
    app.sendEvent(widget, QMouseEvent(QEvent.Type.MouseButtonPress, a, a, left, left,
                                      modifiers))
    for w in np.linspace(0.1, 1.0, 8):
        p = a + (b - a) * float(w)
        app.sendEvent(widget, QMouseEvent(QEvent.Type.MouseMove, p, p, Qt.MouseButton.NoButton,
                                          left, modifiers))
    app.sendEvent(widget, QMouseEvent(QEvent.Type.MouseButtonRelease, b, b, left,
                                      Qt.MouseButton.NoButton, modifiers))


@pytest.mark.parametrize("how", ["button", "shift"])
def test_a_drag_in_landmark_mode_adds_a_part_landmark(qtbot, how):
    from morph_app.gui.parts.view import PartsView

    v = PartsView(eight(), eight(1.2), n_samples=24)
    qtbot.addWidget(v)
    v.resize(900, 420)
    v.show()
    qtbot.waitUntil(lambda: v.result is not None and not v.busy(), timeout=120_000)
    assert not v.clear_button.isEnabled() and "lam" not in v.settings
    k0, k1 = 7, 22                      # points of the upper hole (source) and the lower one
    src = v.source_parts[1].points[k0] + [v._offsets[0], 0.0]
    dst = v.target_parts[2].points[k1] + [v._offsets[2], 0.0]
    modifiers = Qt.KeyboardModifier.NoModifier
    if how == "button":
        v.landmark_button.setChecked(True)
    else:
        modifiers = Qt.KeyboardModifier.ShiftModifier
    with qtbot.waitSignal(v.solved, timeout=120_000):
        _drag(v, src, dst, modifiers)
    (i, s0), (j, s1) = v.part_landmarks()[0]
    assert (i, j) == (1, 2) and len(v.part_landmarks()) == 1
    assert s0 == pytest.approx(v.source_parts[1].params[k0])
    assert s1 == pytest.approx(v.target_parts[2].params[k1])
    assert (1, 2) in v.result.pairs and v.settings["lam"] == 10.0
    assert "1 → 2 (1 landmark)" in v.status.text()
    assert v.clear_button.isEnabled() and v.audit_button.isEnabled()
    with qtbot.waitSignal(v.solved, timeout=120_000):
        qtbot.mouseClick(v.clear_button, Qt.MouseButton.LeftButton)
    assert v.part_landmarks() == [] and not v.clear_button.isEnabled()
    v.close()


def test_a_landmark_away_from_any_part_is_not_added(view):
    assert not view.add_landmark_between((1e3, 1e3), (2e3, 2e3))
    assert "a landmark joins a point of a source part" in view.status.text()
    assert view.part_landmarks() == ROWS


def test_landmarks_are_drawn_at_their_points_and_red_when_contradictory(view, qtbot):
    dots = [it for it in view._landmark_items if hasattr(it, "points")]
    assert len(dots) == len(ROWS)
    for item, ((i, s0), (j, s1)) in zip(dots, ROWS, strict=True):
        xy = np.array([[p.pos().x(), p.pos().y()] for p in item.points()])
        np.testing.assert_allclose(xy[0], view.source_parts[i].sample([s0])[0]
                                   + [view._offsets[0], 0.0], atol=1e-9)
        np.testing.assert_allclose(xy[1], view.target_parts[j].sample([s1])[0]
                                   + [view._offsets[2], 0.0], atol=1e-9)
    with qtbot.waitSignal(view.audited, timeout=120_000) as blocker:
        view.run_audit()
    bad = blocker.args[0].contradictory
    dots = [it for it in view._landmark_items if hasattr(it, "points")]
    reds = [k for k, it in enumerate(dots)
            if it.points()[0].brush().color().name() == "#d62728"]
    assert reds == bad
