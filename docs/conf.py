"""Sphinx configuration of the reachpark documentation (API reference and workflows).

Build (warnings are errors; the code of the workflow pages runs as doctests)::

    sphinx-build -W -b html docs docs/_build/html
    sphinx-build -W -b doctest docs docs/_build/doctest
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
os.chdir(ROOT)  # the workflow pages name example files relative to the repository

project = "reachpark"
author = "reachpark developers"
extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.doctest",
    "sphinx.ext.intersphinx",
    "numpydoc",
    "matplotlib.sphinxext.plot_directive",
]
# Figures drawn from code when the docs build (the sign conventions of a controller).
plot_include_source = False
plot_html_show_source_link = False
plot_html_show_formats = False
plot_formats = [("png", 110)]
exclude_patterns = ["_build"]
html_theme = "alabaster"
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_validation_checks: set[str] = set()
nitpicky = False
intersphinx_mapping: dict[str, tuple[str, None]] = {}
# Docstring examples are run by pytest (--doctest-modules) with their module's names;
# here only the workflow pages' ``.. doctest::`` blocks run.
doctest_test_doctest_blocks = ""
doctest_global_setup = """
import reachpark
"""
suppress_warnings = ["ref.python"]
