"""``cache=PATH``: resumable, incremental, keyed by data and settings, never trusted corrupt."""

import numpy as np
import pytest

from morph_app import InputError
from morph_app.collections import CacheWarning, distance_matrix

N = 30


@pytest.fixture
def curves(make_curve):
    return [make_curve(n=40, modes=3) for _ in range(4)]


def _run(curves, path, **kw):
    calls = []
    D = distance_matrix(curves, n_samples=N, jobs=1, cache=path,
                        progress=lambda d, t: calls.append((d, t)), **kw)
    return D, calls


def test_second_run_is_read_from_the_cache(curves, tmp_path):
    path = tmp_path / "d.cache"
    D1, calls1 = _run(curves, path)
    assert path.exists() and calls1[0] == (0, 6)
    D2, calls2 = _run(curves, path)
    assert calls2 == [(6, 6)]  # everything found, nothing solved
    np.testing.assert_array_equal(D1, D2)


def test_adding_curves_solves_only_the_new_pairs(curves, tmp_path, make_curve):
    path = tmp_path / "d.cache"
    D3, _ = _run(curves[:3], path)
    D4, calls = _run(curves, path)
    assert calls[0] == (3, 6)
    np.testing.assert_array_equal(D4[:3, :3], D3)
    np.testing.assert_array_equal(D4, distance_matrix(curves, n_samples=N, jobs=1))


def test_other_settings_are_not_mixed_in(curves, tmp_path):
    path = tmp_path / "d.cache"
    _run(curves, path)
    D, calls = _run(curves, path, neighborhood=3)
    assert calls[0] == (0, 6)
    np.testing.assert_array_equal(D, distance_matrix(curves, n_samples=N, jobs=1,
                                                     neighborhood=3))
    _, calls = _run(curves, path)  # the first settings' entries are still there
    assert calls == [(6, 6)]


def test_changed_curve_data_is_a_miss(curves, tmp_path):
    path = tmp_path / "d.cache"
    _run(curves, path)
    changed = [c.copy() for c in curves]
    changed[0][5] += 0.01
    _, calls = _run(changed, path)
    assert calls[0] == (3, 6)  # the 3 pairs of curve 0 again


@pytest.mark.parametrize("damage", ["garbage", "truncated", "negative"])
def test_corrupt_cache_is_reported_and_rebuilt(curves, tmp_path, damage):
    path = tmp_path / "d.cache"
    D, _ = _run(curves, path)
    if damage == "garbage":
        path.write_bytes(b"not a cache at all")
    elif damage == "truncated":
        path.write_bytes(path.read_bytes()[:-40])
    else:
        with np.load(path) as data:
            arrays = dict(data)
        arrays["distance"] = -arrays["distance"]
        with open(path, "wb") as fh:
            np.savez(fh, **arrays)
    with pytest.warns(CacheWarning, match="corrupt"):
        D2, calls = _run(curves, path)
    assert calls[0] == (0, 6)  # nothing trusted
    np.testing.assert_array_equal(D, D2)
    _, calls = _run(curves, path)  # rebuilt: readable again
    assert calls == [(6, 6)]


def test_cache_path_checked_before_work(curves, tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        distance_matrix(curves, n_samples=N, jobs=1, cache=tmp_path / "nope" / "d.cache")
    with pytest.raises(InputError, match="folder"):
        distance_matrix(curves, n_samples=N, jobs=1, cache=tmp_path)


def test_no_temporary_files_left(curves, tmp_path):
    _run(curves, tmp_path / "d.cache")
    assert [p.name for p in tmp_path.iterdir()] == ["d.cache"]
