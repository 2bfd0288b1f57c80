"""A Sphinx extension: every image of the site gets alt text, at build time.

The notebooks' figures are cell outputs, which carry no alt text (docutils
would then write the image's file name). When the doctree of a page is
resolved, every image with no alt text, or with its own file name as alt
text, gets the first of:

1. the caption of the figure that holds it;
2. the paper's caption and what the figure shows, from the gallery of
   ``tools/readme.py`` (:data:`GALLERY`), for a cell that saves one of the
   gallery's figures (``plotting.save(fig, "fig04_prediction_error.png")``);
3. the title the cell gives its figure (the first ``suptitle``, else the
   first ``set_title``, written as a string in the cell), placeholders of an
   f-string shown as "…";
4. failing all of those, "Figure in <page>, section <section>".

Notebooks are not changed: the text comes from what each cell already says.
"""
import functools
import importlib.util
import re
from pathlib import Path

from docutils import nodes

ROOT = Path(__file__).resolve().parents[1]
SAVED = re.compile(r"""\bsave\(\s*\w+\s*,\s*["']([^"']+\.(?:png|jpg|gif|svg))["']""")
TITLE = r"""\b{}\(\s*f?(["'])((?:(?!\1).)+)\1"""


@functools.cache
def _gallery():
    """{figure file name: "caption: what it shows"} from tools/readme.py's gallery."""
    spec = importlib.util.spec_from_file_location("vlmm_readme", ROOT / "tools" / "readme.py")
    readme = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(readme)
    out = {}
    for fig, caption, shows, *_ in readme.GALLERY:
        text = readme._plain(shows if caption.startswith("(") else f"{caption}: {shows}")
        out[fig] = text.strip()
    return out


def _plain_title(text):
    return re.sub(r"\{[^{}]*\}", "…", text).replace("$", "").strip()


def _cell_source(node):
    """The source of the notebook cell whose output holds ``node`` ('' outside a cell)."""
    while node is not None and "cell" not in node.get("classes", []):
        node = node.parent
    if node is None:
        return ""
    block = next(iter(node.findall(nodes.literal_block)), None)
    return block.astext() if block is not None else ""


def _section(node):
    while node is not None and not isinstance(node, nodes.section):
        node = node.parent
    title = next(iter(node.findall(nodes.title)), None) if node is not None else None
    return title.astext() if title is not None else ""


def _has_alt(image):
    alt = str(image.get("alt", "")).strip()
    return bool(alt) and alt != image["uri"] and alt != Path(image["uri"]).name


def alt_for(image, gallery, page):
    """The alt text for an image that has none (see the module's docstring)."""
    figure = image.parent if isinstance(image.parent, nodes.figure) else None
    caption = next(iter(figure.findall(nodes.caption)), None) if figure is not None else None
    if caption is not None and caption.astext().strip():
        return caption.astext().strip()
    source = _cell_source(image)
    for name in SAVED.findall(source):
        if Path(name).name in gallery:
            return gallery[Path(name).name]
    for function in ("suptitle", "set_title"):
        match = re.search(TITLE.format(function), source)
        if match:
            return _plain_title(match.group(2))
    section = _section(image)
    return f"Figure in “{page}”" + (f", section “{section}”" if section and section != page else "")


def add_alt_text(app, doctree, docname):
    gallery = _gallery()
    page = app.env.titles[docname].astext() if docname in app.env.titles else docname
    for image in doctree.findall(nodes.image):
        if not _has_alt(image):
            image["alt"] = alt_for(image, gallery, page)


def setup(app):
    app.connect("doctree-resolved", add_alt_text)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
