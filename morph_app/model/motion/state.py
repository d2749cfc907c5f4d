"""Motion mode's model: two clips, their feature times, blend settings and the last blend.

Qt-free, like the curves :class:`~morph_app.model.curves.document.Document`: the Motion panel
observes a :class:`MotionModel` through its events and changes it through its methods;
:func:`run_blend` is the job body the worker runs (alignment, blend, what the views draw).
The playhead is the view's (:mod:`morph_app.gui.motion.playhead`): it is no state of the blend.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

from ...core.errors import InputError
from ...motion import (
    Alignment,
    BlendMethod,
    BlendResult,
    Motion,
    align_motions,
    blend_motions,
    detect_knee_crossings,
    find_legs,
    foot_tracks,
)
from ..events import Emitter
from .settings import MotionSettings
from .views import (
    ClipFigure,
    PlaybackTimes,
    WarpCurve,
    clip_figure,
    playback_times,
    warp_curve,
)

__all__ = ["CLIPS", "BlendRequest", "BlendOutput", "MotionModel", "MotionEvents", "run_blend"]

CLIPS = ("A", "B")


@dataclass(frozen=True)
class BlendRequest:
    """A snapshot of what to blend (immutable: the worker reads it freely).

    Attributes
    ----------
    a, b : Motion
    settings : MotionSettings
    features : (times_a, times_b)
        Feature times in seconds (used by the ``features`` method).
    alignment : Alignment or None
        A cached alignment for these clips, settings and features.
    alignment_warnings : tuple of str
        What was warned when the cached alignment was made.
    """

    a: Motion
    b: Motion
    settings: MotionSettings
    features: tuple[tuple[float, ...], tuple[float, ...]]
    alignment: Alignment | None = None
    alignment_warnings: tuple[str, ...] = ()

    @property
    def t(self) -> float:
        return self.settings.t

    @property
    def method(self) -> BlendMethod:
        return self.settings.method

    @property
    def key(self) -> tuple:
        """What the alignment depends on (not ``t``)."""
        feats = self.features if self.method is BlendMethod.FEATURES else None
        return (self.settings.alignment_key, feats)


@dataclass(frozen=True, eq=False)
class BlendOutput:
    """The blend and what its views draw.

    Attributes
    ----------
    request : BlendRequest
    alignment : Alignment
    result : BlendResult
    figure : ClipFigure
        The blend's joints and contacts.
    times : PlaybackTimes
        Per blend frame, the instants of A and B it blends.
    warp : WarpCurve
        The alignment's time warp in seconds.
    tracks : dict
        ``{"L": FootTrack, "R": FootTrack}`` measured from the clip's floor (empty where
        the rig's feet are not known).
    warnings : tuple of str
        What the alignment fell back to or dropped (the status bar says it).
    """

    request: BlendRequest
    alignment: Alignment
    result: BlendResult
    figure: ClipFigure
    times: PlaybackTimes
    warp: WarpCurve
    tracks: dict
    warnings: tuple[str, ...] = ()

    @property
    def positions(self):
        """(F, J, 3) world positions of the blend's joints."""
        return self.figure.positions


def _align(request: BlendRequest, cancel) -> Alignment:
    """The alignment the CLI would make of these clips and settings, falling back as it
    does: feature lists of different lengths pair by time (a step one clip lacks drops
    out), a clip without feature times aligns without features (reparam), pairs the
    neighbourhood cannot honour are dropped — each with a warning, never a dead end."""
    s = request.settings
    if s.method is not BlendMethod.FEATURES:
        return align_motions(request.a, request.b, s.method, "auto", cancel=cancel,
                             **s.align_kwargs())
    fa, fb = request.features
    if not fa or not fb:
        warnings.warn(f"clip {'A' if not fa else 'B'} has no feature times: aligned "
                      "without features (reparam)", stacklevel=2)
        return align_motions(request.a, request.b, BlendMethod.REPARAM, "auto",
                             cancel=cancel, **s.align_kwargs())
    return align_motions(request.a, request.b, s.method, (list(fa), list(fb)),
                         cancel=cancel, pair_by_time=True, **s.align_kwargs())


def run_blend(request: BlendRequest, cancel=None) -> BlendOutput:
    """Align (unless cached) and blend ``request`` (runs in the worker thread); what the
    library warned about on the way is in :attr:`BlendOutput.warnings`."""
    s = request.settings
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        alignment = request.alignment if request.alignment is not None \
            else _align(request, cancel)
        result = blend_motions(request.a, request.b, s.t, alignment=alignment, feet=s.feet,
                               lock_feet=s.lock_feet)
    found = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    notes = tuple(dict.fromkeys([*request.alignment_warnings, *found]))
    figure = clip_figure("blend", result.motion, feet=s.feet, contacts=result.contacts)
    try:
        tracks = foot_tracks(result.motion, floor="clip", feet=s.feet)
    except InputError:
        tracks = {}
    return BlendOutput(request=request, alignment=alignment, result=result, figure=figure,
                       times=playback_times(result), warp=warp_curve(alignment),
                       tracks=tracks, warnings=notes)


class MotionEvents:
    """``clips``, ``features`` (clip name), ``settings`` and ``output``."""

    def __init__(self):
        self.clips = Emitter()
        self.features = Emitter()
        self.settings = Emitter()
        self.output = Emitter()


class MotionModel:
    """Two clips, feature times per clip, blend settings, the last blend.

    Events
    ------
    events.clips : a clip changed (the clip name).
    events.features : a clip's feature times changed (the clip name).
    events.settings : the settings changed (the new :class:`MotionSettings`).
    events.output : a new :class:`BlendOutput` (or None).
    """

    def __init__(self):
        self.events = MotionEvents()
        self.clips: dict[str, Motion | None] = {n: None for n in CLIPS}
        self.names: dict[str, str] = {n: "" for n in CLIPS}
        self._features: dict[str, tuple[float, ...]] = {n: () for n in CLIPS}
        self._figures: dict[str, ClipFigure] = {}
        self.settings = MotionSettings()
        self.output: BlendOutput | None = None
        self._alignments: dict[tuple, tuple[Alignment, tuple[str, ...]]] = {}

    # -- clips and features -----------------------------------------------------------
    def set_clip(self, name: str, motion: Motion, label: str = "") -> None:
        """Set clip ``name``; the other clip, if loaded, must have the same skeleton."""
        other = self.clips[_other(name)]
        if other is not None:
            diff = other.skeleton.difference(motion.skeleton)
            if diff is not None:
                raise InputError(f"the two clips have different skeletons: {diff}")
        self._check_feet(self.settings.feet, [motion])
        self.clips[name] = motion
        self.names[name] = label
        self._figures.pop(name, None)
        self._alignments.clear()
        if self.output is not None:
            self.output = None
            self.events.output.emit(None)
        self.events.clips.emit(name)
        self.set_features(name, ())

    def set_clips(self, a: Motion, b: Motion, labels: tuple[str, str] = ("", "")) -> None:
        diff = a.skeleton.difference(b.skeleton)
        if diff is not None:
            raise InputError(f"the two clips have different skeletons: {diff}")
        self._check_feet(self.settings.feet, [a, b])
        self.clips = {"A": None, "B": None}
        self.set_clip("A", a, labels[0])
        self.set_clip("B", b, labels[1])

    def figure(self, name: str) -> ClipFigure | None:
        """Clip ``name`` as the views draw it (computed once per clip and feet)."""
        motion = self.clips[name]
        if motion is None:
            return None
        if name not in self._figures:
            self._figures[name] = clip_figure(name, motion, feet=self.settings.feet)
        return self._figures[name]

    def features(self, name: str) -> tuple[float, ...]:
        return self._features[name]

    def check_features(self, name: str, times) -> tuple[float, ...]:
        """``times`` sorted, or ``InputError`` if they leave clip ``name``."""
        times = tuple(sorted(float(t) for t in times))
        motion = self.clips[name]
        if motion is not None and any(not 0.0 <= t <= motion.duration for t in times):
            raise InputError(f"clip {name}: feature times must lie in [0, {motion.duration:g}] s")
        return times

    def set_features(self, name: str, times) -> None:
        times = self.check_features(name, times)
        if times != self._features[name]:
            self._features[name] = times
            self._alignments = {k: v for k, v in self._alignments.items() if k[1] is None}
            self.events.features.emit(name)

    def detected_features(self) -> dict[str, tuple[float, ...]]:
        """The first three knee crossings of each loaded clip (not applied)."""
        return {name: tuple(detect_knee_crossings(m, feet=self.settings.feet).times)
                for name, m in self.clips.items() if m is not None}

    def detect_features(self) -> None:
        """Feature times at the first three knee crossings of each loaded clip."""
        for name, times in self.detected_features().items():
            self.set_features(name, times)

    # -- settings ---------------------------------------------------------------------
    @property
    def method(self) -> BlendMethod:
        return self.settings.method

    @property
    def t(self) -> float:
        return self.settings.t

    def set_settings(self, settings: MotionSettings | None = None, **changes) -> None:
        """New settings (a whole value, or changed fields); ``InputError`` leaves them."""
        new = (settings or self.settings).replace(**changes)
        if new.feet != self.settings.feet:
            self._check_feet(new.feet, [m for m in self.clips.values() if m is not None])
            self._figures.clear()  # contacts depend on the feet
        if new != self.settings:
            self.settings = new
            self.events.settings.emit(new)

    def set_method(self, method) -> None:
        self.set_settings(method=method)

    def set_t(self, t: float) -> None:
        self.set_settings(t=t)

    @staticmethod
    def _check_feet(feet, motions) -> None:
        if feet is not None:
            for m in motions:
                find_legs(m.skeleton, feet)  # a wrong joint name is an InputError now

    # -- solving ----------------------------------------------------------------------
    @property
    def ready(self) -> bool:
        return all(m is not None for m in self.clips.values())

    def blend_request(self) -> BlendRequest | None:
        """What to blend now, or None until both clips are loaded."""
        if not self.ready:
            return None
        req = BlendRequest(a=self.clips["A"], b=self.clips["B"], settings=self.settings,
                           features=(self._features["A"], self._features["B"]))
        cached = self._alignments.get(req.key)
        return req if cached is None else replace(req, alignment=cached[0],
                                                  alignment_warnings=cached[1])

    def accept(self, output: BlendOutput) -> bool:
        """Show ``output`` (the worker's newest result) and cache its alignment; False
        (nothing shown) when its clips were replaced meanwhile."""
        req = output.request
        if req.a is not self.clips["A"] or req.b is not self.clips["B"]:
            return False
        self._alignments[req.key] = (output.alignment, output.warnings)
        self.output = output
        self.events.output.emit(output)
        return True


def _other(name: str) -> str:
    if name not in CLIPS:
        raise KeyError(f"clip name must be 'A' or 'B', got {name!r}")
    return "B" if name == "A" else "A"
