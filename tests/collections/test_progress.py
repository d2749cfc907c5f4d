"""Progress bars: progress=True draws a tqdm bar that ends at the total, a notebook gets
one without asking, a callable is used as given, False silences."""

import sys
import types

import numpy as np
import pytest

from morph_app import InputError
from morph_app.collections import distance_matrix, elastic_mean
from morph_app.collections import progress as progress_module
from morph_app.collections.progress import MeanBar, PairBar, as_progress, in_notebook


class _FakeTqdm:
    made = []

    def __init__(self, total=None, desc="", unit="", initial=0):
        self.total, self.desc, self.unit, self.n = total, desc, unit, initial
        self.closed, self.postfix = False, ""
        _FakeTqdm.made.append(self)

    def update(self, k):
        self.n += k

    def set_postfix_str(self, text, refresh=True):
        self.postfix = text

    def close(self):
        self.closed = True


@pytest.fixture
def fake_tqdm(monkeypatch):
    _FakeTqdm.made = []
    monkeypatch.setattr(progress_module, "_tqdm", lambda asked: _FakeTqdm)
    return _FakeTqdm


def test_true_draws_a_bar_to_the_total(fake_tqdm, make_curve):
    curves = [make_curve(n=40, modes=3) for _ in range(4)]
    distance_matrix(curves, n_samples=24, jobs=1, progress=True)
    (bar,) = fake_tqdm.made
    assert (bar.total, bar.n, bar.desc, bar.closed) == (6, 6, "distances", True)


@pytest.mark.filterwarnings("ignore::morph_app.collections.mean.MeanNotConverged")
def test_mean_bar_counts_passes_and_shows_F(fake_tqdm, make_curve):
    curves = [make_curve(n=40, modes=3, closed=True) for _ in range(3)]
    res = elastic_mean(curves, closed=True, n_samples=24, jobs=1, max_steps=2,
                       progress=True)
    (bar,) = fake_tqdm.made
    assert bar.closed and bar.n >= 2 and bar.postfix.startswith("F = ")
    assert float(bar.postfix[4:]) == pytest.approx(res.history[-1], rel=1e-3)


@pytest.mark.filterwarnings("ignore::morph_app.collections.mean.MeanNotConverged")
def test_mean_progress_reports_the_accepted_objective(make_curve):
    # a pass that tries a step which raises F is not shown as a rise
    curves = [make_curve(n=40, modes=3, closed=True) for _ in range(4)]
    seen = []
    res = elastic_mean(curves, closed=True, n_samples=24, jobs=1, max_steps=4,
                       progress=lambda e, f: seen.append(f))
    assert seen == sorted(seen, reverse=True)
    assert seen[-1] == pytest.approx(res.history[-1])
    assert set(res.history) <= set(seen)


def test_a_callable_is_used_and_false_silences(fake_tqdm):
    def f(done, total):
        return None

    assert as_progress(f, "x") is f
    assert as_progress(False, "x") is None
    assert as_progress(None, "x") is None  # not in a notebook
    assert not fake_tqdm.made


def test_a_notebook_gets_a_bar_without_asking(fake_tqdm, monkeypatch):
    class ZMQInteractiveShell:
        pass

    shell = ZMQInteractiveShell()
    fake = types.SimpleNamespace(get_ipython=lambda: shell)
    monkeypatch.setitem(sys.modules, "IPython", fake)
    assert in_notebook()
    assert isinstance(as_progress(None, "d"), PairBar)
    assert isinstance(as_progress(None, "m", MeanBar), MeanBar)
    assert as_progress(False, "d") is None


def test_true_without_tqdm_is_said(monkeypatch):
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)  # import fails
    with pytest.raises(InputError, match="pip install tqdm"):
        as_progress(True, "d")
    assert as_progress(None, "d") is None


def test_the_real_tqdm_runs(make_curve, capsys):
    pytest.importorskip("tqdm")
    curves = [make_curve(n=40, modes=3) for _ in range(3)]
    D = distance_matrix(curves, n_samples=24, jobs=1, progress=True)
    assert np.all(np.isfinite(D))
    assert "3/3" in capsys.readouterr().err


def test_nearest_draws_a_bar_too(fake_tqdm, make_curve):
    from morph_app.collections import nearest

    curves = [make_curve(n=40, modes=3) for _ in range(3)]
    nearest(curves[0], curves[1:], k=1, n_samples=24, jobs=1, progress=True)
    (bar,) = fake_tqdm.made
    assert (bar.total, bar.n, bar.desc) == (2, 2, "nearest")
