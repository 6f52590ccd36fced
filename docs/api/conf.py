"""Sphinx configuration of pinadapt's API reference (``make docs``)."""

import pinadapt

project = "pinadapt"
author = "the pinadapt developers"
release = pinadapt.__version__
extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon"]
napoleon_google_docstring = True
napoleon_numpy_docstring = False
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "show-inheritance": True}
nitpicky = False
html_theme = "alabaster"
exclude_patterns = ["_build"]
suppress_warnings = ["ref.python"]  # one short name (nv) on several classes is not an error
