"""Issue 35, item 6 on real outlines (MPEG-7): the cache appended in blocks survives a
``kill -9`` and damage, a resumed run solves exactly the missing pairs, and ``nearest``
answers from the cache or the saved matrix without solving them again."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest
from mpeg7_sets import N_SAMPLES, outlines
from solver_calls import solved_pairs

from morph_app.collections import CacheWarning, distance_matrix, nearest

ROOT = Path(__file__).resolve().parents[2]
FLUSH = 4  # records per block in these runs: 15 pairs make 4 blocks


@pytest.fixture(scope="module")
def shapes():
    curves = outlines()
    items = [np.ascontiguousarray(curves[c, s]) for c in (0, 3) for s in range(3)]
    names = [f"class{c}-{s}" for c in (0, 3) for s in range(3)]
    D = distance_matrix(items, closed=True, n_samples=N_SAMPLES, jobs=1, names=names)
    return items, names, D




def _records(path):
    """The record counts of the whole blocks of a cache file, and the bytes after them."""
    from morph_app.collections.cache import _BLOCK, _HEADER, RECORD_BYTES

    seen = []
    data = path.read_bytes()
    offset = len(_HEADER)
    while offset + _BLOCK.size <= len(data):
        count = _BLOCK.unpack_from(data, offset)[1]
        if offset + _BLOCK.size + count * RECORD_BYTES > len(data):
            break
        seen.append(count)
        offset += _BLOCK.size + count * RECORD_BYTES
    return seen, len(data) - offset


def test_a_run_killed_mid_job_resumes_with_only_the_missing_pairs(shapes, tmp_path,
                                                                  monkeypatch):
    from morph_app.collections import cache as cache_module

    items, names, fresh = shapes
    np.save(tmp_path / "items.npy", np.stack(items))
    cache = tmp_path / "d.cache"
    script = textwrap.dedent(f"""
        import os, signal, sys
        import numpy as np
        sys.path.insert(0, {str(ROOT)!r})
        from morph_app.collections import cache, distance_matrix
        cache.FLUSH_RECORDS = {FLUSH}
        items = list(np.load({str(tmp_path / "items.npy")!r}))

        def progress(done, total):
            if done >= 9:
                os.kill(os.getpid(), signal.SIGKILL)  # no finally, no final save

        distance_matrix(items, closed=True, n_samples={N_SAMPLES}, jobs=1,
                        cache={str(cache)!r}, progress=progress)
    """)
    proc = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    blocks, tail = _records(cache)
    kept = sum(blocks)
    assert blocks == [FLUSH] * len(blocks) and tail == 0 and 8 <= kept < 15
    # a torn block, as a kill during the append itself leaves it
    with open(cache, "ab") as fh:
        fh.write(b"PB03" + (FLUSH).to_bytes(4, "little") + os.urandom(60))

    monkeypatch.setattr(cache_module, "FLUSH_RECORDS", FLUSH)
    solved = solved_pairs(monkeypatch)
    with pytest.warns(CacheWarning, match="torn block"):
        D = distance_matrix(items, closed=True, n_samples=N_SAMPLES, jobs=1, names=names,
                            cache=cache)
    assert len(solved) == 15 - kept == len(set(solved))  # exactly the missing pairs
    np.testing.assert_array_equal(D, fresh)  # exactly the matrix of a fresh run
    assert D.names == fresh.names
    blocks, tail = _records(cache)
    assert sum(blocks) == 15 and tail == 0  # the torn tail was cut off

    # damage in an early block: only its pairs are solved again, every later block stands
    raw = bytearray(cache.read_bytes())
    raw[len(raw) - 15 * 56 + 10] ^= 0x40  # inside the first records
    cache.write_bytes(bytes(raw))
    solved.clear()
    with pytest.warns(CacheWarning, match="fails its digest"):
        D = distance_matrix(items, closed=True, n_samples=N_SAMPLES, jobs=1, cache=cache)
    assert 1 <= len(solved) <= FLUSH
    np.testing.assert_array_equal(D, fresh)

    # nearest: from the cache (pairs read in either direction) and from the saved matrix
    solved.clear()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the cache reads clean after the repair
        hits = nearest(items[4], items, k=6, closed=True, n_samples=N_SAMPLES, jobs=1,
                       cache=cache)
    assert solved == [(0, 5)]  # only the query against itself
    assert hits[0].index == 4
    others = [(h.index, h.distance) for h in hits[1:]]
    assert others == sorted(((j, fresh[4, j]) for j in range(6) if j != 4),
                            key=lambda p: (p[1], p[0]))
    assert {j for j, _ in others[:2]} == {3, 5}  # its own class first


def test_nearest_on_the_command_line_from_the_saved_matrix(shapes, tmp_path, capsys,
                                                           monkeypatch):
    from morph_app.cli import main
    from morph_app.collections import distances as distances_module

    items, names, fresh = shapes
    folder = tmp_path / "shapes"
    folder.mkdir()
    for name, c in zip(names, items, strict=True):
        np.savetxt(folder / f"{name}.csv", c, delimiter=",")
    out = tmp_path / "D.csv"
    assert main(["distances", str(folder), "--closed", "--samples", str(N_SAMPLES),
                 "--jobs", "1", "--out", str(out)]) == 0
    capsys.readouterr()
    monkeypatch.setattr(distances_module, "solve_pairs", None)  # nothing is solved
    for query in range(6):
        assert main(["nearest", str(folder / f"{names[query]}.csv"), "-k", "3",
                     "--distances", str(out), "--json", "-"]) == 0
        hits = json.loads(capsys.readouterr().out)["hits"]
        want = sorted((fresh[query, j], j) for j in range(6) if j != query)[:3]
        assert [h["name"] for h in hits] == [f"{names[j]}.csv" for _, j in want]
        assert [h["distance"] for h in hits] == [d for d, _ in want]
        assert hits[0]["name"][:6] == names[query][:6]  # 1-NN: the query's class
