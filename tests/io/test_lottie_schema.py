"""The Lottie export against the Lottie Animation Community's JSON schema (Lottie 1.0).

The schema ships in ``lottie-specs`` (a test extra); skipped where it is not installed.
"""

import json

import pytest
from web_animation import FPS, hands_result, linear_morph

from morph_app.animation.timing import Timing
from morph_app.io.lottie import lottie_document, write_lottie

jsonschema = pytest.importorskip("jsonschema")
specs = pytest.importorskip("lottie_specs.resources")


@pytest.fixture(scope="module")
def validator():
    return jsonschema.Draft202012Validator(specs.load_specs())


def _errors(validator, doc) -> list[str]:
    return [f"{list(e.absolute_path)}: {e.message[:200]}" for e in validator.iter_errors(doc)]


@pytest.mark.parametrize("options", [
    {"timing": Timing("ease-in-out", hold_start=2, hold_end=3)},
    {"timing": Timing(), "pingpong": True, "hold_end_s": 0.1, "transparent": True},
])
def test_real_morph_is_valid_lottie(tmp_path, validator, options):
    res = hands_result()
    schedule = options.pop("timing").schedule(10, FPS)
    out = write_lottie(tmp_path / "hands.json", res.path_at(schedule.t), closed=True,
                       fps=FPS, times=schedule.t, **options)
    assert _errors(validator, json.loads(out.read_text())) == []


def test_the_schema_catches_a_broken_export(validator):
    frames, schedule, _, _ = linear_morph(Timing("ease-in"), n_frames=4)
    doc = lottie_document(frames, closed=False, times=schedule.t)
    assert _errors(validator, doc) == []
    keys = doc["layers"][0]["shapes"][0]["it"][0]["ks"]["k"]
    del keys[1]["t"]  # a keyframe without its time
    assert _errors(validator, doc)
