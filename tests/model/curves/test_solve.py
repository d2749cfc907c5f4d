"""Solve requests, outputs and the comparison cache, without Qt."""

import threading
from dataclasses import replace

import numpy as np
import pytest

import morph_app as ma
from morph_app import Cancelled, Curve
from morph_app.core.energy import evaluate_energy
from morph_app.core.options import Method
from morph_app.core.sampling import sample_for_matching
from morph_app.model.curves.document import Document, LandmarkPair
from morph_app.model.curves.solve import (
    ComparisonCache,
    compute_output,
    describe_error,
    preview_request,
    request_options,
)


def _wave(k, n=60):
    x = np.linspace(0, 1, n)
    return Curve(np.c_[x, 0.3 * np.sin(k * np.pi * x)])


def _doc(closed=False, **settings):
    doc = Document()
    if closed:
        t = np.linspace(0, 1, 50, endpoint=False)
        a = Curve(np.c_[np.cos(2 * np.pi * t), np.sin(2 * np.pi * t)], closed=True)
        b = Curve(np.c_[1.3 * np.cos(2 * np.pi * t), 0.8 * np.sin(2 * np.pi * t)], closed=True)
    else:
        a, b = _wave(3.0), _wave(2.0)
    doc.apply({"source": a, "target": b, "settings": doc.settings.replace(**settings)})
    return doc


def test_rotation_and_reversal_reach_match_only_for_closed_curves():
    doc = _doc(rotation=True, allow_reversal=True, n_samples=40)
    opts = request_options(doc.solve_request())
    assert opts.rotation is None and opts.allow_reversal is False
    closed = _doc(closed=True, rotation=True, allow_reversal=True, n_samples=40)
    opts = request_options(closed.solve_request())
    assert opts.rotation is True and opts.allow_reversal is True


def test_output_energy_is_the_independent_evaluators_and_frames_start_at_the_source():
    doc = _doc(lam=20.0, n_samples=50)
    doc.apply({"landmarks": (LandmarkPair(0.5, 0.6), LandmarkPair(0.8))})
    req = doc.solve_request()
    assert req.landmarks == ((0.5, 0.6),)  # the unmatched pair does not constrain
    out = compute_output(7, req)
    res = out.result
    assert out.request_id == 7 and out.frames.shape == (req.n_frames, 50, 2)
    grid = np.asarray(res.frame_params)
    src = sample_for_matching(doc.source, grid)
    tgt = sample_for_matching(doc.target, grid)
    from morph_app.core.landmarks import LandmarkTerm

    term = LandmarkTerm(np.array([0.5]), np.array([0.6]), lam=20.0)
    parts = evaluate_energy(src, tgt, res.warp, rotation=res.rotation, landmarks=term)
    assert res.energy == pytest.approx(parts.total, rel=1e-9)
    assert np.max(np.abs(out.frames[0] - doc.source.sample(out.frame_params))) < 1e-9
    # the linear blend runs point k to the target point at the same parameter
    np.testing.assert_allclose(out.linear_frames[-1], doc.target.sample(out.frame_params))
    # the comparison has no landmarks and is the plain DP on the same grid
    assert out.baseline_result.landmark_energy == 0.0
    ref = ma.match(doc.source, doc.target, n_samples=50, method="dp")
    assert out.baseline_result.energy == pytest.approx(ref.energy, rel=1e-12)


def test_the_comparison_cache_keys_on_curves_and_options():
    doc = _doc(lam=5.0, n_samples=40)
    doc.apply({"landmarks": (LandmarkPair(0.5, 0.6),)})
    calls = []

    def counting(*args, **kwargs):
        calls.append(kwargs["options"].lam)
        return ma.match(*args, **kwargs)

    cache = ComparisonCache()
    for s1 in (0.55, 0.6):
        doc.apply({"landmarks": (LandmarkPair(0.5, s1),)})
        compute_output(1, doc.solve_request(), counting, cache=cache)
    assert calls.count(0.0) == 1
    doc.apply({"target": _wave(2.5)})  # a new curve: solved again
    compute_output(1, doc.solve_request(), counting, cache=cache)
    assert calls.count(0.0) == 2


def test_a_preview_is_coarse_and_skips_the_comparison():
    doc = _doc(n_samples=120)
    doc.apply({"landmarks": (LandmarkPair(0.5, 0.6),)})
    req = doc.solve_request()
    prev = preview_request(req, 80)
    assert prev.preview and prev.settings.n_samples == 80 and not prev.with_baseline
    assert preview_request(prev, 100) is prev


def test_a_preview_of_the_default_runs_the_plain_dp_and_the_release_polishes():
    doc = _doc(n_samples=120)
    req = doc.solve_request()
    assert req.settings.method is Method.AUTO  # the document's default
    prev = preview_request(req, 80)
    assert prev.settings.method is Method.DP and req.settings.method is Method.AUTO
    other = preview_request(replace(req, settings=req.settings.replace(method="gradient")), 80)
    assert other.settings.method is Method.GRADIENT  # a method the user chose is kept


def test_a_set_cancel_stops_before_the_comparison_and_errors_read_as_words():
    doc = _doc(n_samples=40)
    doc.apply({"landmarks": (LandmarkPair(0.5, 0.6),)})
    ev = threading.Event()
    ev.set()
    with pytest.raises(Cancelled):
        compute_output(1, doc.solve_request(), cancel=ev)
    assert describe_error(ma.InputError("bad")) == "bad"
    assert describe_error(ma.InternalError("x")).startswith("internal error")
    assert "ZeroDivisionError" in describe_error(ZeroDivisionError("y"))
