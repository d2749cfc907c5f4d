"""Where the bundled examples and clips live.

In a source checkout (the Quick start's editable install) they are the repository's
``resources/``; an installed wheel carries them under ``<prefix>/share/morph_app/`` (see
``[tool.setuptools.data-files]`` in pyproject.toml).
"""

from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["resource_dir"]

_CHECKOUT = Path(__file__).resolve().parent.parent / "resources"
_INSTALLED = Path(sys.prefix) / "share" / "morph_app"


def resource_dir(kind: str) -> Path:
    """The folder of one kind of bundled resource (``"examples"`` or ``"motion"``)."""
    for base in (_CHECKOUT, _INSTALLED):
        if (base / kind).is_dir():
            return base / kind
    return _CHECKOUT / kind
