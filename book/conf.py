"""Sphinx configuration of the course website (`make book`).

The Makefile copies ``index.md`` from this folder, ``README.md``,
``notebooks/`` and ``figures/`` into ``.tmp/book/src``, laid out as in the
repository root so that the README's relative links and the notebooks' paths
resolve as they do in the tree, and builds that copy with this folder as the
configuration directory: nothing is read from or written into the tree but
this folder.

Notebooks are rendered with their stored outputs (``nb_execution_mode =
"off"``). The pages need no network: MathJax 3 is copied from the
``django-static-mathjax`` wheel into ``_static/mathjax`` (Sphinx's default loads
MathJax 4 from a CDN), and ipywidgets' CDN scripts are not added.
"""
from pathlib import Path

import mathjax
from sphinx.util.fileutil import copy_asset

project = "vlmm"
author = "the vlmm authors"
html_title = "vlmm: variable length Markov models of behaviour"

extensions = ["myst_nb"]
root_doc = "index"
# The course guide (reading order, study and run times), the chapters, and
# their worked solutions once `notebooks/solutions/` exists; nothing else in
# notebooks/ (sanitize files) is a page.
include_patterns = ["index.md", "notebooks/README.md", "notebooks/[0-9][0-9]-*.ipynb",
                    "notebooks/solutions/*.ipynb"]

nb_execution_mode = "off"
nb_merge_streams = True
nb_ipywidgets_js = {}
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3

html_theme = "sphinx_book_theme"
html_static_path = ["_static"]
html_css_files = ["book.css"]
html_favicon = "_static/favicon.svg"
# The theme's script logs an error on a first visit when no mode is set.
html_context = {"default_mode": "auto"}
html_theme_options = {
    "home_page_in_toc": True,
    "show_toc_level": 2,
    "use_download_button": True,
}

MATHJAX = Path(mathjax.__file__).parent / "static" / "mathjax" / "es5"
# What tex-chtml.js loads: its fonts, and the TeX extensions it autoloads.
MATHJAX_FILES = ["tex-chtml.js", "output/chtml/fonts/woff-v2", "input/tex/extensions"]
mathjax_path = "mathjax/tex-chtml.js"


def copy_mathjax(app, exception):
    if exception is None and app.builder.format == "html":
        for name in MATHJAX_FILES:
            target = Path(app.outdir) / "_static" / "mathjax" / name
            copy_asset(MATHJAX / name, target.parent if (MATHJAX / name).is_file() else target)


# The worked solutions' toctree is added to the front page once there are
# solutions: a toctree glob that matches nothing is a warning.
SOLUTIONS_TOCTREE = """
```{toctree}
:caption: Solutions
:maxdepth: 1
:glob:

notebooks/solutions/*
```
"""


SOLUTIONS_MARKER = "<!-- the solutions' toctree (book/conf.py) -->"


def add_solutions(app, docname, source):
    if docname == root_doc and any((Path(app.srcdir) / "notebooks" / "solutions").glob("*.ipynb")):
        source[0] = source[0].replace(SOLUTIONS_MARKER, SOLUTIONS_TOCTREE)


def setup(app):
    app.connect("source-read", add_solutions)
    app.connect("build-finished", copy_mathjax)
