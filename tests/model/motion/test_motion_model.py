"""Motion mode's model without Qt: clips, features, settings, requests, what the views draw."""

from pathlib import Path

import numpy as np
import pytest

from morph_app import InputError
from morph_app.model.motion.settings import MotionSettings
from morph_app.model.motion.state import MotionModel, run_blend
from morph_app.model.motion.views import contact_triples, playback_times
from morph_app.motion import (
    BlendMethod,
    blend_motions,
    detect_contacts,
    detect_knee_crossings,
    forward_kinematics,
    read_bvh,
)

RES = Path(__file__).resolve().parents[3] / "resources" / "motion"
A, B = RES / "walk_a.bvh", RES / "walk_b_delayed.bvh"
CMU = Path(__file__).resolve().parents[2] / "data" / "cmu_07_01_walk_30fps.bvh"


@pytest.fixture(scope="module")
def clips():
    return read_bvh(A), read_bvh(B)


@pytest.fixture(scope="module")
def blended(clips):
    m = MotionModel()
    m.set_clips(*clips)
    m.detect_features()
    m.set_t(0.3)
    out = run_blend(m.blend_request())
    m.accept(out)
    return m, out


def test_features_settings_and_a_blend_like_the_librarys(clips, blended):
    a, b = clips
    m, out = blended
    np.testing.assert_allclose(m.features("A"), detect_knee_crossings(a).times)
    assert out.request.t == 0.3 and out.request.method is BlendMethod.FEATURES
    expect = blend_motions(a, b, 0.3, "features",
                           features=[list(m.features("A")), list(m.features("B"))])
    np.testing.assert_allclose(out.result.motion.channels, expect.motion.channels, atol=1e-9)
    np.testing.assert_allclose(out.positions, forward_kinematics(expect.motion).positions,
                               atol=1e-9)
    # a new t reuses the alignment; new feature times or another setting do not
    m.set_t(0.6)
    assert m.blend_request().alignment is out.alignment
    m.set_settings(lock_feet=True)  # the blend's own option: same alignment
    assert m.blend_request().alignment is out.alignment
    m.set_settings(neighborhood=5)
    assert m.blend_request().alignment is None
    m.set_settings(neighborhood=7, lock_feet=False)
    assert m.blend_request().alignment is out.alignment
    m.set_features("A", [t + 0.01 for t in m.features("A")])
    assert m.blend_request().alignment is None


def test_events_name_what_changed(clips):
    m = MotionModel()
    seen = []
    for name in ("clips", "features", "settings", "output"):
        getattr(m.events, name).connect(lambda v, n=name: seen.append((n, v)))
    assert m.blend_request() is None
    m.set_clips(*clips)
    assert ("clips", "A") in seen and ("clips", "B") in seen
    seen.clear()
    m.set_t(0.25)
    assert seen == [("settings", m.settings)] and m.settings.t == 0.25
    m.set_t(0.25)  # no change, no event
    assert len(seen) == 1


def test_bad_settings_are_input_errors_and_change_nothing(clips):
    a, b = clips
    m = MotionModel()
    m.set_clips(a, b)
    before = m.settings
    for change, msg in ((dict(t=1.5), "blend weight"), (dict(method="magic"),
                        "unknown blend method"), (dict(neighborhood=0), "neighborhood"),
                        (dict(n_samples=2), "n_samples"), (dict(lam=-1.0), "lam"),
                        (dict(free_ends=True, cyclic=True), "exclude each other"),
                        (dict(feet="LeftFoot"), "LEFT,RIGHT"),
                        (dict(feet="LeftFoot,NoSuchJoint"), "NoSuchJoint"),
                        (dict(colour="red"), "unknown motion setting")):
        with pytest.raises(InputError, match=msg):
            m.set_settings(**change)
        assert m.settings == before
    with pytest.raises(InputError, match="feature times must lie"):
        m.set_features("A", [a.duration + 1.0])


def test_settings_reach_the_library_calls():
    s = MotionSettings(feet="LeftFoot, RightFoot", free_ends=True, min_overlap=0.7,
                       landmark_mode="soft", lam=3.0, n_samples=80)
    assert s.feet == ("LeftFoot", "RightFoot") and s.feet_spec == "LeftFoot,RightFoot"
    import inspect

    from morph_app.motion import align_motions

    params = inspect.signature(align_motions).parameters
    kwargs = s.align_kwargs()
    assert set(kwargs) <= set(params)  # only options the library takes
    assert kwargs["free_ends"] and kwargs["min_overlap"] == 0.7 and kwargs["lam"] == 3.0


def test_a_mismatched_skeleton_is_refused_and_keeps_the_clip(clips):
    m = MotionModel()
    m.set_clip("A", clips[0])
    with pytest.raises(InputError, match="different skeletons"):
        m.set_clip("B", read_bvh(CMU))
    assert m.clips["A"] is clips[0] and m.clips["B"] is None


def test_figure_contacts_are_the_detected_intervals(clips):
    a, _ = clips
    m = MotionModel()
    m.set_clips(*clips)
    fig = m.figure("A")
    assert fig.positions.shape == (a.n_frames, len(a.skeleton.joints), 3)
    assert fig.fps == pytest.approx(1.0 / a.frame_time)
    # against a plain loop over the masks
    expect = []
    for c in detect_contacts(a):
        k = 0
        while k < len(c.mask):
            if c.mask[k]:
                j = k
                while j + 1 < len(c.mask) and c.mask[j + 1]:
                    j += 1
                expect.append((k, j, c.side))
                k = j + 1
            else:
                k += 1
    assert sorted(fig.contacts) == sorted(expect) and {c[2] for c in expect} == {"L", "R"}
    assert contact_triples(detect_contacts(a)) == fig.contacts
    assert m.figure("A") is fig  # computed once


def test_playback_times_follow_the_blends_frames(clips, blended):
    a, b = clips
    _, out = blended
    r = out.result
    times = playback_times(r)
    n = r.motion.n_frames
    np.testing.assert_allclose(times.shared, np.arange(n) * r.motion.frame_time)
    np.testing.assert_allclose(times.a, r.frames_a * a.frame_time, atol=1e-12)
    np.testing.assert_allclose(times.b, r.frames_b * b.frame_time, atol=1e-12)
    assert np.all(np.diff(times.a) >= 0) and np.all(np.diff(times.b) >= 0)
    assert times.a[-1] <= a.duration + 1e-9 and times.b[-1] <= b.duration + 1e-9
    # the warp of the alignment, in seconds: at each feature of A, B's feature (hard)
    fa, fb = out.alignment.features
    np.testing.assert_allclose(np.interp(fa.times, out.warp.a, out.warp.b), fb.times,
                               atol=2 * b.frame_time)


def test_cyclic_blends_play_each_loop_modulo_its_period(clips):
    a, b = clips
    m = MotionModel()
    m.set_clips(a, b)
    m.set_settings(method="reparam", cyclic=True)
    out = run_blend(m.blend_request())
    times = out.times
    na, nb = out.alignment.frames
    assert times.period_a == pytest.approx(na * a.frame_time)
    assert times.period_b == pytest.approx(nb * b.frame_time)
    # unwrapped and nondecreasing; one period of B is played in all
    assert np.all(np.diff(times.b) >= 0)
    assert times.b[-1] - times.b[0] == pytest.approx(times.period_b, abs=2 * b.frame_time)
