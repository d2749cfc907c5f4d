"""SolveOptions: one place for every solver setting's bounds and messages."""

import numpy as np
import pytest

import morph_app as ma
from morph_app.core.options import BOUNDS, MAX_LANDMARKS, LandmarkMode, Method, SolveOptions


def test_canonical_types_and_equality():
    a = SolveOptions(method="dp+gradient", lam=np.float64(2), n_samples=np.int64(120),
                     allow_reversal=np.bool_(True))
    b = SolveOptions(method=Method.DP_GRADIENT, lam=2.0, n_samples=120, allow_reversal=True)
    assert a == b
    assert type(a.n_samples) is int and type(a.lam) is float and a.allow_reversal is True
    assert a.as_dict()["method"] == "dp+gradient"
    assert SolveOptions.from_mapping(a.as_dict()) == a


@pytest.mark.parametrize("name", sorted(BOUNDS))
def test_integer_bounds_are_enforced_at_both_ends(name):
    lo, hi = BOUNDS[name]
    assert getattr(SolveOptions(**{name: lo}), name) == lo
    assert getattr(SolveOptions(**{name: hi}), name) == hi
    for bad in (lo - 1, hi + 1, 2.5, "7", True, float("nan")):
        with pytest.raises(ma.InputError, match=name):
            SolveOptions(**{name: bad})


@pytest.mark.parametrize("bad", [-1, float("inf"), float("nan"), "x", None, 10**400])
def test_lam_and_tol_refuse_non_finite_or_negative(bad):
    with pytest.raises(ma.InputError, match="lam"):
        SolveOptions(lam=bad)
    with pytest.raises(ma.InputError, match="tol"):
        SolveOptions(tol=bad)


def test_choices_list_the_alternatives():
    with pytest.raises(ma.InputError, match="'dp', 'gradient', 'dp\\+gradient'"):
        SolveOptions(method="newton")
    with pytest.raises(ma.InputError, match="unknown solver setting"):
        SolveOptions.from_mapping({"lamda": 1.0})
    assert SolveOptions.from_mapping({"lamda": 1.0}, strict=False) == SolveOptions()
    assert SolveOptions(landmark_mode="hard").landmark_mode is LandmarkMode.HARD


def test_match_uses_the_same_bounds_and_accepts_options():
    t = np.linspace(0, 1, 50)
    a = np.c_[t, np.sin(2 * np.pi * t)]
    b = np.c_[t, np.sin(2 * np.pi * t ** 1.5)]
    hi = BOUNDS["n_samples"][1]
    with pytest.raises(ma.InputError, match=f"between 4 and {hi}"):
        ma.match(a, b, n_samples=hi + 1)
    by_keywords = ma.match(a, b, n_samples=60, lam=0.0)
    by_options = ma.match(a, b, options=SolveOptions(n_samples=60))
    assert by_options.energy == pytest.approx(by_keywords.energy, rel=1e-12)
    many = np.column_stack([np.linspace(0.01, 0.99, MAX_LANDMARKS + 1)] * 2)
    with pytest.raises(ma.InputError, match=f"at most {MAX_LANDMARKS}"):
        ma.match(a, b, landmarks=many, lam=1.0)
