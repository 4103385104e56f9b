"""Sphinx configuration of the toolkit's documentation (built by ``make docs``, warnings as errors)."""

from __future__ import annotations

import sys
from datetime import date
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))
sys.path.insert(0, str(DOCS.parent))

project = "toolkit"
author = "the toolkit developers"
copyright = f"{date.today().year}, {author}"
release = "0.1.0"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.doctest",
    "sphinx.ext.mathjax",
    "sphinxarg.ext",
    "toolkit_docs",  # docs/_ext: the file-format tables, JSON Schemas, problem kinds and figures
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "_generated"]  # _generated: included by the pages, not pages
myst_enable_extensions = ["colon_fence", "deflist", "dollarmath", "attrs_inline"]
myst_heading_anchors = 3

html_theme = "furo"
html_title = "toolkit"
html_static_path = ["_generated/static"]  # the JSON Schemas, as _static/schemas/

autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_format = "short"
autodoc_preserve_defaults = True
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
# Attributes as fields: dataclass fields with docstrings of their own are not described twice
napoleon_use_ivar = True

# every cross-reference must resolve (-W makes a broken one fail the build); one that names a
# real object left out of the reference (a private helper, another project's type) is shown
# unlinked by docs/_ext/toolkit_docs.py, one that names nothing fails
nitpicky = True
nitpick_ignore = [
    ("py:class", "Vector"),  # toolkit.haptics.proxy's alias of tuple[float, float, float], in signatures
]

doctest_global_setup = "import numpy as np\nimport toolkit\n"
