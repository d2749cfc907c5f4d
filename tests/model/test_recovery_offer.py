"""Which autosave is offered, and the offer's words (both times), without Qt."""

import os
import time

import numpy as np

from morph_app import Curve
from morph_app.io import Project, recovery_path, save_project
from morph_app.model.recovery import find_recovery


def test_a_newer_autosave_is_offered_with_both_times(tmp_path):
    project = tmp_path / "p.morph.json"
    x = np.linspace(0, 1, 20)
    save_project(project, Project(source=Curve(np.c_[x, x])))
    assert find_recovery(project) is None
    rec = recovery_path(project)
    save_project(rec, Project(source=Curve(np.c_[x, -x])))
    os.utime(project, (1_000_000_000, 1_000_000_000))
    offer = find_recovery(project)
    assert offer is not None and offer.autosave == rec and offer.project == project
    assert offer.project_time == 1_000_000_000
    day = time.strftime("%Y-%m-%d", time.localtime(1_000_000_000))
    assert f"Saved version: {day}" in offer.question and "Autosave:" in offer.question
    # an autosave older than the saved file is not offered
    os.utime(rec, (900_000_000, 900_000_000))
    assert find_recovery(project) is None


def test_untitled_work(tmp_path, monkeypatch):
    monkeypatch.setenv("MORPH_APP_RECOVERY_DIR", str(tmp_path / "state"))
    assert find_recovery(None) is None
    x = np.linspace(0, 1, 20)
    save_project(recovery_path(None), Project(source=Curve(np.c_[x, x])))
    offer = find_recovery(None)
    assert offer.project is None and "did not close cleanly" in offer.question
