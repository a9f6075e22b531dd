"""Sphinx configuration for pfik's documentation (built with warnings as errors)."""

from __future__ import annotations

import pfik

project = "pfik"
author = "pfik developers"
copyright = "2026, pfik developers"
release = pfik.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_nb",
]

# The notebooks are executed by the test suite (docs/execute_notebooks.py),
# which writes the executed copies rendered here; the build does not run them again.
nb_execution_mode = "off"
myst_enable_extensions = ["dollarmath", "colon_fence"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}

autosummary_generate = True
autodoc_typehints = "none"
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()

intersphinx_mapping: dict[str, tuple[str, None]] = {}
exclude_patterns = ["_build", "execute_notebooks.py", "**.ipynb_checkpoints"]
html_theme = "alabaster"
html_static_path = ["_static"]
html_css_files = ["pfik.css"]
html_theme_options = {"description": "Particle-filter IK and free-space paths for planar arms"}
suppress_warnings = ["mystnb.unknown_mime_type"]
