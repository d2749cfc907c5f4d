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


def test_resolve_options_takes_one_of_options_or_keywords():
    from morph_app.core.options import resolve_options

    given = SolveOptions(n_samples=50)
    assert resolve_options(given, {}) is given
    assert resolve_options(None, {"n_samples": 50, "lam": 2}) == SolveOptions(n_samples=50,
                                                                              lam=2.0)
    with pytest.raises(ma.InputError, match="not both"):
        resolve_options(given, {"lam": 1.0})
    with pytest.raises(ma.InputError, match="must be a SolveOptions, got dict"):
        resolve_options({"lam": 1.0}, {})
    with pytest.raises(ma.InputError, match="unknown solver setting"):
        resolve_options(None, {"n_sample": 50})


def _solver_parser():
    import argparse

    from morph_app.cli.options import add_descent_arguments, add_solver_arguments

    parser = argparse.ArgumentParser()
    add_solver_arguments(parser)
    add_descent_arguments(parser)
    return parser


def _from_argv(argv, has_landmarks=False):
    from morph_app.cli.options import solve_options_from_args

    args = _solver_parser().parse_args(argv)
    return solve_options_from_args(args, has_landmarks, max_iter=args.max_iter, tol=args.tol)


def test_solver_arguments_default_to_solve_options_defaults():
    assert _from_argv([]) == SolveOptions()
    assert _from_argv([], has_landmarks=True) == SolveOptions(lam=10.0)
    assert _from_argv(["--lam", "0"], has_landmarks=True).lam == 0.0


def test_solver_arguments_map_to_their_fields():
    opts = _from_argv(["--closed", "--method", "dp+gradient", "--lam", "3", "--hard",
                       "--samples", "64", "--neighborhood", "5", "--no-rotation",
                       "--reversal", "--max-iter", "9", "--tol", "0.5"])
    assert opts == SolveOptions(method="dp+gradient", lam=3.0, landmark_mode="hard",
                                n_samples=64, neighborhood=5, rotation=False,
                                allow_reversal=True, max_iter=9, tol=0.5)


@pytest.mark.parametrize("argv, words", [
    (["--samples", "3"], "--samples must be between 4 and 10000"),
    (["--neighborhood", "31"], "--neighborhood must be between"),
    (["--max-iter", "-1"], "--max-iter must be between"),
    (["--lam", "-1"], "--lam must be a finite number"),
    (["--tol", "nan"], "--tol must be a finite number"),
    (["--method", "newton"], "unknown method 'newton'"),
])
def test_refused_values_are_named_by_the_option_typed(argv, words):
    with pytest.raises(ma.InputError, match="^" + words.replace("(", r"\(")):
        _from_argv(argv)


def test_solver_argument_help_quotes_the_enforced_bounds():
    text = _solver_parser().format_help()
    for name in ("n_samples", "neighborhood", "max_iter"):
        assert "{}-{}".format(*BOUNDS[name]) in text
