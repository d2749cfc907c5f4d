"""Fuzzing the loaders: random bytes and mutated valid files raise InputError or load."""

import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import morph_app as ma
from morph_app.io import Project, load_curve, load_project, save_curve, save_project

FUZZ = settings(max_examples=50, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])
EXTS = ["csv", "txt", "npy", "json", "svg"]


def _valid_files() -> dict[str, bytes]:
    """One valid file per format (made once, in a temporary folder)."""
    t = np.linspace(0, 1, 25, endpoint=False)
    curve = ma.Curve(np.c_[np.cos(2 * np.pi * t), np.sin(4 * np.pi * t) + t], closed=True)
    out = {}
    with tempfile.TemporaryDirectory() as d:
        for ext in EXTS:
            save_curve(Path(d) / f"c.{ext}", curve)
            out[ext] = (Path(d) / f"c.{ext}").read_bytes()
        out["svg_curved"] = (b'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 20 20">'
                             b'<g transform="rotate(10)"><path d="M1 1 C 5 0 9 9 3 8 Q 2 2 1 1'
                             b' Z"/><circle cx="3" cy="4" r="2"/></g></svg>')
        save_project(Path(d) / "p.morph.json",
                     Project(source=curve, target=curve, landmarks=[(0.1, 0.3)],
                             settings={"lam": 1.0, "method": "dp"}))
        out["project"] = (Path(d) / "p.morph.json").read_bytes()
    return out


VALID = _valid_files()


def _load(ext: str, data: bytes):
    with tempfile.TemporaryDirectory() as d:
        name = "p.morph.json" if ext == "project" else f"f.{ext.split('_')[0]}"
        path = Path(d) / name
        path.write_bytes(data)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                if ext == "project":
                    load_project(path)
                else:
                    load_curve(path, max_points=2000)
            except ma.InputError as exc:
                assert str(exc)  # a message a user can read


@st.composite
def mutated(draw, key):
    data = bytearray(VALID[key])
    for _ in range(draw(st.integers(1, 6))):
        op = draw(st.sampled_from(["flip", "delete", "insert", "truncate", "dup"]))
        if not data:
            break
        i = draw(st.integers(0, len(data) - 1))
        if op == "flip":
            data[i] = draw(st.integers(0, 255))
        elif op == "delete":
            del data[i: i + draw(st.integers(1, 16))]
        elif op == "insert":
            data[i:i] = draw(st.binary(min_size=1, max_size=16))
        elif op == "truncate":
            del data[i:]
        else:
            j = draw(st.integers(i, min(len(data), i + 64)))
            data[i:i] = data[i:j]
    return bytes(data)


@pytest.mark.parametrize("ext", [*EXTS, "project"])
@FUZZ
@given(data=st.binary(max_size=600))
def test_random_bytes(ext, data):
    _load(ext, data)


@pytest.mark.parametrize("key", [*EXTS, "svg_curved", "project"])
@FUZZ
@given(data=st.data())
def test_mutated_valid_files(key, data):
    _load(key, data.draw(mutated(key)))


@FUZZ
@given(text=st.text(alphabet="0123456789.,;eE+-nai \t\n#xy", max_size=300))
def test_table_like_text(text):
    _load("csv", text.encode())
