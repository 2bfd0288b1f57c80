"""Keep the README's generated blocks equal to the files that generate them.

``python tools/readme.py`` (``make readme``) replaces the text between
``<!-- name:start -->`` and ``<!-- name:end -->`` in README.md: the gallery
(figures, the paper's captions, and the verdicts and numbers read from
``figures/table_paper_vs_replication.csv``), the paper-versus-replication
table, and the benchmark and timing tables. :func:`blocks_in_sync` is what the
tests check, so no result in the README is typed by hand.
"""
import re

import pandas as pd

from vlmm import _io
from vlmm.paths import COMMITTED_FIGURES, ROOT

README = ROOT / "README.md"
FILES = {
    "table": COMMITTED_FIGURES / "table_paper_vs_replication.md",
    "behaviour": ROOT / "bench" / "results_behaviour.md",
    "timings": ROOT / "bench" / "timings.md",
}
# (figure, the paper's caption, what it shows, table rows to summarise, notebooks)
GALLERY = [
    ("fig01a_shape_representation.png", "Fig. 1(a) Spline-based shape representation",
     "A rendered frame and the shape the tracker recovers from its pixels: boundary, 32 B-spline "
     "control points, the reference point at the top of the head.", None, ["01"]),
    ("fig01b_routine_2d.png", "Fig. 1(b) Structure of exercise routine for the contour tracking example",
     "A×4, S×4, B×4, S×4 in 40 s at 25 fps, with key poses.", None, ["01"]),
    ("fig02_routine_3d.png", "Fig. 2 Structure of the exercise routine for the 3-D motion capture example",
     "E1×2, E2 with S×2 inside, E3 with S×2 inside; key poses rendered with pyvista.", None, ["01"]),
    ("fig03_memory_histograms.png", "Fig. 3 Frequency histograms of state memory lengths within learnt VLMMs",
     "VLMMs over prototypes, N = 5 and 20.", "prototype VLMM states", ["02"]),
    ("fig04_prediction_error.png", "Fig. 4 Comparing variable length Markov models over prototypes ... "
     "mean error ± mean absolute deviation", "First-order Markov model against VLMMs with N = 5 and 20.",
     "Fig. 4", ["03"]),
    ("fig05_hierarchical_model.png", "Fig. 5 Illustrating a hierarchical behaviour model ... three "
     "alternative templates for a single embedded atomic movement",
     "M_k over keys, and the alternative templates of one atomic behaviour.", "key prototypes", ["04"]),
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
     "(c) N = 8", "Entirely synthetic routines from structured models, with the order of movements "
     "measured over 100 samples.", "Fig. 9", ["05"]),
    ("fig10_prediction_error_structured.png", "Fig. 10 Mean predictor performance in the augmented "
     "configuration space", "Structured models against the prototype VLMM, with the paper's "
     "likelihood and with ours.", "Fig. 10", ["06"]),
    ("fig11_selection_epsilon.png", "(beyond the paper)", "Held-out log-loss and model size against ε "
     "and N, with n-gram and HMM baselines, for choosing the settings on your own data.", None, ["08"]),
    ("fig00_pfsa.png", "(primer)", "A VLMM as an automaton, on a toy routine.", None, ["00"]),
]
NOTEBOOKS = {p.name[:2]: p.name for p in (ROOT / "notebooks").glob("[0-9][0-9]-*.ipynb")}


def _summary(table, prefix):
    rows = table[table["quantity"].str.startswith(prefix)]
    verdicts = sorted(set(rows["verdict"]))
    items = "; ".join(f"{r.dataset} {r.quantity.removeprefix(prefix).strip(' :,')}: {r.ours} "
                      f"(paper {r.paper}, {r.verdict})" for r in rows.itertuples())
    return f"**{', '.join(verdicts)}** — {items}"


def gallery():
    table = pd.read_csv(COMMITTED_FIGURES / "table_paper_vs_replication.csv", dtype=str)
    lines = ["| | Paper's caption | What it shows; the claim on our data | Notebook |",
             "|---|---|---|---|"]
    for fig, caption, shows, prefix, notebooks in GALLERY:
        claim = f" {_summary(table, prefix)}" if prefix else ""
        links = ", ".join(f"[{n}](notebooks/{NOTEBOOKS[n]})" for n in notebooks)
        lines.append(f"| ![](figures/{fig}) | {caption} | {shows}{claim} | {links} |")
    return "\n".join(lines) + "\n"


def _pattern(name):
    return re.compile(rf"(<!-- {name}:start -->\n)(.*?)(<!-- {name}:end -->)", re.S)


def render(text):
    """README text with every generated block replaced by its source."""
    blocks = {name: path.read_text() if path.exists() else "" for name, path in FILES.items()}
    bench = (ROOT / "bench" / "results.md")
    bench_text = bench.read_text() if bench.exists() else ""
    if "## Fit time" in bench_text:  # the results file's own title and intro stay there
        bench_text = bench_text[bench_text.index("## Fit time"):]
    blocks["bench"] = bench_text.replace("## ", "#### ")
    blocks["gallery"] = gallery()
    for name, content in blocks.items():
        text = _pattern(name).sub(lambda m: m.group(1) + content + m.group(3), text)
    return text


def blocks_in_sync():
    text = README.read_text()
    return render(text) == text


if __name__ == "__main__":
    _io.write_text(README, render(README.read_text()))
