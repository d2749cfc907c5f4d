"""The curves document: two curves, landmark pairs, solver options and the last result.

Views take a :class:`Document` and subscribe to one event per field
(``doc.events.landmarks.connect(self._on_landmarks)``); edits are
:class:`~morph_app.model.curves.edits.Edit` values applied with :meth:`Document.apply`, which the
Qt side wraps in undo commands. The solver settings are the core's one validated options
type, :class:`~morph_app.core.options.SolveOptions`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...animation.timing import Timing
from ...core.curve import Curve
from ...core.errors import InputError
from ...core.options import SolveOptions
from ..events import Emitter
from .crossing import Crossings, find_crossings
from .key_chain import KeyChain
from .solve import SolveOutput, SolveRequest
from .timing_state import timing_from_settings, timing_to_settings

__all__ = [
    "CURVE_ROLES",
    "Document",
    "DocumentEvents",
    "LandmarkPair",
    "PREDICTED_KEY",
    "predicted_from_text",
    "predicted_to_text",
    "settings_from_project",
    "settings_to_project",
]

CURVE_ROLES = ("source", "target")
_EDITABLE = ("source", "target", "landmarks", "settings", "auto_solve", "timing", "chain")


class DocumentEvents:
    """One :class:`Emitter` per document field, plus ``changed`` (the set of fields)."""

    def __init__(self):
        self.source = Emitter()
        self.target = Emitter()
        self.landmarks = Emitter()
        self.settings = Emitter()
        self.auto_solve = Emitter()
        self.timing = Emitter()
        self.chain = Emitter()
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


@dataclass
class _State:
    source: Curve | None = None
    target: Curve | None = None
    landmarks: tuple[LandmarkPair, ...] = ()
    settings: SolveOptions = SolveOptions()
    auto_solve: bool = True  # an app preference, never saved in projects
    timing: Timing = Timing()  # easing and holds of playback and export (saved)
    chain: KeyChain = field(default_factory=KeyChain)  # the Keys dock's chain (saved)
    output: SolveOutput | None = None
    file_path: str | None = None


class Document:
    """Two curves, landmark pairs, solver options and the last solve output.

    Read fields as attributes (``doc.source``); change them with :meth:`apply` (edits, the
    undo stack goes through it) or :meth:`set_output` / :meth:`set_file_path` (not edits).

    Events
    ------
    events.source, events.target, events.landmarks, events.settings, events.auto_solve,
    events.timing, events.chain,
    events.output, events.file_path : emitted with the new value after a change.
    events.changed : emitted with the set of changed field names after every apply.
    """

    def __init__(self):
        self._s = _State()
        self.events = DocumentEvents()
        self.revision = 0  # bumps on every change that affects the solve
        self._crossings = None  # (landmarks, closed, Crossings) of the last crossings()
        self._pair_params = None  # (landmarks, output, arrays) of the last pair_param_array

    # -- read access ------------------------------------------------------------------
    source = property(lambda self: self._s.source)
    target = property(lambda self: self._s.target)
    landmarks = property(lambda self: self._s.landmarks)
    settings = property(lambda self: self._s.settings)
    auto_solve = property(lambda self: self._s.auto_solve)
    timing = property(lambda self: self._s.timing)
    chain = property(lambda self: self._s.chain)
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
            return self.output.partner_param(s0)
        return float(s0)

    def pair_params(self, i: int) -> tuple[float, float]:
        """``(s0, s1)`` of pair ``i``, with the predicted partner for an unmatched pair."""
        p = self.landmarks[i]
        return p.s0, (p.s1 if p.matched else self.partner_param(p.s0))

    def pair_param_array(self) -> tuple[np.ndarray, np.ndarray]:
        """``(L, 2)`` parameters ``(s0, s1)`` of every pair (an unmatched pair's predicted
        partner, as :meth:`pair_params`) and ``(L,)`` whether each is matched: the canvas's
        markers and the landmark list's rows, as arrays (1 000 pairs stay interactive).

        Computed once per state (the landmark tuple and the output are immutable; the
        views that ask after one edit share the arrays, which are read-only)."""
        lms = self.landmarks
        cached = self._pair_params
        if cached is not None and cached[0] is lms and cached[1] is self.output:
            return cached[2]
        n = len(lms)
        params = np.empty((n, 2))
        params[:, 0] = np.fromiter((p.s0 for p in lms), float, n)
        matched = np.fromiter((p.s1 is not None for p in lms), bool, n)
        params[:, 1] = np.fromiter((p.s1 if p.s1 is not None else np.nan for p in lms),
                                   float, n)
        for i in np.flatnonzero(~matched).tolist():
            params[i, 1] = self.pair_params(i)[1]
        params.setflags(write=False)
        matched.setflags(write=False)
        self._pair_params = (lms, self.output, (params, matched))
        return params, matched

    def crossings(self) -> Crossings:
        """Matched pairs the core refuses as hard landmarks (indices into ``landmarks``).

        Computed once per state: the answer is kept with the (immutable) landmark tuple
        and the closedness it was found for, so the views that ask after one edit (canvas,
        landmark list, status) share one computation.
        """
        landmarks = self.landmarks
        closed = bool(self.source is not None and self.source.closed)
        cached = self._crossings
        if cached is not None and cached[0] is landmarks and cached[1] == closed:
            return cached[2]
        found = _crossings_of(landmarks, closed)
        self._crossings = (landmarks, closed, found)
        return found

    def crossing(self) -> set[int]:
        """Indices of matched pairs that cross another pair (see :meth:`crossings`)."""
        return set(self.crossings().indices)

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
        from ...io import Project

        lms = [self.pair_params(i) for i in range(len(self.landmarks))]
        settings = settings_to_project(self.settings)
        unmatched = [i for i, p in enumerate(self.landmarks) if not p.matched]
        if unmatched:
            settings[PREDICTED_KEY] = predicted_to_text(unmatched)
        if self.timing != Timing():  # default timing: the file stays as before
            settings.update(timing_to_settings(self.timing))
        return Project(source=self.source, target=self.target,
                       landmarks=[(float(a), float(b)) for a, b in lms],
                       settings=settings, name=_stem(self.file_path),
                       chain=self.chain.to_project())

    def project_changes(self, project) -> dict:
        """The :meth:`apply` changes that load ``project`` (validated first).

        Pairs listed under the settings' ``predicted_landmarks`` come back unmatched.
        """
        settings = settings_from_project(project.settings)
        unmatched = predicted_from_text((project.settings or {}).get(PREDICTED_KEY),
                                        len(project.landmarks))
        pairs = tuple(LandmarkPair(float(a), None if i in unmatched else float(b))
                      for i, (a, b) in enumerate(project.landmarks))
        return {"source": project.source, "target": project.target,
                "landmarks": pairs, "settings": settings,
                "timing": timing_from_settings(project.settings),
                "chain": KeyChain.from_project(getattr(project, "chain", None))}


def settings_to_project(options: SolveOptions) -> dict:
    """A project file's ``settings``: the options as JSON scalars."""
    return options.as_dict()


def settings_from_project(settings: dict | None) -> SolveOptions:
    """Options from a project's ``settings``; missing or null keys keep their defaults.

    Keys this version does not know (a newer file, an app preference) are ignored; a bad
    value is an InputError with :class:`SolveOptions`' own message.
    """
    given = {k: v for k, v in dict(settings or {}).items() if v is not None}
    try:
        return SolveOptions.from_mapping(given, strict=False)
    except InputError as exc:
        raise InputError(f"project settings: {exc}") from None


# -- unmatched pairs in project files ------------------------------------------------------
# A project's landmarks are (s0, s1) pairs, so other readers see every pair; an unmatched
# pair is saved with its predicted partner and listed under this settings key (settings
# keep JSON scalars, hence a text of indices), so it stays unmatched after a reopen.
PREDICTED_KEY = "predicted_landmarks"


def predicted_to_text(indices) -> str:
    """``[0, 2]`` -> ``"0,2"`` (zero-based pair indices)."""
    return ",".join(str(int(i)) for i in indices)


def predicted_from_text(text, n_pairs: int) -> frozenset[int]:
    """The pair indices in a ``predicted_landmarks`` value (None or "" -> none).

    Raises
    ------
    InputError
        Not a comma-separated list of pair indices in ``[0, n_pairs)``.
    """
    if text is None or text == "":
        return frozenset()
    if not isinstance(text, str):
        raise InputError(f"project settings: {PREDICTED_KEY} must be text such as \"0,2\", "
                         f"got {text!r}")
    out = set()
    for part in text.split(","):
        part = part.strip()
        if not part.isdigit() or int(part) >= n_pairs:
            raise InputError(f"project settings: {PREDICTED_KEY} lists {part!r}, which is not "
                             f"the index of one of the {n_pairs} landmark pair(s)")
        out.add(int(part))
    return frozenset(out)


# -- helpers -------------------------------------------------------------------------------
def _crossings_of(landmarks: tuple[LandmarkPair, ...], closed: bool) -> Crossings:
    """:func:`find_crossings` of the matched pairs, indices into all of ``landmarks``."""
    idx = [i for i, p in enumerate(landmarks) if p.matched]
    found = find_crossings([(landmarks[i].s0, landmarks[i].s1) for i in idx], closed)
    if not found:
        return found
    return Crossings(pairs=tuple((idx[a], idx[b]) for a, b in found.pairs),
                     indices=frozenset(idx[k] for k in found.indices),
                     message=found.message)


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
    elif name == "settings" and not isinstance(value, SolveOptions):
        raise TypeError("settings must be SolveOptions")
    elif name == "auto_solve" and not isinstance(value, bool):
        raise TypeError("auto_solve must be True or False")
    elif name == "timing" and not isinstance(value, Timing):
        raise TypeError("timing must be a Timing")
    elif name == "chain" and not isinstance(value, KeyChain):
        raise TypeError("chain must be a KeyChain")
