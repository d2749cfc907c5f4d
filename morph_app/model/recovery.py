"""Crash recovery: which autosave to offer when a project is opened, and in what words.

The autosave of a saved project ``x.morph.json`` sits beside it (``.x.morph.json.autosave``,
:func:`morph_app.io.recovery_path`); an untitled project's goes to the per-user state
folder. Whenever a project is opened and its autosave is newer, the app offers it
(recover / open the saved version), showing both times. An autosave is deleted only after
that offer or after a successful save.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path

__all__ = ["RecoveryChoice", "RecoveryOffer", "find_recovery"]


class RecoveryChoice(StrEnum):
    RECOVER = "recover"   # open the autosave's state (unsaved), keep the autosave until a save
    SAVED = "saved"       # open the saved version and discard the autosave
    CANCEL = "cancel"     # open nothing, keep everything as it is


@dataclass(frozen=True)
class RecoveryOffer:
    """A newer autosave of a project that is being opened.

    Attributes
    ----------
    project : Path or None
        The project file (None: untitled work).
    autosave : Path
    project_time, autosave_time : float or None
        Modification times (seconds since the epoch); ``project_time`` is None for
        untitled work.
    """

    project: Path | None
    autosave: Path
    project_time: float | None
    autosave_time: float

    @property
    def question(self) -> str:
        """The dialog's text, with both times."""
        auto = _when(self.autosave_time)
        if self.project is None:
            return (f"morph-app did not close cleanly. Untitled work was autosaved at {auto}. "
                    "Recover it?")
        return (f"{self.project.name} has an autosave newer than the saved file "
                f"(morph-app did not close cleanly).\n\n"
                f"Saved version: {_when(self.project_time)}\n"
                f"Autosave: {auto}\n\n"
                "Recover the autosaved work, or open the saved version (the autosave is "
                "then discarded)?")


def _when(t: float | None) -> str:
    if t is None:
        return "never"
    return time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(t))


def find_recovery(project_path=None) -> RecoveryOffer | None:
    """The offer for ``project_path`` (None: untitled), or None when there is nothing newer.

    Raises
    ------
    OSError
        The state folder cannot be created or read.
    """
    from ..io.project import recovery_available

    rec = recovery_available(project_path)
    if rec is None:
        return None
    project = None if project_path is None else Path(project_path)
    project_time = project.stat().st_mtime if project is not None and project.is_file() \
        else None
    return RecoveryOffer(project=project, autosave=Path(rec), project_time=project_time,
                         autosave_time=Path(rec).stat().st_mtime)
