"""Sphinx configuration of pinadapt's user guide and API reference (``make docs``)."""

import pinadapt

project = "pinadapt"
author = "the pinadapt developers"
release = pinadapt.__version__
extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_heading_anchors = 3
napoleon_google_docstring = True
napoleon_numpy_docstring = False
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "show-inheritance": True}
nitpicky = False
html_theme = "alabaster"
html_theme_options = {"description": "adaptive control of robot arms on Pinocchio"}
# tables/ holds the measured tables the pages include; _generated/ the figures that
# docs/figures.py draws for the guide at each build.
exclude_patterns = ["_build", "tables", "_generated/**/*.md", "README.md"]
suppress_warnings = ["ref.python"]  # one short name (nv) on several classes is not an error
