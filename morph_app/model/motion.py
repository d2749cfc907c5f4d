"""Motion mode's model: two clips, their feature times, blend settings, playhead, result.

Qt-free, like the curves :class:`~morph_app.model.document.Document`: the Motion panel
observes a :class:`MotionModel` through its events and changes it through its methods;
:func:`run_blend` is the job body the worker runs (alignment, blend, kinematics).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..core.errors import InputError
from ..motion import (
    Alignment,
    BlendMethod,
    BlendResult,
    Motion,
    align_motions,
    blend_motions,
    detect_knee_crossings,
    foot_tracks,
    forward_kinematics,
)
from .events import Emitter

__all__ = ["CLIPS", "BlendRequest", "BlendOutput", "MotionModel", "MotionEvents", "run_blend"]

CLIPS = ("A", "B")


@dataclass(frozen=True)
class BlendRequest:
    """A snapshot of what to blend (immutable: the worker reads it freely).

    Attributes
    ----------
    a, b : Motion
    t : float
        Blend weight (0 gives ``a``).
    method : BlendMethod
    features : (times_a, times_b)
        Feature times in seconds (used by the ``features`` method).
    alignment : Alignment or None
        A cached alignment for these clips, method and features.
    """

    a: Motion
    b: Motion
    t: float
    method: BlendMethod
    features: tuple[tuple[float, ...], tuple[float, ...]]
    alignment: Alignment | None = None

    @property
    def key(self) -> tuple:
        """What the alignment depends on (not ``t``)."""
        return (self.method, self.features if self.method is BlendMethod.FEATURES else None)


@dataclass(frozen=True)
class BlendOutput:
    """The blend and what its views draw.

    Attributes
    ----------
    request : BlendRequest
    alignment : Alignment
    result : BlendResult
    positions : (n_frames, n_joints, 3) array
        World positions of the blend's joints.
    tracks : dict
        ``{"L": FootTrack, "R": FootTrack}`` measured from the clip's floor.
    """

    request: BlendRequest
    alignment: Alignment
    result: BlendResult
    positions: np.ndarray
    tracks: dict = field(repr=False)


def run_blend(request: BlendRequest, cancel=None) -> BlendOutput:
    """Align (unless cached) and blend ``request`` (runs in the worker thread)."""
    alignment = request.alignment
    if alignment is None:
        features = [list(f) for f in request.features] \
            if request.method is BlendMethod.FEATURES else "auto"
        alignment = align_motions(request.a, request.b, request.method, features,
                                  cancel=cancel)
    result = blend_motions(request.a, request.b, request.t, alignment=alignment)
    return BlendOutput(request=request, alignment=alignment, result=result,
                       positions=forward_kinematics(result.motion).positions,
                       tracks=foot_tracks(result.motion, floor="clip"))


class MotionEvents:
    """``clips``, ``features`` (clip name), ``settings``, ``output`` and ``frame``."""

    def __init__(self):
        self.clips = Emitter()
        self.features = Emitter()
        self.settings = Emitter()
        self.output = Emitter()
        self.frame = Emitter()


class MotionModel:
    """Two clips, feature times per clip, method and blend weight, playhead, last blend.

    Events
    ------
    events.clips : a clip changed (the clip name).
    events.features : a clip's feature times changed (the clip name).
    events.settings : the method or ``t`` changed.
    events.output : a new :class:`BlendOutput` (or None).
    events.frame : the playhead moved (the frame index).
    """

    def __init__(self):
        self.events = MotionEvents()
        self.clips: dict[str, Motion | None] = {n: None for n in CLIPS}
        self._features: dict[str, tuple[float, ...]] = {n: () for n in CLIPS}
        self.method = BlendMethod.FEATURES
        self.t = 0.5
        self.output: BlendOutput | None = None
        self.frame = 0
        self._alignments: dict[tuple, Alignment] = {}

    # -- clips and features -----------------------------------------------------------
    def set_clip(self, name: str, motion: Motion) -> None:
        """Set clip ``name``; the other clip, if loaded, must have the same skeleton."""
        other = self.clips[_other(name)]
        if other is not None:
            diff = other.skeleton.difference(motion.skeleton)
            if diff is not None:
                raise InputError(f"the two clips have different skeletons: {diff}")
        self.clips[name] = motion
        self._alignments.clear()
        self.events.clips.emit(name)
        self.set_features(name, ())

    def set_clips(self, a: Motion, b: Motion) -> None:
        diff = a.skeleton.difference(b.skeleton)
        if diff is not None:
            raise InputError(f"the two clips have different skeletons: {diff}")
        self.clips = {"A": None, "B": None}
        self.set_clip("A", a)
        self.set_clip("B", b)

    def features(self, name: str) -> tuple[float, ...]:
        return self._features[name]

    def set_features(self, name: str, times) -> None:
        times = tuple(sorted(float(t) for t in times))
        motion = self.clips[name]
        if motion is not None and any(not 0.0 <= t <= motion.duration for t in times):
            raise InputError(f"clip {name}: feature times must lie in [0, {motion.duration:g}] s")
        if times != self._features[name]:
            self._features[name] = times
            self._alignments = {k: v for k, v in self._alignments.items()
                                if k[0] is not BlendMethod.FEATURES}
            self.events.features.emit(name)

    def detect_features(self) -> None:
        """Feature times at the first three knee crossings of each loaded clip."""
        for name, motion in self.clips.items():
            if motion is not None:
                self.set_features(name, detect_knee_crossings(motion).times)

    # -- settings ---------------------------------------------------------------------
    def set_method(self, method) -> None:
        try:
            method = BlendMethod(method)
        except ValueError:
            names = ", ".join(m.value for m in BlendMethod)
            raise InputError(f"unknown blend method {method!r}; choose one of {names}") from None
        if method != self.method:
            self.method = method
            self.events.settings.emit(None)

    def set_t(self, t: float) -> None:
        t = float(t)
        if not 0.0 <= t <= 1.0:
            raise InputError(f"the blend weight t must lie in [0, 1], got {t}")
        if t != self.t:
            self.t = t
            self.events.settings.emit(None)

    # -- solving ----------------------------------------------------------------------
    @property
    def ready(self) -> bool:
        return all(m is not None for m in self.clips.values())

    def blend_request(self) -> BlendRequest | None:
        """What to blend now, or None until both clips are loaded."""
        if not self.ready:
            return None
        req = BlendRequest(a=self.clips["A"], b=self.clips["B"], t=self.t, method=self.method,
                           features=(self._features["A"], self._features["B"]))
        cached = self._alignments.get(req.key)
        return req if cached is None else replace(req, alignment=cached)

    def accept(self, output: BlendOutput) -> None:
        """Show ``output`` (the worker's newest result) and cache its alignment."""
        req = output.request
        if req.a is self.clips["A"] and req.b is self.clips["B"]:
            self._alignments[req.key] = output.alignment
        self.output = output
        self.events.output.emit(output)

    # -- playhead ---------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        return self.output.result.motion.n_frames if self.output is not None else 100

    @property
    def fraction(self) -> float:
        """Playhead position in [0, 1] (clips are shown at the same fraction)."""
        k = self.frame % max(self.n_frames, 1)
        return k / max(self.n_frames - 1, 1)

    def advance(self, frames: int = 1) -> None:
        self.frame += int(frames)
        self.events.frame.emit(self.frame)


def _other(name: str) -> str:
    if name not in CLIPS:
        raise KeyError(f"clip name must be 'A' or 'B', got {name!r}")
    return "B" if name == "A" else "A"
