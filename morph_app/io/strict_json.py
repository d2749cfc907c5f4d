"""JSON as the standard defines it: no ``NaN`` or ``Infinity`` in what a command writes.

Python's ``json`` writes ``Infinity`` for ``float("inf")``, which no strict reader (a
browser, ``jq``, most languages) accepts. :func:`strict_json_text` writes a non-finite
number as ``null`` — "no value" — so the file always parses.
"""

from __future__ import annotations

import json
import math

import numpy as np

__all__ = ["strict_json_text", "finite_or_none"]


def finite_or_none(doc):
    """``doc`` with every non-finite float (``nan``, ``±inf``) replaced by None."""
    if isinstance(doc, dict):
        return {k: finite_or_none(v) for k, v in doc.items()}
    if isinstance(doc, list | tuple):
        return [finite_or_none(v) for v in doc]
    if isinstance(doc, np.ndarray):
        return finite_or_none(doc.tolist())
    if isinstance(doc, float | np.floating):
        return float(doc) if math.isfinite(doc) else None
    if isinstance(doc, np.integer):
        return int(doc)
    if isinstance(doc, np.bool_):
        return bool(doc)
    return doc


def strict_json_text(doc, indent: int | None = 1) -> str:
    """``doc`` as strict JSON text (non-finite numbers as ``null``), with a final newline."""
    return json.dumps(finite_or_none(doc), indent=indent, allow_nan=False) + "\n"
