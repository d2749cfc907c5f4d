"""Fuzzing every loader: garbage and mutations of valid files give a result or an InputError.

Loaders: curves (``.csv`` ``.txt`` ``.json`` ``.npy`` ``.svg``), projects and BVH motions
(``morph_app.motion.bvh.read_bvh``). Inputs: random bytes; byte-level mutations of a valid
file of each kind; structure-aware mutations (JSON values swapped for hostile ones —
5000-digit integers, 1e400, wrong types, deep nesting —, SVG path data from a grammar of
commands and numbers, BVH headers with hostile counts). Anything but a loaded result or an
:class:`InputError` fails the test, as does a hang: a CPU-time alarm far beyond any load
interrupts a loader stuck in a loop (a guard, not a timing claim: no time is asserted).
``tests/io/test_io_fuzz.py`` keeps the older, curve-only suite.
"""

from __future__ import annotations

import contextlib
import json
import signal
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import morph_app as ma
from morph_app.io import Project, load_curve, load_project, save_curve, save_project

FUZZ = settings(max_examples=40, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
HANG_CPU_S = 30.0  # far beyond any accepted input's load time: only a hang reaches it
ROOT = Path(__file__).resolve().parent
BVH_FILE = ROOT / "motion" / "cgspeed_snippet.bvh"


def _valid_files() -> dict[str, bytes]:
    t = np.linspace(0, 1, 25, endpoint=False)
    curve = ma.Curve(np.c_[np.cos(2 * np.pi * t), np.sin(4 * np.pi * t) + t], closed=True)
    out = {}
    with tempfile.TemporaryDirectory() as d:
        for ext in ("csv", "txt", "npy", "json", "svg"):
            save_curve(Path(d) / f"c.{ext}", curve)
            out[ext] = (Path(d) / f"c.{ext}").read_bytes()
        save_project(Path(d) / "p.morph.json",
                     Project(source=curve, target=curve.reversed(), landmarks=[(0.1, 0.3)],
                             settings={"lam": 1.0, "method": "dp", "n_samples": 100}))
        out["project"] = (Path(d) / "p.morph.json").read_bytes()
    out["svg_curved"] = (b'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 20 20">'
                         b'<g transform="rotate(10)"><path d="M1 1 C 5 0 9 9 3 8 Q 2 2 1 1'
                         b' Z"/><circle cx="3" cy="4" r="2"/></g></svg>')
    out["bvh"] = BVH_FILE.read_bytes()
    return out


VALID = _valid_files()
KINDS = ["csv", "txt", "npy", "json", "svg", "svg_curved", "project", "bvh"]


def _read_bvh(path):
    from morph_app.motion.bvh import read_bvh

    return read_bvh(path)


def load(kind: str, data: bytes) -> None:
    """Load ``data`` as ``kind``: a result or an InputError with a message, nothing else."""
    name = {"project": "p.morph.json", "bvh": "m.bvh"}.get(kind, f"f.{kind.split('_')[0]}")
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / name
        path.write_bytes(data)
        with warnings.catch_warnings(), _hang_guard(kind, data):
            warnings.simplefilter("ignore")
            try:
                if kind == "project":
                    load_project(path)
                elif kind == "bvh":
                    _read_bvh(path)
                else:
                    load_curve(path, max_points=2000)
            except ma.InputError as exc:
                assert str(exc).strip(), "an InputError must say what is wrong"


class LoaderHung(BaseException):
    """Raised by the CPU-time alarm; a BaseException so no loader's handler can swallow it."""


@contextlib.contextmanager
def _hang_guard(kind: str, data: bytes):
    """Interrupt a loader still running after HANG_CPU_S of CPU time.

    Measuring the time after the call, as an assertion, cannot catch a loader that never
    returns; an alarm can. Where there is no profiling timer (Windows) there is no guard.
    """
    if not hasattr(signal, "setitimer") or not hasattr(signal, "SIGPROF"):
        yield
        return

    def hung(_signum, _frame):
        raise LoaderHung(f"the {kind} loader hung on {len(data)} bytes: {data[:80]!r}")

    previous = signal.signal(signal.SIGPROF, hung)
    signal.setitimer(signal.ITIMER_PROF, HANG_CPU_S)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0.0)
        signal.signal(signal.SIGPROF, previous)


@st.composite
def byte_mutations(draw, kind: str) -> bytes:
    data = bytearray(VALID[kind])
    for _ in range(draw(st.integers(1, 8))):
        if not data:
            break
        op = draw(st.sampled_from(["flip", "delete", "insert", "truncate", "dup", "digit"]))
        i = draw(st.integers(0, len(data) - 1))
        if op == "flip":
            data[i] = draw(st.integers(0, 255))
        elif op == "delete":
            del data[i: i + draw(st.integers(1, 32))]
        elif op == "insert":
            data[i:i] = draw(st.binary(min_size=1, max_size=16))
        elif op == "truncate":
            del data[i:]
        elif op == "dup":
            j = draw(st.integers(i, min(len(data), i + 64)))
            data[i:i] = data[i:j]
        else:  # a run of digits: long numbers, huge counts
            data[i:i] = b"9" * draw(st.sampled_from([1, 20, 400, 5000]))
    return bytes(data)


HOSTILE_SCALARS = st.sampled_from([
    None, True, False, 0, -1, 1.5, -0.0, 1e308, 1e-320, "x", "", [], {}, [[]], [None],
    float("inf"), float("nan"), 10**400, -(10**400), [0, 1], [[0, 0]], {"points": 5},
])


def _json_text(value) -> str:
    # NaN and infinities as Python's json writes them (NaN, Infinity): the loaders see them
    return json.dumps(value)


def _mutate_json(draw, doc):
    """Replace one value somewhere in ``doc`` by a hostile one (or nest it deeply)."""
    if isinstance(doc, dict) and doc and draw(st.booleans()):
        key = draw(st.sampled_from(sorted(doc)))
        doc = dict(doc)
        doc[key] = _mutate_json(draw, doc[key])
        return doc
    if isinstance(doc, list) and doc and draw(st.booleans()):
        k = draw(st.integers(0, len(doc) - 1))
        doc = list(doc)
        doc[k] = _mutate_json(draw, doc[k])
        return doc
    choice = draw(st.integers(0, 5))
    if choice == 0 and isinstance(doc, dict):
        doc = dict(doc)
        doc.pop(draw(st.sampled_from(sorted(doc))), None) if doc else None
        return doc
    if choice == 1:
        return [doc] * draw(st.integers(0, 3))
    return draw(HOSTILE_SCALARS)


@st.composite
def json_mutations(draw, kind: str) -> bytes:
    doc = json.loads(VALID[kind])
    for _ in range(draw(st.integers(1, 4))):
        doc = _mutate_json(draw, doc)
    text = _json_text(doc)
    if draw(st.integers(0, 9)) == 0:
        depth = draw(st.sampled_from([50, 5000, 200000]))
        text = "[" * depth + text + "]" * depth
    return text.encode()


# SVG path data from its grammar: commands, flags and numbers in every notation
SVG_NUMBER = st.one_of(
    st.integers(-1000, 1000).map(str),
    st.floats(allow_nan=True, allow_infinity=True, width=32).map(repr),
    st.sampled_from(["1e400", "-1e-400", ".5.5", "1e", "-", "9" * 400, "0"]),
)
SVG_TOKEN = st.one_of(st.sampled_from(list("MmLlHhVvCcSsQqTtAaZz") + [",", " "]), SVG_NUMBER)


@st.composite
def svg_documents(draw) -> bytes:
    d = " ".join(draw(st.lists(SVG_TOKEN, max_size=40)))
    shape = draw(st.sampled_from([
        f'<path d="{d}"/>',
        f'<polyline points="{d}"/>',
        f'<polygon points="{d}"/>',
        f'<g transform="scale({draw(SVG_NUMBER)})"><path d="{d}"/></g>',
        f'<circle cx="{draw(SVG_NUMBER)}" cy="0" r="{draw(SVG_NUMBER)}"/>',
        f'<rect width="{draw(SVG_NUMBER)}" height="{draw(SVG_NUMBER)}"/>',
        f'<ellipse rx="{draw(SVG_NUMBER)}" ry="1"/>',
        f'<line x2="{draw(SVG_NUMBER)}" y2="1"/>',
    ]))
    view = draw(st.sampled_from(["", ' viewBox="0 0 0 0"', ' viewBox="0 0 1e400 1"',
                                 ' viewBox="a b c d"', ' width="-5"']))
    return f'<svg xmlns="http://www.w3.org/2000/svg"{view}>{shape}</svg>'.encode()


@st.composite
def bvh_headers(draw) -> bytes:
    """The BVH snippet with hostile counts, frame times and nesting."""
    text = VALID["bvh"].decode()
    head, motion = text.split("MOTION", 1)
    frames = draw(st.sampled_from(["0", "-1", "1", "999999999999", "9" * 5000, "x", "2.5"]))
    frame_time = draw(st.sampled_from(["0", "-0.1", "nan", "inf", "1e-300", "0.0333",
                                       "1e308", "5e-324", "1e-9", "3600"]))
    rows = motion.strip().splitlines()[2:]
    rows = rows[: draw(st.integers(0, len(rows)))]
    nest = draw(st.sampled_from([0, 0, 50, 5000]))
    if nest:
        inner = "".join(f"JOINT j{k}\n{{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n"
                        for k in range(nest))
        head = head.replace("End Site", inner + "End Site", 1)
        head = head.replace("}\n", "}\n" + "}\n" * nest, 1)
    return (f"{head}MOTION\nFrames: {frames}\nFrame Time: {frame_time}\n"
            + "\n".join(rows) + "\n").encode()


@pytest.mark.parametrize("kind", KINDS)
@FUZZ
@given(data=st.binary(max_size=800))
def test_random_bytes(kind, data):
    load(kind, data)


@pytest.mark.parametrize("kind", KINDS)
@FUZZ
@given(data=st.data())
def test_byte_mutations_of_valid_files(kind, data):
    load(kind, data.draw(byte_mutations(kind)))


@pytest.mark.parametrize("kind", ["json", "project"])
@FUZZ
@given(data=st.data())
def test_json_value_mutations(kind, data):
    load(kind, data.draw(json_mutations(kind)))


@FUZZ
@given(doc=svg_documents())
def test_svg_from_the_path_grammar(doc):
    load("svg", doc)


@FUZZ
@given(doc=bvh_headers())
def test_bvh_hostile_headers(doc):
    load("bvh", doc)


@FUZZ
@given(text=st.text(alphabet="0123456789.,;eE+-nafi \t\n#xy\u00a0\ufeff", max_size=400))
def test_table_like_text(text):
    load("csv", text.encode())


# -- issue 33: a project's list of unmatched pairs, and the distance cache ------------------
@FUZZ
@given(text=st.one_of(st.text(max_size=12), HOSTILE_SCALARS))
def test_predicted_landmarks_setting(text):
    """Any value of ``predicted_landmarks`` loads, or is an InputError, also in the model."""
    doc = json.loads(VALID["project"])
    doc["settings"]["predicted_landmarks"] = text
    try:
        data = _json_text(doc).encode()
    except (TypeError, ValueError):
        return
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "p.morph.json"
        path.write_bytes(data)
        try:
            project = load_project(path)
            from morph_app.model.curves.document import Document

            Document().project_changes(project)
        except ma.InputError as exc:
            assert str(exc).strip()


def _valid_cache() -> tuple[bytes, str, dict]:
    from morph_app.collections.cache import PairCache

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "d.cache"
        cache = PairCache(path, "k" * 32)
        entries = {}
        for j in range(6):
            src, tgt = f"{j:032x}", f"{j + 100:032x}"
            cache.put(src, tgt, 0.1 * (j + 1))
            entries[(src, tgt)] = 0.1 * (j + 1)
        cache.save()
        return path.read_bytes(), "k" * 32, entries


CACHE_BYTES, CACHE_KEY, CACHE_ENTRIES = _valid_cache()


@FUZZ
@given(data=st.data())
def test_cache_mutations_are_refused_or_rebuilt_never_trusted(data):
    """A damaged cache is refused (not ours) or rebuilt with a warning; what it yields is
    never a value that was not stored."""
    from morph_app.collections.cache import PairCache

    raw = bytearray(CACHE_BYTES)
    for _ in range(data.draw(st.integers(1, 6))):
        i = data.draw(st.integers(0, len(raw) - 1))
        op = data.draw(st.sampled_from(["flip", "truncate", "insert"]))
        if op == "flip":
            raw[i] = data.draw(st.integers(0, 255))
        elif op == "truncate":
            del raw[i:]
        else:
            raw[i:i] = data.draw(st.binary(min_size=1, max_size=16))
        if not raw:
            break
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "d.cache"
        path.write_bytes(bytes(raw))
        with warnings.catch_warnings(), _hang_guard("cache", bytes(raw)):
            warnings.simplefilter("ignore")
            try:
                cache = PairCache(path, CACHE_KEY)
            except ma.InputError as exc:
                assert "not a morph-app distance cache" in str(exc)
                assert path.read_bytes() == bytes(raw)  # refused, and kept
                return
        for (src, tgt), value in CACHE_ENTRIES.items():
            assert cache.get(src, tgt) in (None, value)
