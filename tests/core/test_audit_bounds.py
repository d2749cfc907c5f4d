"""The audit's costs a newcomer can trust (issue 30): never negative, rounding reads 0, a
leave-one-out solve that beats the full solve replaces it, hard landmarks clamp and say so."""

import copy

import numpy as np
import pytest

import morph_app.core.audit as audit_module
from morph_app.core.audit import audit_landmarks, cost_tolerance
from morph_app.core.match import match
from morph_app.core.options import SolveOptions
from morph_app.examples import example_path
from morph_app.io import load_project


def example(name, **changes):
    project = load_project(example_path(name))
    return project, SolveOptions.from_mapping(project.settings).replace(**changes)


def test_the_issues_negative_cost_is_gone_on_fig3_merge_last_with_dp_and_gradient():
    # the issue's case: dp+gradient gave pair a a cost of -0.0111
    project, opts = example("fig3-merge-last", method="dp+gradient")
    audit = audit_landmarks(project.source, project.target, project.landmarks, options=opts)
    for row in audit:
        assert row.cost >= 0.0 and not row.clamped
        # an independent check: the cost is at least the pair's own term at the warp used
        assert row.cost >= row.landmark - 1e-12
        assert row.energy_without <= audit.energy + 1e-12
    # every solve it reports is a real energy: the one without pair a, scored honestly
    without_a = match(project.source, project.target, project.landmarks[1:], options=opts)
    assert audit[0].energy_without <= without_a.energy + 1e-12


def test_a_cost_below_the_solvers_tolerance_is_exactly_zero():
    # fig3-first-to-middle: the elastic match already does what both pairs ask (5.55e-17)
    project, opts = example("fig3-first-to-middle")
    audit = audit_landmarks(project.source, project.target, project.landmarks, options=opts)
    assert [r.cost for r in audit] == [0.0, 0.0]
    assert audit.cost_tolerance == pytest.approx(cost_tolerance(opts, audit.energy))
    assert 0.0 < audit.cost_tolerance < 1e-8  # the DP: rounding only
    assert cost_tolerance(opts.replace(method="gradient"), 1.0) == pytest.approx(2 * opts.tol)


def test_a_leave_one_out_warp_that_beats_the_full_solve_replaces_it(monkeypatch):
    project, opts = example("hands-fingertips")
    pairs = np.asarray(project.landmarks, dtype=float)
    honest = audit_landmarks(project.source, project.target, pairs, options=opts)

    def worse_full(src, tgt, subset, **kwargs):
        out = match(src, tgt, subset, **kwargs)
        if len(subset) == len(pairs):
            out = copy.copy(out)
            out.energy += 0.05  # as if the full solve had stopped short
        return out

    monkeypatch.setattr(audit_module, "match", worse_full)
    audit = audit_landmarks(project.source, project.target, pairs, options=opts)
    assert any("so the audit uses that warp" in w for w in audit.warnings)
    # the energy is that of a real warp of the full problem: no better than the honest one
    assert honest.energy - 1e-12 <= audit.energy < honest.energy + 0.05
    assert all(r.cost >= 0.0 for r in audit)
    assert sum(r.landmark for r in audit) == pytest.approx(audit.landmark_energy, abs=1e-12)


def test_hard_landmarks_clamp_a_negative_difference_and_say_so(monkeypatch):
    project, opts = example("hands-wrong", landmark_mode="hard", n_samples=50)
    pairs = np.asarray(project.landmarks, dtype=float)

    def worse_without_a(src, tgt, subset, **kwargs):
        out = match(src, tgt, subset, **kwargs)
        if len(subset) == 1 and np.allclose(subset, pairs[1:]):
            out = copy.copy(out)
            out.energy += 10.0  # far above the full solve: the difference goes negative
        return out

    monkeypatch.setattr(audit_module, "match", worse_without_a)
    audit = audit_landmarks(project.source, project.target, pairs, options=opts)
    assert audit[0].cost == 0.0 and audit[0].clamped
    assert audit[0].as_dict()["clamped"] is True
    assert any("shown as 0" in w and "a" in w for w in audit.warnings)
    assert not audit[1].clamped and audit[1].cost > 0.0
