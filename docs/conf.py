"""Sphinx configuration: the user guide (Markdown, MyST) and the API reference from
the numpydoc docstrings (napoleon). Built with warnings as errors by
tests/test_docs.py: ``sphinx-build -W -b html docs docs/_build/html``."""

project = "fem-hopper"
author = "the fem-hopper developers"
extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon",
              "sphinx.ext.mathjax"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build"]
master_doc = "index"
napoleon_google_docstring = False
napoleon_numpy_docstring = True
autodoc_member_order = "bysource"
autodoc_typehints = "none"
myst_heading_anchors = 3
# the theory manual's equations: $...$ and $$...$$, rendered by MathJax
myst_enable_extensions = ["dollarmath", "amsmath"]
html_theme = "alabaster"
# the guide links to files of the repository (CSV, scripts) that are not pages
suppress_warnings = ["myst.xref_missing"]


def _escape_bars(app, what, name, obj, options, lines):
    """Docstrings write absolute values as |x|; reST would read a substitution.
    Escape the bars outside ``literals`` (the docstrings hold no reST tables)."""
    for i, line in enumerate(lines):
        parts = line.split("``")
        parts[::2] = [p.replace("|", "\\|") for p in parts[::2]]
        lines[i] = "``".join(parts)


def setup(app):
    app.connect("autodoc-process-docstring", _escape_bars)
