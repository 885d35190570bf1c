"""Sphinx configuration of the elastocav documentation.

Build (strict: every warning is an error, every tutorial executes)::

    python -m pip install -e ".[docs]" && python -m sphinx -W --keep-going -b html docs docs/_build/html

Why Sphinx (and not mkdocs-material + mkdocstrings): the docstrings of elastocav are written for
Sphinx -- ``:func:``/``:class:`` cross references, ``:math:`` and reST math blocks, Google-style
sections for napoleon -- and the peer codes py-pde and py-droplets use the same stack
(autodoc + sphinx-gallery), so their users find the same layout. mkdocstrings would render the
reST roles as literal text. The markdown pages (figures, discrepancy notes) go through myst-parser.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import generate  # noqa: E402  (docs/generate.py: tables from the code's own schema)

project = "elastocav"
author = "elastocav developers"
copyright = "2026, elastocav developers"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinx_gallery.gen_gallery",
    "myst_parser",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "tutorials/README.rst", "sg_execution_times.rst"]
myst_heading_anchors = 3

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "show-inheritance": False}
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True
nitpicky = False

sphinx_gallery_conf = {
    "examples_dirs": "tutorials",
    "gallery_dirs": "auto_tutorials",
    "filename_pattern": r"/t\d_",  # every tutorial executes
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
}

html_theme = "alabaster"
html_title = "elastocav"
html_static_path: list[str] = []


def setup(app):
    """Write the generated pages before Sphinx reads the sources."""
    generate.write_all(HERE / "_generated")
