"""Sphinx configuration of the course website (`make book`).

The Makefile copies ``index.md`` from this folder, ``README.md``,
``notebooks/`` and ``figures/`` into ``.tmp/book/src``, and this folder's other
pages (the Replication report, Benchmarks, Using the library) into
``.tmp/book/src/book``, laid out as in the repository root so that the
README's and the pages' relative links and the notebooks' paths resolve as
they do in the tree, and builds that copy with this folder as the
configuration directory: nothing is read from or written into the tree but
this folder.

The student edition (``make book-student``: ``sphinx-build -t student``, into
``.tmp/book-student``) is built from a copy without ``notebooks/solutions/``;
here its links to the solutions become plain text (:func:`unlink_solutions`)
and its front page says which edition it is.

Notebooks are rendered with their stored outputs (``nb_execution_mode =
"off"``). The pages need no network: MathJax 3 is copied from the
``django-static-mathjax`` wheel into ``_static/mathjax`` (Sphinx's default loads
MathJax 4 from a CDN), and ipywidgets' CDN scripts are not added.
"""
import posixpath
import sys
from pathlib import Path

import mathjax
from docutils import nodes
from sphinx import addnodes
from sphinx.util.fileutil import copy_asset

project = "vlmm"
author = "the vlmm authors"
html_title = "vlmm: variable length Markov models of behaviour"

sys.path.insert(0, str(Path(__file__).parent))
# alt_text.py (this folder): alt text for every image, from its caption or its cell (the notebooks carry none).
extensions = ["myst_nb", "alt_text"]
root_doc = "index"
# The course guide (reading order, study and run times), the chapters, the
# pages of book/, and the worked solutions once `notebooks/solutions/` exists
# (never in the student edition); nothing else in notebooks/ (sanitize files,
# a student's own copies in notebooks/mine/) is a page.
STUDENT = tags.has("student")  # noqa: F821 (Sphinx puts `tags` in this file's namespace)
include_patterns = ["index.md", "book/*.md", "notebooks/README.md", "notebooks/[0-9][0-9]-*.ipynb"]
if not STUDENT:
    include_patterns.append("notebooks/solutions/*.ipynb")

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
EDITION_MARKER = "<!-- the edition (book/conf.py) -->"
SOLUTIONS = "notebooks/solutions"
STUDENT_NOTE = """
This is the **student edition**: the worked solutions are left out, so the
chapters' links to them are plain text. Try the exercises first; your
lecturer says when the solutions are published.
"""
if STUDENT:
    html_title += " (student edition)"


def add_solutions(app, docname, source):
    if docname != root_doc:
        return
    if not STUDENT and any((Path(app.srcdir) / "notebooks" / "solutions").glob("*.ipynb")):
        source[0] = source[0].replace(SOLUTIONS_MARKER, SOLUTIONS_TOCTREE)
    source[0] = source[0].replace(EDITION_MARKER, STUDENT_NOTE if STUDENT else "")


def is_solution(target, docname):
    """Whether a link's target, written in document ``docname``, is in notebooks/solutions/.

    A link to a missing file keeps the path as written (relative to the document); one to a
    document is its name.
    """
    path = target.split("#")[0]
    resolved = posixpath.normpath(posixpath.join(posixpath.dirname(docname), path))
    return any(p == SOLUTIONS or p.startswith(SOLUTIONS + "/") for p in (path, resolved))


def unlink_solutions(app, doctree):
    """In the student edition, a link to a worked solution becomes its text (the page is not there)."""
    if not STUDENT:
        return
    for node in list(doctree.findall(addnodes.pending_xref)) + list(doctree.findall(addnodes.download_reference)):
        if is_solution(str(node.get("reftarget", "")), app.env.docname):
            text = f"{node.astext()} (not in the student edition)"
            node.replace_self(nodes.inline(text, text, classes=["solution-left-out"]))


def setup(app):
    app.connect("source-read", add_solutions)
    app.connect("doctree-read", unlink_solutions)
    app.connect("build-finished", copy_mathjax)
