"""Issue 20 in the app: cost bars from the audit after each solve, a newer solve cancels
the audit, suggested pairs shown as ghosts and accepted as undoable edits."""

import threading

import numpy as np
import pytest

import morph_app as ma
from morph_app.gui.curves.landmark_audit import BAR_ROLE, FLAG_ROLE, AuditController
from morph_app.model.curves.document import Document, LandmarkPair
from morph_app.model.curves.solve import compute_output

SOLVE_MS = 60000


def _pair():
    x = np.linspace(0, 1, 80)
    a = ma.Curve(np.c_[x, 0.3 * np.sin(3 * np.pi * x)])
    b = ma.Curve(np.c_[1.3 * x, 0.3 * np.sin(3 * np.pi * x ** 1.4)])
    return a, b


def _true(s0):
    return float(s0 ** (1 / 1.4))   # b(φ(s)) = a(s) up to the stretch in x


def _load(window, qtbot, pairs):
    a, b = _pair()
    doc = window.doc
    window.push(ma.model.curves.edits.Edit("project", "load", {
        "source": a, "target": b, "landmarks": tuple(pairs),
        "settings": doc.settings.replace(lam=20.0, n_samples=80)}))


def test_cost_bars_show_the_audit_numbers(window, qtbot):
    pairs = [LandmarkPair(1 / 6, _true(1 / 6)), LandmarkPair(0.5, _true(0.5)),
             LandmarkPair(0.83, 0.68)]               # misplaced, crossing no other
    with qtbot.waitSignal(window.audit.sigAudit, timeout=SOLVE_MS,
                          check_params_cb=lambda v: v is not None):
        _load(window, qtbot, pairs)
    view = window.audit.view
    core = ma.audit_landmarks(window.doc.source, window.doc.target,
                              [(p.s0, p.s1) for p in pairs], lam=20.0, n_samples=80)
    costs = core.costs
    table = window.landmark_list.table
    col = 4
    for i in range(3):
        item = table.item(i, col)
        assert view.rows[i].cost == pytest.approx(costs[i], rel=1e-9, abs=1e-15)
        assert item.text() == f"{costs[i]:.3g}"
        assert item.data(BAR_ROLE) == pytest.approx(max(costs[i], 0) / costs.max(), rel=1e-6)
        assert f"{view.rows[i].cost:.5g}" in item.toolTip()
    assert int(np.argmax(costs)) == 2
    assert table.item(2, col).data(FLAG_ROLE) is True
    assert not table.item(0, col).data(FLAG_ROLE)
    assert "costs far more" in table.item(2, 3).text()
    assert "3× the median" in table.item(2, col).toolTip()
    # moving a pair makes the bars stale until its own audit arrives
    window.push(ma.model.curves.edits.move_landmark(window.doc, 2, 1, 0.5))
    assert table.item(2, col).data(BAR_ROLE) is None
    qtbot.waitUntil(lambda: window.audit.view is not None and window.scheduler.idle
                    and window.audit.runner.idle, timeout=SOLVE_MS)


def test_a_new_solve_cancels_the_running_audit(qtbot):
    doc = Document()
    a, b = _pair()
    doc.apply({"source": a, "target": b, "landmarks": (LandmarkPair(0.5, 0.6),),
               "settings": doc.settings.replace(lam=5.0, n_samples=40)})
    started, seen = threading.Event(), []

    def slow_audit(*_args, cancel=None, **_kw):
        started.set()
        while not cancel.is_set():
            cancel.wait(0.01)
        raise ma.Cancelled("cancelled")

    ctl = AuditController(doc, audit=slow_audit)
    ctl.sigAudit.connect(seen.append)
    out = compute_output(1, doc.solve_request(with_baseline=False))
    ctl.on_solved(out)
    assert started.wait(10)
    with qtbot.waitSignal(ctl.runner.sigCancelled, timeout=5000):
        ctl.on_solve_started()
    qtbot.waitUntil(lambda: ctl.runner.idle, timeout=5000)
    assert seen == []
    ctl.shutdown()


def test_suggest_accept_adds_a_landmark_and_undo_removes_it(window, qtbot):
    _load(window, qtbot, [])
    qtbot.waitUntil(lambda: window.scheduler.idle and window.doc.output is not None,
                    timeout=SOLVE_MS)
    panel = window.suggestions
    with qtbot.waitSignal(panel.runner.sigResult, timeout=SOLVE_MS):
        window.suggest_landmarks()
    assert len(panel.pending) >= 2
    ghosts = panel.pending.ghosts(window.doc)
    assert [g.letter for g in ghosts[:2]] == ["a", "b"]
    for g in ghosts:  # the suggestions follow the true correspondence
        assert abs(g.s1 - _true(g.s0)) < 0.02
    shown = panel.ghosts.shown()
    np.testing.assert_allclose(shown[0], window.doc.source.sample([ghosts[0].s0])[0])
    first = ghosts[0]
    n_before = len(panel.pending)
    assert panel.accept(0)
    assert window.doc.landmarks == (LandmarkPair(first.s0, first.s1),)
    assert len(panel.pending) == n_before - 1
    assert panel.pending.ghosts(window.doc)[0].letter == "b"   # the next letter
    assert "suggested" in window.undo_stack.undoText()
    assert panel.reject(0)
    assert len(panel.pending) == n_before - 2
    window.undo_stack.undo()
    assert window.doc.landmarks == ()
    # a changed curve makes the suggestions stale
    window.push(ma.model.curves.edits.reverse_curve(window.doc, "target"))
    assert len(panel.pending) == 0 and len(panel.ghosts.shown()) == 0
    qtbot.waitUntil(lambda: window.scheduler.idle and window.audit.runner.idle,
                    timeout=SOLVE_MS)
