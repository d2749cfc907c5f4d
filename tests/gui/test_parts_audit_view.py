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
    from morph_app.gui.parts_view import PartsView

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
    from morph_app.gui.parts_view import PartsView

    v = PartsView(eight(), eight(1.1), n_samples=16)
    qtbot.addWidget(v)
    assert not v.audit_button.isEnabled()
    qtbot.waitUntil(lambda: v.result is not None, timeout=120_000)
    v.run_audit()
    assert v.status.text() == "no part landmarks to audit"
    v.close()
