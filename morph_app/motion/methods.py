"""The blend methods by name (standard library only: the CLI's parser needs the choices
before anything numeric is imported)."""

from __future__ import annotations

from enum import StrEnum

__all__ = ["BlendMethod"]


class BlendMethod(StrEnum):
    """The four interpolation schemes of the paper's Figs. 5–6."""

    LINEAR = "linear"        # frame by frame on normalized time
    ELASTIC = "elastic"      # elastic distance, no reparametrization
    REPARAM = "reparam"      # after DP time alignment
    FEATURES = "features"    # ... with feature times as landmarks (Remark 9)
