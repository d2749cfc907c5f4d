"""Sphinx configuration of the morph_app documentation site.

Build (warnings are errors, every gallery example runs):
``python3 -m sphinx -W --keep-going -b html docs docs/_build/html``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # document the checkout, not an installed copy
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("MORPH_APP_NO_SETTINGS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import morph_app  # noqa: E402

project = "morph_app"
author = "the morph_app authors"
copyright = "the morph_app authors, MIT licence"
release = version = morph_app.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]

exclude_patterns = ["_build", "auto_examples/*.ipynb", "auto_examples/*.py",
                    "design.md", "**/*.md5"]
templates_path = ["_templates"]  # classes: the docstring, no inherited member lists
html_theme = "alabaster"
html_static_path = []
html_title = f"morph_app {release}"

autosummary_generate = True
autodoc_default_options = {"members": False}
autodoc_typehints = "none"  # numpydoc's Parameters say the types, with shapes
numpydoc_show_class_members = False
numpydoc_xref_param_type = False

sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"[\\/]plot_",  # run every gallery script
    # the figure scripts of the README write into examples/figures: not in the gallery
    "ignore_pattern": r"(^|[\\/])(fig3_open_curves|fig4_hands|motion_blend|letters)\.py$",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "image_scrapers": ("matplotlib",),
    "reset_modules": ("matplotlib",),
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "show_memory": False,
    "capture_repr": (),
}
