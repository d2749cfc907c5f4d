"""The mean's solver: the plain DP unless told otherwise, and options=SolveOptions(...)
used as given (not mixed with the mean's default)."""

import pytest

from morph_app.collections import elastic_mean
from morph_app.core.options import SolveOptions


@pytest.mark.filterwarnings("ignore::morph_app.collections.mean.MeanNotConverged")
def test_default_method_is_dp_and_options_are_used_as_given(make_curve):
    curves = [make_curve(n=40, modes=3, closed=True) for _ in range(3)]
    m = elastic_mean(curves, closed=True, n_samples=24, jobs=1, max_steps=1)
    assert m.options.method.value == "dp"
    given = SolveOptions(n_samples=24, method="dp", rotation=True)
    m2 = elastic_mean(curves, closed=True, jobs=1, max_steps=1, options=given)
    assert m2.options == given
