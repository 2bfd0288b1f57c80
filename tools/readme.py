"""Keep the README's generated blocks equal to the files that generate them.

``python tools/readme.py`` (``make readme``) replaces the text between
``<!-- name:start -->`` and ``<!-- name:end -->`` in README.md and
notebooks/README.md: the gallery (figures, the paper's captions, and the
verdicts and numbers read from ``figures/table_paper_vs_replication.csv``),
the paper-versus-replication table, and the benchmark and timing tables
(:data:`FILES`). A missing source is an error naming the file and the command
that writes it, never an empty block. :func:`blocks_in_sync` is what the tests
check, so no result in either document is typed by hand.
"""
import re

import pandas as pd

from vlmm import _io
from vlmm.paths import COMMITTED_FIGURES, ROOT

README = ROOT / "README.md"
# The documents with generated blocks: the README, and the notebooks' guide (its timings).
DOCUMENTS = (README, ROOT / "notebooks" / "README.md")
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
MADE_BY = {"table": "make figures", "gallery": "make figures", "portability": "make portability-report",
           "arm64": "tools/emulated_arm64.sh"}  # the rest: make bench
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
     "templates differ most.", "key prototypes", ["04"]),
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
     "the Fig. 4 / Fig. 10 comparison and predicting the next foot strike.", "real motion", ["09"]),
    ("fig12_recognition.png", "(beyond the paper)", "Recognition, which the paper claims: offline "
     "classification of movement blocks and online recognition frame by frame.", "recognition", ["10"]),
    ("fig13_occlusion.png", "(beyond the paper)", "Help for tracking, which the paper claims: filling "
     "occlusion gaps with the behaviour model against cubic splines.", "tracking help", ["11"]),
    ("fig00_pfsa.png", "(primer)", "A VLMM as an automaton, on a toy routine.", None, ["00"]),
]
NOTEBOOKS = {p.name[:2]: p.name for p in (ROOT / "notebooks").glob("[0-9][0-9]-*.ipynb")}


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


def gallery():
    source = COMMITTED_FIGURES / "table_paper_vs_replication.csv"
    if not source.exists():
        raise _missing("gallery", source)
    table = pd.read_csv(source, dtype=str)
    lines = ["| | Paper's caption | What it shows; the claim on our data | Notebook |",
             "|---|---|---|---|"]
    for fig, caption, shows, prefix, notebooks in GALLERY:
        if not (COMMITTED_FIGURES / fig).exists():
            raise _missing("gallery", COMMITTED_FIGURES / fig)
        claim = _summary(table, prefix) if prefix else ""
        links = ", ".join(f"[{n}](notebooks/{NOTEBOOKS[n]})" for n in notebooks if n in NOTEBOOKS)
        lines.append(f"| ![](figures/{fig}) | {caption} | {shows}{claim} | {links} |")
    return "\n".join(lines) + "\n"


def block(name):
    """The generated text of one block, from its source (a missing source is an error, never an empty block)."""
    if name == "gallery":
        return gallery()
    path = FILES[name]
    if not path.exists():
        raise _missing(name, path)
    text = path.read_text()
    if name == "bench":
        if "## Fit time" in text:  # the results file's own title and intro stay there
            text = text[text.index("## Fit time"):]
        text = text.replace("## ", "#### ")
    return text


def _pattern(name):
    return re.compile(rf"(<!-- {name}:start -->\n)(.*?)(<!-- {name}:end -->)", re.S)


def render(text):
    """Document text with every generated block it holds replaced by its source."""
    unknown = set(re.findall(r"<!-- (\S+):start -->", text)) - {"gallery", *FILES}
    if unknown:
        raise ValueError(f"unknown generated blocks {sorted(unknown)}: the blocks are gallery, {', '.join(FILES)}")
    for name in ["gallery", *FILES]:
        pattern = _pattern(name)
        if pattern.search(text):
            content = block(name)
            text = pattern.sub(lambda m: m.group(1) + content + m.group(3), text)
    return text


def blocks_in_sync():
    return all(render(doc.read_text()) == doc.read_text() for doc in DOCUMENTS if doc.exists())


if __name__ == "__main__":
    for doc in DOCUMENTS:
        if doc.exists():
            _io.write_text(doc, render(doc.read_text()))
