"""The landmark audit: leave-one-out costs, residuals, shares, contradictions (issue 20)."""

import numpy as np
import pytest

from morph_app.core.audit import audit_landmarks
from morph_app.core.curve import Curve
from morph_app.core.errors import InputError
from morph_app.core.landmarks import crossing_pairs
from morph_app.core.match import match
from morph_app.core.options import SolveOptions
from morph_app.examples import example_path
from morph_app.io import load_project

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")


def fig4(name):
    project = load_project(example_path(name))
    return project, SolveOptions.from_mapping(project.settings)


def gamma(s):
    """A known warp of [0, 1] (φ = γ below)."""
    s = np.asarray(s, dtype=float)
    return s + 0.12 * np.sin(np.pi * s) ** 2 * np.cos(np.pi * s)


def wave_pair(n=240):
    """An open wave and its warped, anisotropically stretched copy: target(γ(s)) ≈ A·source(s).

    Returns the curves and the parameters of the source's extrema.
    """
    s = np.linspace(0.0, 1.0, n)
    src = np.c_[s, 0.3 * np.sin(3 * np.pi * s)]
    u = np.linspace(0.0, 1.0, n)
    s_of_u = np.interp(u, gamma(s), s)
    tgt = np.c_[1.3 * s_of_u, 0.8 * 0.3 * np.sin(3 * np.pi * s_of_u)]
    extrema = np.array([1 / 6, 1 / 2, 5 / 6])
    return Curve(src), Curve(tgt), extrema


def loo_energy(source, target, pairs, i, options):
    rest = np.delete(np.asarray(pairs, dtype=float), i, axis=0)
    return match(source, target, rest, options=options).energy


def test_fig4_wrong_fingertips_cost_many_times_the_right_ones_and_are_flagged():
    right, opts = fig4("hands-fingertips")
    wrong, opts_w = fig4("hands-wrong")
    assert opts == opts_w
    a_right = audit_landmarks(right.source, right.target, right.landmarks, options=opts)
    a_wrong = audit_landmarks(wrong.source, wrong.target, wrong.landmarks, options=opts)
    assert len(a_right) == len(right.landmarks) and len(a_wrong) == len(wrong.landmarks)
    # each wrong pair costs several times the costliest right one, all together many times
    assert a_wrong.costs.min() > 3.0 * a_right.costs.max()
    assert a_wrong.costs.sum() > 10.0 * a_right.costs.sum()
    assert a_wrong.contradictory == [0, 1]
    assert a_right.contradictory == []
    # the paper's numbers: about 0.11 with the right pairs, 0.70 with the wrong ones
    assert a_right.energy == pytest.approx(0.11, abs=0.02)
    assert a_wrong.energy == pytest.approx(0.70, abs=0.05)


@pytest.mark.parametrize("scale", [0.2, 10.0])
def test_contradiction_rule_does_not_depend_on_lambdas_scale(scale):
    for name, flagged in (("hands-fingertips", []), ("hands-wrong", [0, 1])):
        project, opts = fig4(name)
        audit = audit_landmarks(project.source, project.target, project.landmarks,
                                options=opts.replace(lam=opts.lam * scale))
        assert audit.contradictory == flagged, name


def test_fig4_hard_landmarks_costs_are_hard_leave_one_out_differences():
    project, opts = fig4("hands-wrong")
    # a coarser grid: hard pairs on closed curves are solved seed by seed, without the
    # banded search, and the identities checked here hold on any grid
    hard = opts.replace(landmark_mode="hard", n_samples=50)
    audit = audit_landmarks(project.source, project.target, project.landmarks, options=hard)
    full = match(project.source, project.target, project.landmarks, options=hard)
    assert audit.energy == pytest.approx(full.energy, abs=1e-12)
    for i, row in enumerate(audit):
        expected = full.energy - loo_energy(project.source, project.target,
                                            project.landmarks, i, hard)
        assert row.cost == pytest.approx(expected, abs=1e-12)
        assert row.residual < 1e-9  # hard pairs are met exactly
        assert row.share == 0.0
    assert audit.contradictory == [0, 1]


def test_misplaced_noncrossing_pair_is_the_costliest_and_costs_are_loo_differences():
    source, target, ext = wave_pair()
    opts = SolveOptions(lam=20.0, n_samples=120, method="dp")
    good = [(float(s), float(gamma(s))) for s in ext]
    # the middle extremum sent a good way off, still between its neighbours' targets
    bad = (0.5, float(gamma(0.5)) + 0.12)
    pairs = [good[0], bad, good[2]]
    assert not crossing_pairs(np.array(pairs))
    audit = audit_landmarks(source, target, pairs, options=opts)
    assert audit.costliest() == 1
    assert audit.costs[1] > 3.0 * max(audit.costs[0], audit.costs[2])
    assert audit.warnings == ()
    assert audit.contradictory == [1]
    full = match(source, target, pairs, options=opts)
    assert audit.energy == pytest.approx(full.energy, abs=1e-12)
    for i, row in enumerate(audit):
        without = loo_energy(source, target, pairs, i, opts)
        assert row.energy_without == pytest.approx(without, abs=1e-12)
        assert row.cost == pytest.approx(full.energy - without, abs=1e-12)
        assert row.cost >= -1e-12  # an extra nonnegative term cannot lower the optimum
        # residual and share against the warp of an independent full solve
        r = abs(float(full.warp(row.s0)) - row.s1)
        assert row.residual == pytest.approx(r, abs=1e-12)
        assert row.landmark == pytest.approx(opts.lam * r * r, rel=1e-9, abs=1e-15)
    assert sum(r.landmark for r in audit) == pytest.approx(full.landmark_energy, rel=1e-9)
    # the rule's two numbers against independent solves: no pairs, and each pair alone
    free = match(source, target, [], options=opts)
    assert audit.free_energy == pytest.approx(free.energy, abs=1e-12)
    for row in audit:
        alone = match(source, target, [(row.s0, row.s1)], options=opts)
        assert row.cost_alone == pytest.approx(alone.energy - free.energy, abs=1e-12)
        assert row.residual_free == pytest.approx(abs(float(free.warp(row.s0)) - row.s1),
                                                  abs=1e-12)
    assert sum(r.share for r in audit) == pytest.approx(1.0)


def test_hands_with_a_misplaced_middle_fingertip():
    # the right index and ring pairs of Fig. 4, the thumb, and the middle fingertip sent to
    # the valley between middle and index finger: in order, so it crosses no other pair
    project, opts = fig4("hands-fingertips")
    thumb, middle_to_valley = (0.842, 0.838), (0.506, 0.576)
    pairs = [*project.landmarks, thumb, middle_to_valley]
    assert not crossing_pairs(np.array(pairs), closed=True)
    audit = audit_landmarks(project.source, project.target, pairs, options=opts)
    assert audit.costliest() == 3
    assert audit.contradictory == [3]
    full = match(project.source, project.target, pairs, options=opts)
    assert audit.energy == pytest.approx(full.energy, abs=1e-12)
    without = loo_energy(project.source, project.target, pairs, 3, opts)
    assert audit[3].cost == pytest.approx(full.energy - without, abs=1e-12)


def test_a_solve_that_misses_its_optimum_is_reported(monkeypatch):
    import copy

    import morph_app.core.audit as audit_module

    source, target, ext = wave_pair(120)
    pairs = [(float(s), float(gamma(s))) for s in ext]
    opts = SolveOptions(lam=20.0, n_samples=60, method="dp")
    honest = audit_landmarks(source, target, pairs, options=opts)
    assert honest.warnings == ()

    def worse_without_b(src, tgt, subset, **kwargs):
        out = match(src, tgt, subset, **kwargs)
        if len(subset) == 2 and 0.5 not in np.asarray(subset)[:, 0]:
            out = copy.copy(out)
            out.energy += 0.1  # as if the solve without pair b had stopped short
        return out

    monkeypatch.setattr(audit_module, "match", worse_without_b)
    audit = audit_landmarks(source, target, pairs, options=opts)
    assert len(audit.warnings) == 1 and "without pair b" in audit.warnings[0]
    # the full solve's warp bounds the problem without pair b: the cost stays >= its term
    assert audit[1].cost == pytest.approx(audit[1].landmark, rel=1e-9, abs=1e-15)
    assert 0.0 <= audit[1].cost <= honest[1].cost + 1e-12
    assert "warning: the solve without pair b" in audit.table()
    assert audit.as_dict()["warnings"] == list(audit.warnings)


def test_one_pair_costs_against_no_pairs_and_none_gives_an_empty_table():
    source, target, ext = wave_pair(120)
    opts = SolveOptions(lam=5.0, n_samples=60, method="dp")
    pair = [(0.5, 0.6)]
    audit = audit_landmarks(source, target, pair, options=opts)
    bare = match(source, target, [], options=opts)
    full = match(source, target, pair, options=opts)
    assert len(audit) == 1 and audit.solves == 2
    assert audit[0].cost == pytest.approx(full.energy - bare.energy, abs=1e-12)
    empty = audit_landmarks(source, target, [], options=opts)
    assert len(empty) == 0 and list(empty) == [] and empty.costliest() is None
    assert empty.energy == pytest.approx(bare.energy, abs=1e-12)
    assert empty.as_dict()["pairs"] == []


def test_closed_residuals_are_measured_on_the_circle():
    th = np.linspace(0.0, 2 * np.pi, 80, endpoint=False)
    a = Curve(np.c_[np.cos(th), 0.6 * np.sin(th)], closed=True)
    b = Curve(np.c_[1.2 * np.cos(th), 0.5 * np.sin(th) + 0.1 * np.sin(3 * th)], closed=True)
    pairs = [(0.01, 0.99), (0.5, 0.5)]  # the first wraps across the seam
    audit = audit_landmarks(a, b, pairs, lam=50.0, n_samples=80)
    full = match(a, b, pairs, lam=50.0, n_samples=80)
    for row in audit:
        d = (float(full.warp(row.s0)) - row.s1 + 0.5) % 1.0 - 0.5
        assert row.residual == pytest.approx(abs(d), abs=1e-12)
        assert row.residual < 0.5


def test_duplicate_pairs_are_solved_once_and_order_is_kept():
    source, target, ext = wave_pair(120)
    pairs = [(0.5, 0.55), (0.2, 0.25), (0.5, 0.55)]
    audit = audit_landmarks(source, target, pairs, lam=5.0, n_samples=60, jobs=2)
    assert [r.index for r in audit] == [0, 1, 2]
    assert [(r.s0, r.s1) for r in audit] == pairs
    # all, without the first (= without the third), without the second, each alone, none
    assert audit.solves == 6
    assert audit[0].cost == audit[2].cost


def test_table_and_dict_show_every_pair_and_the_flag():
    project, opts = fig4("hands-wrong")
    audit = audit_landmarks(project.source, project.target, project.landmarks, options=opts)
    text = audit.table()
    lines = text.splitlines()
    assert lines[1].startswith("a") and lines[2].startswith("b")
    assert text.count("contradictory") >= 2
    d = audit.as_dict()
    assert [p["index"] for p in d["pairs"]] == [0, 1]
    assert all(p["contradictory"] for p in d["pairs"])
    assert d["rule"]["residual_free_above"] == audit.residual_threshold
    assert d["rule"]["cost_alone_above_free_energy_times"] == audit.cost_ratio_threshold
    import json

    json.dumps(d, allow_nan=False)


@pytest.mark.parametrize("kwargs, words", [
    ({"lam": -1.0}, "lam"),
    ({"method": "simplex"}, "method"),
    ({"n_sample": 50}, "n_sample"),
    ({"jobs": 0}, "jobs"),
    ({"options": "dp"}, "SolveOptions"),
    ({"options": SolveOptions(), "lam": 1.0}, "not both"),
])
def test_bad_settings_fail_before_any_solve(kwargs, words):
    source, target, _ = wave_pair(40)
    with pytest.raises(InputError, match=words):
        audit_landmarks(source, target, [(0.5, 0.5)], **kwargs)


def test_bad_landmarks_are_input_errors():
    source, target, _ = wave_pair(40)
    with pytest.raises(InputError, match="outside"):
        audit_landmarks(source, target, [(0.5, 1.5)])
