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


def _rewrite(path, change):
    with np.load(path) as data:
        arrays = dict(data)
    change(arrays)
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


@pytest.mark.parametrize("damage", ["truncated", "negative", "forged", "bad key",
                                    "old format", "no digest", "text key", "bad magic"])
def test_corrupt_cache_is_reported_and_rebuilt(curves, tmp_path, damage):
    path = tmp_path / "d.cache"
    D, _ = _run(curves, path)
    if damage == "truncated":
        path.write_bytes(path.read_bytes()[:-40])
    elif damage == "negative":
        _rewrite(path, lambda a: a.update(distance=-a["distance"]))
    elif damage == "forged":  # plausible distances, but not the ones solved
        _rewrite(path, lambda a: a.update(distance=a["distance"] * 0.5))
    elif damage == "bad key":
        _rewrite(path, lambda a: a.update(source=np.array([b"x" * 32] * len(a["source"]),
                                                          dtype="S32")))
    elif damage == "old format":
        _rewrite(path, lambda a: [a.pop("magic"), a.pop("digest"),
                                  a.update(format=np.int64(1))])
    elif damage == "no digest":
        _rewrite(path, lambda a: a.pop("digest"))
    elif damage == "text key":
        _rewrite(path, lambda a: a.update(options=a["options"].astype(str)))
    else:
        _rewrite(path, lambda a: a.update(magic=np.str_("something else")))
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


def test_a_file_that_is_not_a_cache_is_refused_and_kept(curves, tmp_path):
    for name, data in (("notes.txt", b"my thesis notes\n"), ("d.npy", b"\x93NUMPY junk"),
                       ("other.zip", None)):
        path = tmp_path / name
        if data is None:
            import zipfile

            with zipfile.ZipFile(path, "w") as zf:
                zf.writestr("chapter1.txt", "important")
            data = path.read_bytes()
        else:
            path.write_bytes(data)
        with pytest.raises(InputError, match="not a morph-app distance cache"):
            distance_matrix(curves, n_samples=N, jobs=1, cache=path)
        assert path.read_bytes() == data


def test_special_files_and_links_are_refused_before_work(curves, tmp_path):
    import os

    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    target = tmp_path / "victim.txt"
    target.write_text("keep")
    (tmp_path / "link.cache").symlink_to(target)
    for path, words in ((fifo, "not a regular file"), ("/dev/null", "not a regular file"),
                        (tmp_path / "link.cache", "symbolic link")):
        with pytest.raises(InputError, match=words):
            distance_matrix(curves, n_samples=N, jobs=1, cache=path)
    assert target.read_text() == "keep"


def test_a_read_only_folder_is_found_before_any_pair(curves, tmp_path):
    import os

    ro = tmp_path / "ro"
    ro.mkdir()
    os.chmod(ro, 0o555)
    try:
        if os.access(ro, os.W_OK):
            pytest.skip("running as root: permissions are not enforced")
        with pytest.raises(InputError, match="not writable"):
            distance_matrix(curves, n_samples=N, jobs=1, cache=ro / "d.cache",
                            progress=lambda d, t: pytest.fail("work started"))
    finally:
        os.chmod(ro, 0o755)


def test_two_runs_sharing_a_cache_keep_each_others_pairs(curves, tmp_path):
    from morph_app.collections.cache import PairCache, options_key
    from morph_app.collections.inputs import solve_options

    path = tmp_path / "d.cache"
    key = options_key(solve_options({"n_samples": N}))
    first, second = PairCache(path, key), PairCache(path, key)  # both opened empty
    first.put("a" * 32, "b" * 32, 1.0)
    second.put("c" * 32, "d" * 32, 2.0)
    first.save()
    second.save()  # the last writer merges, it does not drop the first's pair
    again = PairCache(path, key)
    assert again.get("a" * 32, "b" * 32) == 1.0 and again.get("c" * 32, "d" * 32) == 2.0


def test_a_failed_final_save_is_a_warning_and_the_result_stands(curves, tmp_path,
                                                                monkeypatch):
    import os

    from morph_app.collections.cache import CacheSaveWarning, PairCache

    path = tmp_path / "d.cache"
    real_replace = PairCache._replace
    D0 = distance_matrix(curves, n_samples=N, jobs=1)
    calls = []

    def full_disk(self, entries):
        calls.append(len(entries))
        if len(calls) > 1:  # the creation succeeds, the final save finds the disk full
            raise OSError(28, os.strerror(28))
        real_replace(self, entries)

    monkeypatch.setattr(PairCache, "_replace", full_disk)
    with pytest.warns(CacheSaveWarning, match="No space left"):
        D = distance_matrix(curves, n_samples=N, jobs=1, cache=path)
    np.testing.assert_array_equal(D, D0)


def test_no_temporary_files_left(curves, tmp_path):
    _run(curves, tmp_path / "d.cache")
    assert [p.name for p in tmp_path.iterdir()] == ["d.cache"]


def test_a_file_put_under_the_cache_name_during_a_job_is_not_replaced(tmp_path):
    from morph_app.collections.cache import CacheSaveWarning, PairCache

    path = tmp_path / "d.cache"
    cache = PairCache(path, "k" * 32)
    cache.put("a" * 32, "b" * 32, 1.0)
    path.write_text("the user's notes, saved here by mistake")
    with pytest.warns(CacheSaveWarning, match="no longer a morph-app distance cache"):
        cache.save()
    assert path.read_text() == "the user's notes, saved here by mistake"


def test_two_processes_sharing_a_cache_lose_no_pair(tmp_path):
    """Two `distances` runs at once on one cache (F11): every pair of both is in it after."""
    import subprocess
    import sys
    from pathlib import Path

    from morph_app.collections.cache import PairCache

    t = np.linspace(0, 1, 40)
    for k in range(6):
        np.savetxt(tmp_path / f"c{k}.csv", np.c_[t, np.sin(2 * np.pi * t * (1 + 0.15 * k))],
                   delimiter=",")
    cache = tmp_path / "shared.cache"
    root = Path(__file__).resolve().parents[2]

    def run(ks, out):
        return subprocess.Popen(
            [sys.executable, "-m", "morph_app", "distances",
             *(str(tmp_path / f"c{k}.csv") for k in ks), "--out", str(tmp_path / out),
             "--samples", "30", "--jobs", "1", "--cache", str(cache)],
            cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)

    # the cache exists first, so both runs open the same (empty) cache
    PairCache(cache, "0" * 32)
    first, second = run(range(0, 4), "A.csv"), run(range(2, 6), "B.csv")
    for proc in (first, second):
        assert proc.wait(timeout=300) == 0, proc.stderr.read()
    with np.load(cache) as data:
        pairs = set(zip(data["source"].tolist(), data["target"].tolist(), strict=True))
    assert len(pairs) == 6 + 6 - 1  # c2-c3 is in both runs
