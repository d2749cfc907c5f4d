"""Human words for the settings, methods and modes the app shows (Edit menu, status bar).

One table, so the undo text ("Undo Set landmarks to hard"), the status bar and the
progress bar name a setting the same way.
"""

from __future__ import annotations

from ..core.options import LandmarkMode, Method, SolveOptions

__all__ = ["SETTING_WORDS", "METHOD_WORDS", "setting_words", "settings_text", "method_words"]

SETTING_WORDS: dict[str, str] = {
    "method": "method",
    "lam": "λ",
    "landmark_mode": "landmarks",
    "landmark_kind": "landmark term",
    "symmetric": "symmetric landmark term",
    "n_samples": "samples",
    "neighborhood": "DP neighbourhood",
    "rotation": "factor out rotation",
    "allow_reversal": "allow reversal",
    "max_iter": "gradient iterations",
    "tol": "gradient tolerance",
    "exact": "exact DP grid",
    "auto_solve": "re-solve automatically",
}

METHOD_WORDS: dict[Method, str] = {
    Method.AUTO: "DP + polish",
    Method.DP: "DP",
    Method.GRADIENT: "gradient descent",
    Method.DP_GRADIENT: "DP + gradient",
}

_VALUE_WORDS = {
    LandmarkMode.SOFT: "soft",
    LandmarkMode.HARD: "hard",
    True: "on",
    False: "off",
    None: "automatic",
}


def setting_words(name: str) -> str:
    """The words for setting ``name`` (a :class:`SolveOptions` field or ``auto_solve``)."""
    try:
        return SETTING_WORDS[name]
    except KeyError:
        raise KeyError(f"no words for setting {name!r}; add it to SETTING_WORDS") from None


def method_words(method) -> str:
    return METHOD_WORDS[Method(method)]


def _value_words(name: str, value) -> str:
    if name == "method":
        return method_words(value)
    if isinstance(value, bool) or value is None or isinstance(value, LandmarkMode):
        return _VALUE_WORDS[value]
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def settings_text(changes: dict) -> str:
    """Edit-menu text of a settings change: "Set λ to 12.5", "Set samples, λ"."""
    names = [n for n in SolveOptions.names() if n in changes]
    names += sorted(n for n in changes if n not in names)
    if len(names) == 1:
        name = names[0]
        if isinstance(changes[name], bool):
            return f"Turn {setting_words(name)} {_value_words(name, changes[name])}"
        return f"Set {setting_words(name)} to {_value_words(name, changes[name])}"
    return "Change " + ", ".join(setting_words(n) for n in names)
