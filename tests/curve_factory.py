"""Random smooth test curves (importable from any test folder)."""

from morph_app.core.synthetic import random_smooth_curve as smooth_random_curve

__all__ = ["smooth_random_curve"]
