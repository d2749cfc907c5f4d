"""Moved to :mod:`morph_app.model.mouse` (Qt-free); this name stays for old imports."""

from ..model.mouse import *  # noqa: F403
from ..model.mouse import __all__  # noqa: F401
