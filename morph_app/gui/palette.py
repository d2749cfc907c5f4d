"""Moved to :mod:`morph_app.model.palette` (Qt-free); this name stays for old imports."""

from ..model.palette import *  # noqa: F403
from ..model.palette import __all__  # noqa: F401
