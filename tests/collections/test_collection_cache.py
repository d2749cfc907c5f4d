"""``cache=PATH``: resumable, incremental, keyed by data and settings, never trusted corrupt."""

import warnings

import numpy as np
import pytest
from solver_calls import solved_pairs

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


def _blocks(path):
    """(offset, count) of each block of a cache file."""
    from morph_app.collections.cache import _BLOCK, _HEADER, RECORD_BYTES

    data = path.read_bytes()
    out, offset = [], len(_HEADER)
    while offset < len(data):
        count = _BLOCK.unpack_from(data, offset)[1]
        out.append((offset, count))
        offset += _BLOCK.size + count * RECORD_BYTES
    return out


def _old_format_cache(path, n):
    """A cache of the earlier single-archive layout (format 2)."""
    keys = np.array([b"0" * 32] * n, dtype="S32")
    with open(path, "wb") as fh:
        np.savez(fh, magic=np.str_("morph-app pair cache"), format=np.int64(2), options=keys,
                 source=keys, target=keys, distance=np.ones(n), digest=np.str_("0" * 32))


@pytest.mark.parametrize("damage", ["truncated", "flipped", "forged", "negative",
                                    "bad marker", "huge count", "old format",
                                    "other format", "torn header"])
def test_corrupt_cache_is_reported_and_rebuilt(curves, tmp_path, damage):
    from morph_app.collections.cache import _BLOCK, _HEADER, _block_digest

    path = tmp_path / "d.cache"
    D, _ = _run(curves, path)
    raw = bytearray(path.read_bytes())
    (offset, count), = _blocks(path)
    payload = offset + _BLOCK.size
    if damage == "truncated":  # a run killed while it appended
        raw = raw[:-40]
    elif damage == "flipped":
        raw[payload + 60] ^= 0x01
    elif damage == "forged":  # plausible distances, but not the ones solved
        last = len(raw) - 8
        raw[last:] = np.float64(np.frombuffer(raw[last:], "<f8")[0] * 0.5).tobytes()
    elif damage == "negative":  # with a digest that matches: refused all the same
        recs = np.frombuffer(bytes(raw[payload:]), dtype=[("k", "S48"), ("d", "<f8")]).copy()
        recs["d"] = -recs["d"]
        body = recs.tobytes()
        raw[offset:] = _BLOCK.pack(b"PB03", count, _block_digest(count, body)) + body
    elif damage == "bad marker":
        raw[offset:offset + 4] = b"XXXX"
    elif damage == "huge count":
        raw[offset + 4:offset + 8] = (2**31).to_bytes(4, "little")
    elif damage == "old format":
        _old_format_cache(path, 3)
        raw = bytearray(path.read_bytes())
    elif damage == "other format":
        raw[len(_HEADER) - 4:len(_HEADER)] = (2).to_bytes(4, "little")
    else:
        raw = raw[:len(_HEADER) - 3]
    path.write_bytes(bytes(raw))
    with pytest.warns(CacheWarning, match="corrupt"):
        D2, calls = _run(curves, path)
    assert calls[0] == (0, 6)  # nothing trusted
    np.testing.assert_array_equal(D, D2)
    _, calls = _run(curves, path)  # rebuilt: readable again
    assert calls == [(6, 6)]


def test_damage_in_a_later_block_keeps_the_earlier_blocks(curves, tmp_path):
    path = tmp_path / "d.cache"
    _run(curves[:3], path)  # block 1: 3 pairs
    _run(curves, path)      # block 2: the 3 new pairs
    (_, first), (second, _) = _blocks(path)
    raw = bytearray(path.read_bytes())
    raw[second + 30] ^= 0xFF
    path.write_bytes(bytes(raw))
    with pytest.warns(CacheWarning, match=f"block at byte {second} fails its digest"):
        _, calls = _run(curves, path)
    assert first == 3 and calls[0] == (3, 6)  # the first block's pairs stand
    assert [c for _, c in _blocks(path)] == [3, 3]  # the damaged block cut off, rebuilt
    _, calls = _run(curves, path)
    assert calls == [(6, 6)]




def test_a_resumed_run_solves_exactly_the_missing_pairs(curves, tmp_path, make_curve,
                                                        monkeypatch):
    path = tmp_path / "d.cache"
    items = curves + [make_curve(n=40, modes=3)]
    fresh = distance_matrix(items, n_samples=N, jobs=1)
    solved = solved_pairs(monkeypatch)
    _run(items[:4], path)
    assert sorted(solved) == [(i, j) for i in range(4) for j in range(i + 1, 4)]
    solved.clear()
    D, _ = _run(items, path)
    assert sorted(solved) == [(i, 4) for i in range(4)]  # the new curve's pairs, once each
    np.testing.assert_array_equal(D, fresh)  # exactly the fresh matrix
    solved.clear()
    D, _ = _run(items, path)
    assert solved == []
    np.testing.assert_array_equal(D, fresh)


def _three_blocks(curves, path, make_curve):
    items = curves + [make_curve(n=40, modes=3)]
    _run(items[:3], path)  # 3 pairs
    _run(items[:4], path)  # 3 new pairs
    _run(items, path)      # 4 new pairs
    assert [c for _, c in _blocks(path)] == [3, 3, 4]
    return items


@pytest.mark.parametrize("damage", ["payload", "marker", "count", "garbage"])
def test_damage_in_an_early_block_keeps_every_later_block(curves, tmp_path, make_curve,
                                                          monkeypatch, damage):
    path = tmp_path / "d.cache"
    items = _three_blocks(curves, path, make_curve)
    fresh = distance_matrix(items, n_samples=N, jobs=1)
    (first, _), (second, _), _ = _blocks(path)
    raw = bytearray(path.read_bytes())
    if damage == "payload":
        raw[first + 40] ^= 0x10
    elif damage == "marker":
        raw[first:first + 4] = b"\0\0\0\0"
    elif damage == "count":  # the frame now points into the second block
        raw[first + 4:first + 8] = (2).to_bytes(4, "little")
    else:  # bytes inserted between the first and second blocks
        raw[second:second] = b"PB03" + bytes(50)
    path.write_bytes(bytes(raw))
    solved = solved_pairs(monkeypatch)
    with pytest.warns(CacheWarning, match="corrupt.*every whole block is kept"):
        D, calls = _run(items, path)
    expected = 0 if damage == "garbage" else 3
    assert calls[0] == (10 - expected, 10) and len(solved) == expected
    np.testing.assert_array_equal(D, fresh)
    # repaired: the whole blocks, then the pairs solved again; no temporary file left
    assert sorted(c for _, c in _blocks(path)) == [3, 3, 4]
    assert [p.name for p in tmp_path.iterdir()] == ["d.cache"]
    solved.clear()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # read back without a warning, nothing solved
        D, calls = _run(items, path)
    assert calls == [(10, 10)] and solved == []
    np.testing.assert_array_equal(D, fresh)


def test_a_repair_killed_before_its_rename_leaves_the_old_file(curves, tmp_path, make_curve,
                                                               monkeypatch):
    import os

    from morph_app.collections.cache import CacheSaveWarning

    path = tmp_path / "d.cache"
    items = _three_blocks(curves, path, make_curve)
    (first, _), _, _ = _blocks(path)
    raw = bytearray(path.read_bytes())
    raw[first + 40] ^= 0x10
    path.write_bytes(bytes(raw))

    def killed(src, dst):
        raise OSError(5, os.strerror(5))

    monkeypatch.setattr(os, "replace", killed)
    with pytest.warns(CacheWarning) as said:
        D, _ = _run(items, path)
    assert any(issubclass(w.category, CacheSaveWarning) for w in said)
    assert path.read_bytes() == bytes(raw)  # the old file, whole blocks and all
    assert [p.name for p in tmp_path.iterdir()] == ["d.cache"]
    monkeypatch.undo()
    with pytest.warns(CacheWarning, match="corrupt"):
        _, calls = _run(items, path)
    assert calls[0] == (7, 10)  # the two later blocks are still read


def test_an_unreadable_cache_is_an_input_error(curves, tmp_path, monkeypatch):
    import os

    from morph_app.collections import cache as cache_module

    path = tmp_path / "d.cache"
    _run(curves, path)
    real = cache_module._open_regular

    def io_error(p, flags=os.O_RDONLY):
        if flags == os.O_RDONLY:
            raise OSError(5, os.strerror(5))
        return real(p, flags)

    monkeypatch.setattr(cache_module, "_open_regular", io_error)
    with pytest.raises(InputError, match="cannot be read.*Input/output error"):
        distance_matrix(curves, n_samples=N, jobs=1, cache=path)


def test_the_cache_is_appended_never_rewritten(curves, tmp_path, make_curve):
    path = tmp_path / "d.cache"
    _run(curves, path)
    before = path.read_bytes()
    more = curves + [make_curve(n=40, modes=3) for _ in range(2)]
    _, calls = _run(more, path)
    assert calls[0] == (6, 15)
    after = path.read_bytes()
    assert after[:len(before)] == before  # what was there is untouched
    assert [c for _, c in _blocks(path)] == [6, 9]


def test_a_job_appends_its_pairs_in_blocks_of_bounded_size(curves, tmp_path, monkeypatch,
                                                           make_curve):
    from morph_app.collections import cache as cache_module

    monkeypatch.setattr(cache_module, "FLUSH_RECORDS", 4)
    path = tmp_path / "d.cache"
    items = curves + [make_curve(n=40, modes=3) for _ in range(2)]  # 15 pairs
    D, _ = _run(items, path)
    assert [c for _, c in _blocks(path)] == [4, 4, 4, 3]
    D2, calls = _run(items, path)
    assert calls == [(15, 15)]
    np.testing.assert_array_equal(D, D2)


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
    second.save()  # the second appends after the first: it does not drop the first's pair
    again = PairCache(path, key)
    assert again.get("a" * 32, "b" * 32) == 1.0 and again.get("c" * 32, "d" * 32) == 2.0
    assert PairCache(path, "other settings").get("a" * 32, "b" * 32) is None


def _full_disk_after(calls_ok, monkeypatch):
    import os

    from morph_app.collections.cache import PairCache

    real_append = PairCache._append
    calls = []

    def full_disk(self, records):
        calls.append(len(records))
        if len(calls) > calls_ok:
            raise OSError(28, os.strerror(28))
        real_append(self, records)

    monkeypatch.setattr(PairCache, "_append", full_disk)
    return calls


def test_a_failed_final_save_is_a_warning_and_the_result_stands(curves, tmp_path,
                                                                monkeypatch):
    from morph_app.collections.cache import CacheSaveWarning

    path = tmp_path / "d.cache"
    D0 = distance_matrix(curves, n_samples=N, jobs=1)
    _full_disk_after(0, monkeypatch)
    with pytest.warns(CacheSaveWarning, match="No space left.*6 of this run's new pairs"):
        D = distance_matrix(curves, n_samples=N, jobs=1, cache=path)
    np.testing.assert_array_equal(D, D0)


def test_a_save_failing_during_the_job_drops_its_pairs_and_says_so_at_the_end(
        curves, tmp_path, monkeypatch, make_curve):
    from morph_app.collections import cache as cache_module
    from morph_app.collections.cache import CacheSaveWarning

    monkeypatch.setattr(cache_module, "FLUSH_RECORDS", 4)
    items = curves + [make_curve(n=40, modes=3) for _ in range(2)]  # 15 pairs
    path = tmp_path / "d.cache"
    calls = _full_disk_after(1, monkeypatch)  # the first block goes in, the second fails
    with pytest.warns(CacheWarning) as said:
        D = distance_matrix(items, n_samples=N, jobs=1, cache=path)
    messages = [str(w.message) for w in said]
    assert any("No space left" in m and "job goes on" in m for m in messages)
    last = [w for w in said if issubclass(w.category, CacheSaveWarning)]
    assert len(last) == 1 and "of this run's new pairs are not in it" in str(last[0].message)
    assert calls[:2] == [4, 4]
    monkeypatch.undo()
    _, progress = _run(items, path)
    assert progress[0][0] >= 4  # the block that went in is read back
    np.testing.assert_array_equal(D, distance_matrix(items, n_samples=N, jobs=1))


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
    from morph_app.collections.cache import options_key
    from morph_app.collections.inputs import solve_options

    pairs: set = set()
    store = PairCache(cache, options_key(solve_options({"n_samples": 30})))
    store.read(lambda s, t, d: pairs.update(zip(s.tolist(), t.tolist(), strict=True)))
    assert len(pairs) == 6 + 6 - 1  # c2-c3 is in both runs


def test_a_repair_by_one_run_keeps_the_pairs_another_run_appends(tmp_path):
    """Run A repairs (rewrites) the file while run B holds its own idea of where the file
    ends: B's next append goes after A's blocks, and nobody's pairs are lost."""
    from morph_app.collections.cache import _BLOCK, _HEADER, PairCache

    path = tmp_path / "d.cache"
    key = "settings"
    seed = PairCache(path, key)
    for k in range(3):  # three blocks of one pair
        seed.put(f"{k:032x}", f"{k + 50:032x}", 1.0 + k)
        seed.save()
    raw = bytearray(path.read_bytes())
    raw[len(_HEADER) + _BLOCK.size + 5] ^= 0x01  # the first block's payload
    path.write_bytes(bytes(raw))

    a, b = PairCache(path, key), PairCache(path, key)
    with pytest.warns(CacheWarning, match="fails its digest"):
        a.read(lambda s, t, d: None)
    with pytest.warns(CacheWarning, match="fails its digest"):
        b.read(lambda s, t, d: None)
    a.put("a" * 32, "b" * 32, 7.0)
    a.save()  # A repairs: a new file without the damaged block, and A's pair
    b.put("c" * 32, "d" * 32, 8.0)
    b.save()  # B finds another file under the name and appends after A's blocks
    again = PairCache(path, key)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        found = {}
        again.read(lambda s, t, d: found.update(
            {(x.hex(), y.hex()): v for x, y, v in zip(s, t, d.tolist(), strict=True)}))
    assert found == {(f"{k:032x}", f"{k + 50:032x}"): 1.0 + k for k in (1, 2)} | {
        ("a" * 32, "b" * 32): 7.0, ("c" * 32, "d" * 32): 8.0}
