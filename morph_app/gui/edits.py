"""Moved to :mod:`morph_app.model.edits` (Qt-free); this name stays for old imports."""

from ..model.edits import *  # noqa: F403
from ..model.edits import __all__, rotation_about  # noqa: F401
