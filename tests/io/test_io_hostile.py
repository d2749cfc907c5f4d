"""Input that used to crash or hang the loaders: each is now a clear InputError, fast."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

import morph_app as ma
from morph_app.io import Project, curve_files, load_curve, load_project, save_project
from morph_app.io.svg_safety import MAX_SVG_NUMBERS


def _svg(body: str) -> bytes:
    return f'<svg xmlns="http://www.w3.org/2000/svg">{body}</svg>'.encode()


def _write(tmp_path, name, data):
    p = tmp_path / name
    p.write_bytes(data if isinstance(data, bytes) else data.encode())
    return p


@pytest.mark.filterwarnings("ignore:SVG shape")
@pytest.mark.parametrize("d", ["M 10 10 Z", "M 10 10 z M 3 3 Z", "M 5 5 L 5 5 Z"])
def test_svg_single_point_path(tmp_path, d):
    with pytest.raises(ma.InputError, match="single point|points coincide"):
        load_curve(_write(tmp_path, "p.svg", _svg(f'<path d="{d}"/>')))


def test_svg_over_the_coordinate_cap_is_refused_fast(tmp_path):
    n = MAX_SVG_NUMBERS // 2 + 10  # points of a polyline: two coordinates each
    d = "M 0 0 " + " ".join(f"L {k % 997} {k % 991}" for k in range(1, n))
    path = _write(tmp_path, "big.svg", _svg(f'<path d="{d}"/>'))
    started = time.process_time()
    with pytest.raises(ma.InputError, match=f"more than {MAX_SVG_NUMBERS} coordinates"):
        load_curve(path)
    # the refusal comes from a count, not from parsing: a fraction of the parse time
    assert time.process_time() - started < 20


def test_svg_cap_counts_use_expansion(tmp_path):
    d = "M 0 0 " + " ".join(f"L {k} {k % 7}" for k in range(1, 1000))  # ~2000 numbers
    uses = "".join('<use href="#p"/>' for _ in range(MAX_SVG_NUMBERS // 2000 + 5))
    path = _write(tmp_path, "use.svg", _svg(f'<defs><path id="p" d="{d}"/></defs>{uses}'))
    with pytest.raises(ma.InputError, match="coordinates"):
        load_curve(path)


def test_svg_just_under_the_cap_loads(tmp_path):
    d = "M 0 0 " + " ".join(f"L {k} {k % 7}" for k in range(1, 2000))
    curve = load_curve(_write(tmp_path, "ok.svg", _svg(f'<path d="{d}"/>')))
    assert len(curve) == 2000


@pytest.mark.parametrize("text, words", [
    ('{"points": [[0, ' + "9" * 5000 + "], [1, 1]]}", "5000 digits"),
    ('{"points": [[0, -' + "9" * 4301 + "], [1, 1]]}", "4301 digits"),
    ('{"points": [[0, 1' + "0" * 400 + "], [1, 1]]}", "too large for a float"),
    ('{"points": [[0, 0], [1, 1]], "params": [0, 1' + "0" * 400 + "]}", "too large"),
    ('{"points": [[0, 1e400], [1, 1]]}', "not finite"),
])
def test_json_curve_numbers(tmp_path, text, words):
    with pytest.raises(ma.InputError, match=words):
        load_curve(_write(tmp_path, "c.json", text))


@pytest.mark.parametrize("doc, words", [
    ({"version": 1, "settings": {"lam": 1e400}}, "finite"),  # written as Infinity
    ({"version": 1, "settings": {"lam": -1}}, "lam"),
    ({"version": 1, "settings": {"n_samples": 99999}}, "n_samples must be between"),
    ({"version": 1, "settings": {"neighborhood": 0}}, "neighborhood"),
    ({"version": 1, "settings": {"method": "fast"}}, "method"),
    ({"version": 1, "settings": {"rotation": "yes"}}, "rotation"),
    ({"curve_a": None, "landmarks": 5}, "format-0 'landmarks' must be a list"),
    ({"version": 1, "landmarks": 5}, "'landmarks' must be a list"),
    ({"version": 1, "landmarks": [[0.5, 0.5]] * 1001}, "at most 1000 landmark"),
    ({"version": 1, "settings": 5}, "'settings' must be an object"),
])
def test_corrupt_project_settings(tmp_path, doc, words):
    text = json.dumps(doc)
    path = _write(tmp_path, "p.morph.json", text)
    with pytest.raises(ma.InputError, match=words):
        load_project(path)


@pytest.mark.parametrize("text, words", [
    ('{"version": 1, "settings": {"lam": 1e400}}', "finite"),
    ('{"version": 1, "settings": {"lam": 1' + "0" * 400 + "}}", "lam"),
    ('{"version": 1, "settings": {"n_samples": ' + "9" * 5000 + "}}", "5000 digits"),
    ('{"version": ' + "9" * 5000 + "}", "5000 digits"),
    ('{"version": 1, "landmarks": [[0.5, 1' + "0" * 400 + "]]}", "too large"),
])
def test_project_numbers_beyond_floats(tmp_path, text, words):
    with pytest.raises(ma.InputError, match=words):
        load_project(_write(tmp_path, "p.morph.json", text))


def test_project_settings_come_back_in_canonical_types(tmp_path):
    p = tmp_path / "p.morph.json"
    p.write_text(json.dumps({"version": 1, "settings": {
        "n_samples": 150.0, "lam": 2, "method": "dp", "rotation": None, "auto_solve": True}}))
    s = load_project(p).settings
    assert s == {"n_samples": 150, "lam": 2.0, "method": "dp", "rotation": None,
                 "auto_solve": True}
    assert isinstance(s["n_samples"], int) and isinstance(s["lam"], float)
    save_project(p, Project(settings=s))
    assert load_project(p).settings == s


def test_tiny_curve_is_named_too_small():
    t = np.linspace(0, 1, 20)
    with pytest.raises(ma.InputError, match="too small"):
        ma.Curve(np.c_[t, t**2] * 1e-300)
    # the bound is documented and generous: 1e-90 is fine
    assert ma.Curve(np.c_[t, t**2] * 1e-90).length() == pytest.approx(
        ma.Curve(np.c_[t, t**2]).length() * 1e-90, rel=1e-12)


def test_input_size_is_capped_before_reading_everything(tmp_path, monkeypatch):
    monkeypatch.setattr(curve_files, "MAX_INPUT_BYTES", 1000)
    big = _write(tmp_path, "big.csv", "0,0\n" * 1000)
    with pytest.raises(ma.InputError, match="larger than"):
        load_curve(big)


def test_a_link_to_an_endless_device_is_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(curve_files, "MAX_INPUT_BYTES", 2**16)
    link = tmp_path / "zero.csv"
    link.symlink_to("/dev/zero")
    with pytest.raises(ma.InputError, match="larger than"):
        load_curve(link)


@pytest.mark.parametrize("kwargs, words", [
    ({"svg_samples": 2}, "svg_samples"),
    ({"svg_samples": 10**9}, "svg_samples"),
    ({"max_points": 1}, "max_points"),
    ({"max_points": 1.5}, "max_points"),
])
def test_loader_options_are_bounded(tmp_path, kwargs, words):
    p = _write(tmp_path, "c.csv", "0,0\n1,1\n")
    with pytest.raises(ma.InputError, match=words):
        load_curve(p, **kwargs)
