"""Keep the generated blocks of the README and the site's pages equal to the files that generate them.

``python tools/readme.py`` (``make readme``; ``make figures`` runs it last)
replaces the text between ``<!-- name:start -->`` and ``<!-- name:end -->`` in
each of :data:`DOCUMENTS`: README.md (the gallery's linked thumbnails and the
verdict summary, read from ``figures/table_paper_vs_replication.csv``), the
course guide ``notebooks/README.md`` (its timings), and the course website's
pages ``book/report.md`` (the gallery with every claim's numbers, the
paper-versus-replication table, portability) and ``book/benchmarks.md`` (the
benchmark and timing tables, :data:`FILES`). A missing source is an error
naming the file and the command that writes it, never an empty block.
:func:`blocks_in_sync` is what the tests check, so no result in any of them is
typed by hand. Links in a block are written relative to the document that
holds it, so they work on GitHub and in the site (``make book`` copies the
pages into the same layout).
"""
import os
import re
from pathlib import Path

import pandas as pd

from vlmm import _io
from vlmm.study.paths import COMMITTED_FIGURES, ROOT

README = ROOT / "README.md"
GUIDE = ROOT / "notebooks" / "README.md"
# The course website's pages with generated blocks (book/index.md includes the README's).
REPORT = ROOT / "book" / "report.md"
BENCHMARKS = ROOT / "book" / "benchmarks.md"
LIBRARY = ROOT / "book" / "library.md"
DOCUMENTS = (README, GUIDE, REPORT, BENCHMARKS, LIBRARY)
# Each block's source, and the command that writes it.
FILES = {
    "table": COMMITTED_FIGURES / "table_paper_vs_replication.md",
    "behaviour": ROOT / "bench" / "results_behaviour.md",
    "timings": ROOT / "bench" / "timings.md",
    "notebook_timings": ROOT / "bench" / "notebook_timings.md",
    "teaching": ROOT / "bench" / "teaching.md",
    "bench": ROOT / "bench" / "results.md",
    "portability": ROOT / "bench" / "portability.md",
    "arm64": ROOT / "bench" / "arm64.md",
}
# The blocks made from the table (figures/table_paper_vs_replication.csv) rather than copied from a file,
# and the library page's import layers (tools/imports.py, from the source itself).
FROM_TABLE = ("gallery", "thumbnails", "verdicts", "imports")
MADE_BY = {"table": "make figures", **{name: "make figures" for name in FROM_TABLE},
           "portability": "make portability-report", "arm64": "tools/emulated_arm64.sh"}  # the rest: make bench
# (figure, the paper's caption, what it shows, table rows to summarise (quantity prefix), notebooks)
GALLERY = [
    ("fig01a_shape_representation.png", "Fig. 1(a) Spline-based shape representation",
     "A rendered frame and the shape the tracker recovers from its pixels: boundary, 32 B-spline "
     "control points, the reference point at the top of the head.", None, ["01"]),
    ("fig01b_routine_2d.png", "Fig. 1(b) Structure of exercise routine for the contour tracking example",
     "A×4, S×4, B×4, S×4 in 40 s at 25 fps, with key poses.", None, ["01"]),
    ("fig02_routine_3d.png", "Fig. 2 Structure of the exercise routine for the 3-D motion capture example",
     "E1×2, E2 with S×2 inside, E3 with S×2 inside; key poses rendered with pyvista.", None, ["01"]),
    ("fig03_memory_histograms.png", "Fig. 3 Frequency histograms of state memory lengths within learnt VLMMs",
     "VLMMs over prototypes, N = 5 and 20; counts as automaton states / tree nodes / leaves.",
     "prototype VLMM states", ["02"]),
    ("fig04_prediction_error.png", "Fig. 4 Comparing variable length Markov models over prototypes ... "
     "mean error ± mean absolute deviation", "First-order Markov model against VLMMs with N = 5 and 20; "
     "the verdict over the replicates: geometric mean [95% CI]; replicates holding.", "fig4 ", ["03", "07"]),
    ("fig05_hierarchical_model.png", "Fig. 5 Illustrating a hierarchical behaviour model ... three "
     "alternative templates for a single embedded atomic movement",
     "The whole M_k (N = 1) with keys as poses, and the templates of the atomic behaviour whose "
     "templates differ most (with a single template each, the one with the most instances).", "key prototypes", ["04"]),
    ("fig06_synthesized_humanoid.png", "Fig. 6 Animation of synthesized behaviour",
     "An entirely synthetic marker routine from the structured model (N = 4) driving a humanoid "
     "([animation](figures/fig06_synthesized_humanoid.gif)).", None, ["05"]),
    ("fig07_extrapolation.png", "Fig. 7 Behaviour extrapolation results",
     "Maximum-likelihood extrapolation, 12 frames, prototype VLMM "
     "([the structured model's](figures/fig07b_extrapolation_structured.png)).", None, ["03", "06"]),
    ("fig08_memory_histograms_structured.png", "Fig. 8 Frequency histograms of state memory lengths "
     "within learnt VLMMs", "M_k for N = 4, 6, 8 (silhouettes) and N = 2, 4 (markers).",
     "structured M_k states", ["04"]),
    ("fig09_synthesis_strips.png", "Fig. 9 Sample exercise routine sequences, (a) N = 1, (b) N = 4, "
     "(c) N = 8", "Entirely synthetic routines from structured models; the order of movements measured "
     "over many samples and the replicates: the share of replicates holding [95% CI].", "fig9 ", ["05", "07"]),
    ("fig10_prediction_error_structured.png", "Fig. 10 Mean predictor performance in the augmented "
     "configuration space", "Structured models (the paper's, and an improved variant) against the "
     "prototype VLMM, with a measured diagnosis.", "fig10 ", ["06", "07"]),
    ("calibration.png", "(beyond the paper)", "The calibration: our prototype VLMMs' state counts (|Q| and "
     "tree nodes) against how variable the synthetic performer is, beside the paper's; the calibrated level "
     "with its bootstrap interval.", None, ["07"]),
    ("fig11_selection_epsilon.png", "(beyond the paper)", "Held-out log-loss and model size against ε "
     "and N, with n-gram and HMM baselines; ε and N chosen by cross-validation on training data.",
     None, ["08"]),
    ("fig14_real_motion.png", "(beyond the paper)", "Real motion capture (treadmill gait, acting): "
     "the Fig. 4 / Fig. 10 comparison and predicting the next foot strike.", "real motion", ["10"]),
    ("fig12_recognition.png", "(beyond the paper)", "Recognition, which the paper claims: offline "
     "classification of held-out segments and of fresh performers' first 0.3 s, against the first-order model, "
     "the bag of prototypes (N = 0), an HMM and the majority class, and online recognition frame by frame.",
     "recognition", ["12", "13"]),
    ("fig13_occlusion.png", "(beyond the paper)", "Help for tracking, which the paper claims: filling "
     "occlusion gaps with the behaviour model against interpolations and against fills with the same "
     "information (a training-data lookup, Hermite, ridge regression; causally, the first-order model).",
     "tracking help", ["14"]),
    ("fig00_pfsa.png", "(primer)", "A VLMM as an automaton, on a toy routine.", None, ["00"]),
]
NOTEBOOKS = {p.name[:2]: p.name for p in (ROOT / "notebooks").glob("[0-9][0-9]-*.ipynb")}
# The README's thumbnails: a short caption for each figure of GALLERY, three to a row.
SHORT = {
    "fig01a_shape_representation.png": "**Fig. 1(a)** the tracked shape",
    "fig01b_routine_2d.png": "**Fig. 1(b)** the 2-D routine",
    "fig02_routine_3d.png": "**Fig. 2** the 3-D routine",
    "fig03_memory_histograms.png": "**Fig. 3** memory lengths, prototype VLMM",
    "fig04_prediction_error.png": "**Fig. 4** prediction error, prototype VLMM",
    "fig05_hierarchical_model.png": "**Fig. 5** a hierarchical model",
    "fig06_synthesized_humanoid.png": "**Fig. 6** a synthetic humanoid",
    "fig07_extrapolation.png": "**Fig. 7** extrapolation",
    "fig08_memory_histograms_structured.png": "**Fig. 8** memory lengths, structured model",
    "fig09_synthesis_strips.png": "**Fig. 9** synthetic routines",
    "fig10_prediction_error_structured.png": "**Fig. 10** prediction error, structured model",
    "calibration.png": "the calibration of the performer (beyond the paper)",
    "fig11_selection_epsilon.png": "choosing ε and N (beyond the paper)",
    "fig14_real_motion.png": "real motion capture (beyond the paper)",
    "fig12_recognition.png": "recognition (beyond the paper)",
    "fig13_occlusion.png": "filling occlusions (beyond the paper)",
    "fig00_pfsa.png": "the primer's automaton",
}
COLUMNS = 3
# The verdict summary: the table's rows for each claim (quantity prefix), and its title.
CLAIMS = [
    ("fig4 ", "Fig. 4, the VLMM against a first-order model"),
    ("fig9 ", "Fig. 9, the movements in the right order"),
    ("fig10 ", "Fig. 10, the structured model against the prototype VLMM"),
    ("real motion: ", "Real motion capture (beyond the paper)"),
    ("recognition: ", "Recognition (beyond the paper)"),
    ("tracking help: ", "Help for tracking (beyond the paper)"),
]


def _table():
    source = COMMITTED_FIGURES / "table_paper_vs_replication.csv"
    if not source.exists():
        raise _missing("gallery", source)
    return pd.read_csv(source, dtype=str)


def _summary(table, prefix):
    rows = table[table["quantity"].str.startswith(prefix)]
    if rows.empty:
        return ""
    # Each verdict with the data set and variant it belongs to, then our numbers and what the paper says.
    items = "; ".join(f"{r.dataset} {r.quantity.removeprefix(prefix).strip(' :,')}: **{r.verdict}** — {r.ours} "
                      f"(paper {r.paper})" for r in rows.itertuples())
    return f" {items}"


def _missing(name, path):
    command = MADE_BY.get(name, "make bench")
    return FileNotFoundError(f"{path.relative_to(ROOT)} is missing: the generated block '{name}' is made from it; "
                             f"`{command}` writes it")


def _figure(fig, name):
    if not (COMMITTED_FIGURES / fig).exists():
        raise _missing(name, COMMITTED_FIGURES / fig)
    return fig


def _links(notebooks, base):
    return ", ".join(f"[{n}]({base}notebooks/{NOTEBOOKS[n]})" for n in notebooks if n in NOTEBOOKS)


def _plain(text):
    """Markdown to text for an image's alt text: links become their text, and nothing closes the brackets."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)
    return text.replace("[", "(").replace("]", ")").replace("|", "/").replace("*", "")


def alt_text(caption, shows):
    """An image's alt text: the paper's caption, or what the figure shows for a figure beyond the paper."""
    return _plain(caption if not caption.startswith("(") else shows)


def gallery(base=""):
    """Every figure (a thumbnail linking to it) beside the paper's caption, what it shows and each claim's verdict."""
    table = _table()
    lines = ["| | Paper's caption | What it shows; the claim on our data | Notebook |",
             "|---|---|---|---|"]
    for fig, caption, shows, prefix, notebooks in GALLERY:
        path = f"{base}figures/{_figure(fig, 'gallery')}"
        claim = _summary(table, prefix) if prefix else ""
        text = re.sub(r"\]\((figures/)", rf"]({base}\1", shows)
        lines.append(f"| [![{alt_text(caption, shows)}]({path})]({path}) | {caption} | {text}{claim} | "
                     f"{_links(notebooks, base)} |")
    return "\n".join(lines) + "\n"


def thumbnails(base=""):
    """The gallery as thumbnails, each a link to its full-size figure, with a short caption and its notebooks."""
    cells = []
    for fig, caption, shows, _, notebooks in GALLERY:
        path = f"{base}figures/{_figure(fig, 'thumbnails')}"
        cells.append(f"[![{alt_text(caption, shows)}]({path})]({path})<br>{SHORT[fig]} · {_links(notebooks, base)}")
    cells += [""] * (-len(cells) % COLUMNS)
    rows = [cells[i:i + COLUMNS] for i in range(0, len(cells), COLUMNS)]
    lines = ["|" + " |" * COLUMNS, "|" + "---|" * COLUMNS]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def verdicts(base=""):
    """A few lines: each claim's verdicts by data set, and how many of the other rows match the paper."""
    table = _table()
    lines, claimed = [], pd.Series(False, index=table.index)
    for prefix, title in CLAIMS:
        rows = table["quantity"].str.startswith(prefix)
        claimed |= rows
        parts = []
        for dataset, group in table[rows].groupby("dataset", sort=False):
            items = ", ".join(f"{r.quantity.removeprefix(prefix).strip(' :,')} **{r.verdict}**"
                              for r in group.itertuples())
            parts.append(f"{dataset}: {items}")
        if parts:
            lines.append(f"- **{title}:** " + "; ".join(parts) + ".")
    rest = table.loc[~claimed, "verdict"].value_counts(sort=False)
    counts = ", ".join(f"{n} **{verdict}**" for verdict, n in rest.items())
    lines.append(f"- **The settings and the models' sizes** (the other {int(rest.sum())} rows): {counts}.")
    return "\n".join(lines) + "\n"


def import_layers(base=""):
    """The import graph's layers (tools/imports.py), one line each, in a code block."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("imports", Path(__file__).with_name("imports.py"))
    imports = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(imports)
    edges = imports.graph()
    lines = [f"layer {k}: " + ", ".join(imports.short_name(n) for n in names) for k, names in imports.layers(edges).items()]
    return "```\n" + "\n".join(lines) + "\n```\n"


def block(name, base=""):
    """The generated text of one block, from its source (a missing source is an error, never an empty block).

    ``base`` is the path from the document holding the block to the repository's root ("" or "../").
    """
    if name in FROM_TABLE:
        return {"gallery": gallery, "thumbnails": thumbnails, "verdicts": verdicts, "imports": import_layers}[name](base)
    path = FILES[name]
    if not path.exists():
        raise _missing(name, path)
    text = path.read_text()
    if name == "bench":
        if "## Fit time" in text:  # the results file's own title and intro stay there
            text = text[text.index("## Fit time"):]
        text = text.replace("## ", "### ")  # under the Benchmarks page's section
    return text


def _pattern(name):
    return re.compile(rf"(<!-- {name}:start -->\n)(.*?)(<!-- {name}:end -->)", re.S)


def render(text, doc=None):
    """Document text with every generated block it holds replaced by its source.

    ``doc`` is the document's path: the blocks' links are written relative to its folder (the root by default).
    """
    unknown = set(re.findall(r"<!-- (\S+):start -->", text)) - {*FROM_TABLE, *FILES}
    if unknown:
        raise ValueError(f"unknown generated blocks {sorted(unknown)}: the blocks are "
                         f"{', '.join([*FROM_TABLE, *FILES])}")
    base = "" if doc is None else Path(os.path.relpath(ROOT, Path(doc).parent)).as_posix() + "/"
    base = "" if base == "./" else base
    for name in [*FROM_TABLE, *FILES]:
        pattern = _pattern(name)
        if pattern.search(text):
            content = block(name, base)
            text = pattern.sub(lambda m: m.group(1) + content + m.group(3), text)
    return text


def blocks_in_sync():
    return all(render(doc.read_text(), doc) == doc.read_text() for doc in DOCUMENTS if doc.exists())


if __name__ == "__main__":
    for doc in DOCUMENTS:
        if doc.exists():
            _io.write_text(doc, render(doc.read_text(), doc))
