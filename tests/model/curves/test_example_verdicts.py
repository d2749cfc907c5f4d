"""Every bundled example's landmarks get the verdict its description promises (issue 30):
the app's words for each pair (the landmark list's state column) after the audit it runs."""

import numpy as np
import pytest

from morph_app.examples import load_example
from morph_app.model.curves.audit_state import AuditRequest, run_audit
from morph_app.model.curves.document import settings_from_project
from morph_app.model.curves.solve import SolveRequest, request_options

# what each description promises, pair by pair: "far more" (the costliest-pair flag),
# "contradictory" (the core's rule), "" (nothing to say)
PROMISED = {
    "fig3-merge-last": ["", "far more"],
    "fig3-first-to-middle": ["", ""],
    "fig3-first-and-last": ["", "far more"],
    "hands-fingertips": ["", ""],
    "hands-wrong": ["contradictory", "far more"],
    "glyphs-T-Y": ["", ""],
}


def _verdicts(name):
    project = load_example(name)
    pairs = tuple(map(tuple, np.asarray(project.landmarks, dtype=float).tolist()))
    request = SolveRequest(0, project.source, project.target, pairs,
                           settings_from_project(project.settings))
    view = run_audit(AuditRequest(0, project.source, project.target, pairs,
                                  tuple(range(len(pairs))), request_options(request)))
    words = ["far more" if r.flagged else "contradictory" if r.contradictory else ""
             for r in (view.rows[i] for i in range(len(pairs)))]
    return project.description, words, view


@pytest.mark.parametrize("name", sorted(PROMISED))
def test_each_example_gets_the_verdict_its_description_promises(name):
    description, words, view = _verdicts(name)
    assert words == PROMISED[name]
    assert all(r.cost >= 0.0 for r in view.rows.values())
    if "the right" in description:
        assert not any(words)
    if any(w == "far more" for w in words):
        label = "ab"[words.index("far more")]
        assert f"pair {label}" in description and "costs far more" in description
    if "wrong" in description:
        assert "contradict" in description and all(words)
