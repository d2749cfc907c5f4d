"""The app's model: two curves, landmark pairs, solver settings and the last result.

Qt-free on purpose (napari's ``ViewerModel`` habit): views take a :class:`Document` and
subscribe to one event per field (``doc.events.landmarks.connect(self._on_landmarks)``);
edits are :class:`Edit` values (see :mod:`morph_app.gui.edits`) applied with
:meth:`Document.apply`, which the Qt side wraps in undo commands. Nothing here imports Qt,
so the whole model is tested without a QApplication.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from ..core.curve import Curve
from ..core.errors import InputError
from ..core.landmarks import crossing_indices as crossing_pairs

__all__ = [
    "Emitter",
    "DocumentEvents",
    "LandmarkPair",
    "SolverSettings",
    "SolveRequest",
    "SolveOutput",
    "Document",
    "METHODS",
    "LANDMARK_MODES",
    "crossing_pairs",
    "stroke_to_curve",
]

METHODS = ("dp", "gradient", "dp+gradient")
LANDMARK_MODES = ("soft", "hard")
CURVE_ROLES = ("source", "target")


class Emitter:
    """A minimal signal: ``connect(callback)``, ``disconnect(callback)``, ``emit(value)``."""

    __slots__ = ("_callbacks",)

    def __init__(self):
        self._callbacks: list[Callable[[Any], None]] = []

    def connect(self, callback: Callable[[Any], None]) -> Callable[[Any], None]:
        if callback not in self._callbacks:
            self._callbacks.append(callback)
        return callback

    def disconnect(self, callback: Callable[[Any], None]) -> None:
        if callback in self._callbacks:
            self._callbacks.remove(callback)

    def emit(self, value: Any = None) -> None:
        for cb in list(self._callbacks):
            cb(value)


class DocumentEvents:
    """One :class:`Emitter` per document field, plus ``changed`` (the set of fields)."""

    def __init__(self):
        self.source = Emitter()
        self.target = Emitter()
        self.landmarks = Emitter()
        self.settings = Emitter()
        self.output = Emitter()
        self.file_path = Emitter()
        self.changed = Emitter()


@dataclass(frozen=True)
class LandmarkPair:
    """A landmark ``(s0, s1)``: source parameter ``s0`` asks for ``φ(s0) ≈ s1``.

    ``s1 = None`` is an *unmatched* pair: the user placed it on the source but has not
    placed its partner yet; the partner is shown where the current match predicts (φ(s0))
    and the pair is not handed to the solver until it is matched.
    """

    s0: float
    s1: float | None = None

    @property
    def matched(self) -> bool:
        return self.s1 is not None


@dataclass(frozen=True)
class SolverSettings:
    """Everything the solver panel edits (the project file's ``settings``)."""

    method: str = "dp"
    lam: float = 0.0
    landmark_mode: str = "soft"
    n_samples: int = 200
    neighborhood: int = 7
    rotation: bool = True  # closed curves only: factor out rotation
    allow_reversal: bool = False
    max_iter: int = 200
    tol: float = 1e-6
    auto_solve: bool = True  # app-only, not saved in projects

    def __post_init__(self):
        if self.method not in METHODS:
            raise InputError(f"unknown method {self.method!r}; use one of {', '.join(METHODS)}")
        if self.landmark_mode not in LANDMARK_MODES:
            raise InputError(f"unknown landmark mode {self.landmark_mode!r}; use soft or hard")
        if not (math.isfinite(self.lam) and self.lam >= 0):
            raise InputError(f"lambda must be a number >= 0, got {self.lam}")
        if self.n_samples < 4:
            raise InputError(f"the solver needs at least 4 samples, got {self.n_samples}")
        if self.neighborhood < 1:
            raise InputError(f"the DP neighbourhood must be >= 1, got {self.neighborhood}")
        if self.max_iter < 1:
            raise InputError(f"gradient iterations must be >= 1, got {self.max_iter}")
        if not (self.tol > 0):
            raise InputError(f"the tolerance must be > 0, got {self.tol}")

    _PROJECT_KEYS = ("method", "lam", "landmark_mode", "n_samples", "neighborhood",
                     "rotation", "allow_reversal", "max_iter", "tol")

    def to_project_dict(self) -> dict:
        return {k: getattr(self, k) for k in self._PROJECT_KEYS}

    @classmethod
    def from_project_dict(cls, d: dict | None) -> SolverSettings:
        """Settings from a project's ``settings`` dict; missing keys keep their defaults."""
        d = dict(d or {})
        known = {f.name for f in fields(cls)}
        kw = {}
        casts = {"method": str, "landmark_mode": str, "lam": float, "n_samples": int,
                 "neighborhood": int, "max_iter": int, "tol": float}
        for key, value in d.items():
            if key not in known or value is None:
                continue  # rotation=None means "the default" (on for closed curves)
            try:
                kw[key] = casts[key](value) if key in casts else bool(value)
            except (TypeError, ValueError):
                raise InputError(f"project setting {key!r} has a bad value {value!r}") from None
        return cls(**kw)

    def match_kwargs(self, closed: bool) -> dict:
        """Keyword arguments of :func:`morph_app.match` for these settings."""
        kw = dict(lam=self.lam, method=self.method, landmark_mode=self.landmark_mode,
                  n_samples=self.n_samples, neighborhood=self.neighborhood,
                  max_iter=self.max_iter, tol=self.tol)
        if closed:
            kw["rotation"] = self.rotation
            kw["allow_reversal"] = self.allow_reversal
        return kw


@dataclass(frozen=True)
class SolveRequest:
    """A snapshot of what to solve: immutable, so the worker thread can read it freely."""

    revision: int
    source: Curve
    target: Curve
    landmarks: tuple[tuple[float, float], ...]
    settings: SolverSettings
    n_frames: int = 41
    with_baseline: bool = True  # also solve without landmarks (the comparison view)


@dataclass
class SolveOutput:
    """What the worker hands back: the match result and everything the views draw.

    Attributes
    ----------
    request_id : int
    request : SolveRequest
    result : object
        The :func:`morph_app.match` result.
    frames : (n_frames, n, d) array
        The geodesic, frame 0 = source, last = target ∘ φ.
    frame_params : (n,) array
        Source reference parameters of the frames' points.
    linear_frames : (n_frames, n, d) array
        The naive point-to-point linear blend at the same parameters.
    baseline_frames : (n_frames, n, d) array or None
        The morph without landmarks (λ = 0), when requested and there are landmarks.
    """

    request_id: int
    request: SolveRequest
    result: Any
    frames: np.ndarray
    frame_params: np.ndarray
    linear_frames: np.ndarray
    baseline_frames: np.ndarray | None = None
    baseline_result: Any = None

    def partner_param(self, s0: float) -> float:
        """Target parameter (of the target as given) that the match pairs with ``s0``."""
        res = self.result
        v = float(res.warp(s0))
        if self.request.target.closed:
            v %= 1.0
            if getattr(res, "reversed", False):
                v = (1.0 - v) % 1.0
        return min(max(v, 0.0), 1.0)


@dataclass
class _State:
    source: Curve | None = None
    target: Curve | None = None
    landmarks: tuple[LandmarkPair, ...] = ()
    settings: SolverSettings = field(default_factory=SolverSettings)
    output: SolveOutput | None = None
    file_path: str | None = None


_EDITABLE = ("source", "target", "landmarks", "settings")


class Document:
    """Two curves, landmark pairs, solver settings and the last solve output.

    Read fields as attributes (``doc.source``); change them with :meth:`apply` (edits, the
    undo stack goes through it) or :meth:`set_output` / :meth:`set_file_path` (not edits).

    Events
    ------
    events.source, events.target, events.landmarks, events.settings, events.output,
    events.file_path : emitted with the new value after a change.
    events.changed : emitted with the set of changed field names after every apply.
    """

    def __init__(self):
        self._s = _State()
        self.events = DocumentEvents()
        self.revision = 0  # bumps on every change that affects the solve

    # -- read access ------------------------------------------------------------------
    source = property(lambda self: self._s.source)
    target = property(lambda self: self._s.target)
    landmarks = property(lambda self: self._s.landmarks)
    settings = property(lambda self: self._s.settings)
    output = property(lambda self: self._s.output)
    file_path = property(lambda self: self._s.file_path)

    def curve(self, role: str) -> Curve | None:
        _check_role(role)
        return getattr(self._s, role)

    def snapshot(self, names=_EDITABLE) -> dict:
        """Current values of ``names`` (what an undo command stores)."""
        return {n: getattr(self._s, n) for n in names}

    # -- changes ----------------------------------------------------------------------
    def apply(self, changes: dict) -> dict:
        """Set editable fields at once; returns their previous values (for undo).

        Events fire after every field is set, so observers see a consistent document.
        """
        unknown = set(changes) - set(_EDITABLE)
        if unknown:
            raise KeyError(f"not editable document fields: {sorted(unknown)}")
        for name, value in changes.items():
            _validate(name, value)
        old = {}
        changed = []
        for name, value in changes.items():
            old[name] = getattr(self._s, name)
            if value is not old[name] and value != old[name]:
                setattr(self._s, name, value)
                changed.append(name)
        if changed:
            self.revision += 1
            for name in changed:
                getattr(self.events, name).emit(getattr(self._s, name))
            self.events.changed.emit(set(changed))
        return old

    def set_output(self, output: SolveOutput | None) -> None:
        self._s.output = output
        self.events.output.emit(output)

    def set_file_path(self, path: str | None) -> None:
        self._s.file_path = None if path is None else str(path)
        self.events.file_path.emit(self._s.file_path)

    # -- derived ----------------------------------------------------------------------
    def partner_param(self, s0: float) -> float:
        """Where the current match puts the partner of ``s0`` (φ(s0)); ``s0`` if unsolved."""
        if self.output is not None:
            try:
                return self.output.partner_param(s0)
            except Exception:  # a result from an older pair of curves: fall back below
                pass
        return float(s0)

    def pair_params(self, i: int) -> tuple[float, float]:
        """``(s0, s1)`` of pair ``i``, with the predicted partner for an unmatched pair."""
        p = self.landmarks[i]
        return p.s0, (p.s1 if p.matched else self.partner_param(p.s0))

    def crossing(self) -> set[int]:
        """Indices of matched pairs that are out of order with another pair."""
        idx = [i for i, p in enumerate(self.landmarks) if p.matched]
        closed = bool(self.source is not None and self.source.closed)
        pairs = [(self.landmarks[i].s0, self.landmarks[i].s1) for i in idx]
        return {idx[k] for k in crossing_pairs(pairs, closed)}

    def problem(self) -> str | None:
        """Why there is nothing to solve right now, or None."""
        if self.source is None and self.target is None:
            return "draw or load a source and a target curve"
        if self.source is None:
            return "draw or load a source curve"
        if self.target is None:
            return "draw or load a target curve"
        if self.source.closed != self.target.closed:
            return ("the source is " + ("closed" if self.source.closed else "open")
                    + " but the target is " + ("closed" if self.target.closed else "open")
                    + "; make both open or both closed")
        if self.source.dim != self.target.dim:
            return "source and target have different dimensions"
        return None

    def solve_request(self, n_frames: int = 41, with_baseline: bool = True) -> SolveRequest:
        """A snapshot for the worker. Raises InputError (see :meth:`problem`) if unsolvable."""
        why = self.problem()
        if why is not None:
            raise InputError(why)
        lms = tuple((p.s0, p.s1) for p in self.landmarks if p.matched)
        return SolveRequest(revision=self.revision, source=self.source, target=self.target,
                            landmarks=lms, settings=self.settings, n_frames=n_frames,
                            with_baseline=with_baseline and bool(lms))

    # -- projects ---------------------------------------------------------------------
    def to_project(self):
        """The document as a :class:`morph_app.io.Project` (unmatched pairs as predicted)."""
        from ..io import Project

        lms = [self.pair_params(i) for i in range(len(self.landmarks))]
        return Project(source=self.source, target=self.target,
                       landmarks=[(float(a), float(b)) for a, b in lms],
                       settings=self.settings.to_project_dict(),
                       name=_stem(self.file_path))

    def project_changes(self, project) -> dict:
        """The :meth:`apply` changes that load ``project`` (validated first)."""
        settings = SolverSettings.from_project_dict(getattr(project, "settings", {}))
        settings = replace(settings, auto_solve=self.settings.auto_solve)
        pairs = tuple(LandmarkPair(float(a), float(b)) for a, b in project.landmarks)
        return {"source": project.source, "target": project.target,
                "landmarks": pairs, "settings": settings}


# -- helpers -------------------------------------------------------------------------------
def _stem(path: str | None) -> str:
    if not path:
        return ""
    name = str(path).replace("\\", "/").rsplit("/", 1)[-1]
    for suffix in (".morph.json", ".json"):
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return name


def _check_role(role: str) -> None:
    if role not in CURVE_ROLES:
        raise KeyError(f"curve role must be 'source' or 'target', got {role!r}")


def _validate(name: str, value) -> None:
    if name in CURVE_ROLES:
        if value is not None and not isinstance(value, Curve):
            raise TypeError(f"{name} must be a Curve or None")
    elif name == "landmarks":
        if not isinstance(value, tuple) or not all(isinstance(p, LandmarkPair) for p in value):
            raise TypeError("landmarks must be a tuple of LandmarkPair")
        for p in value:
            for s in (p.s0, p.s1):
                if s is not None and not (0.0 <= s <= 1.0):
                    raise InputError(f"landmark parameter {s} is outside [0, 1]")
    elif name == "settings" and not isinstance(value, SolverSettings):
        raise TypeError("settings must be SolverSettings")


def stroke_to_curve(points, closed: bool, n: int, smoothing: float = 0.01) -> Curve:
    """A drawn stroke as a curve of ``n`` points evenly spaced in arc length.

    Parameters
    ----------
    points : (M, 2) array_like
        The raw stroke (mouse positions in data coordinates).
    closed : bool
    n : int
        Number of points of the result.
    smoothing : float
        Width of the Gaussian smoothing as a fraction of the stroke length (0: none).

    Raises
    ------
    InputError
        Fewer than two distinct points, or zero length.
    """
    from scipy.ndimage import gaussian_filter1d

    raw = Curve(np.asarray(points, dtype=float), closed=closed)
    m = max(4 * int(n), 400)
    dense = raw.resampled(m).points.copy()
    if smoothing > 0:
        sigma = float(smoothing) * m
        mode = "wrap" if closed else "nearest"
        smooth = gaussian_filter1d(dense, sigma, axis=0, mode=mode)
        if not closed:
            smooth[0], smooth[-1] = dense[0], dense[-1]  # a stroke keeps its end points
        dense = smooth
    return Curve(dense, closed=closed).resampled(int(n))
