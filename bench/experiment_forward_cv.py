"""Experiment, not adopted: would forward-chaining cross-validation fix Witten-Bell's ε on the text?

``epsilon="auto"`` scores each contiguous block of one sequence (or group of
sequences) with a model trained on all the others (K-fold). For a sequence
whose later parts repeat earlier ones, a standard alternative is
forward-chaining ("rolling origin") validation: each block is predicted only
from the blocks before it (Tashman 2000; Bergmeir and Benítez 2012). A review
of the Witten-Bell miss on the bench's text suggested it; this script measures
it on the same two judgements as ``bench_vlmm.py``: the bench's split (first
90% of the licences to train, the rest held out) and each licence held out in
turn. It uses only public API (a fit from scratch for every fold and ε), so it
is slow but independent of :mod:`vlmm.selection`'s one-pass machinery.

The rule was written down before it was run and is not tuned: 5 blocks as
``epsilon="auto"`` cuts them, the first block never held out (it has no past),
ε the lowest pooled held-out loss (ties to the larger ε). Whatever it shows,
``epsilon="auto"`` is not changed by it: the test text has been seen, so
adopting a rule because it passes there would be choosing on the test.

Run: ``.venv/bin/python bench/experiment_forward_cv.py`` (about 5 minutes);
it writes ``bench/experiment_forward_cv.md``.
"""
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))
from bench_vlmm import SMOOTHINGS, TEXT, grid_losses, licence_starts  # noqa: E402

from vlmm import VLMM, _io  # noqa: E402
from vlmm.selection import EPSILONS, fold_ranges  # noqa: E402

NAMES = ["GPL-3", "LGPL-3", "GPL-2", "LGPL-2.1", "GPL-1", "GFDL-1.3"]


def pieces(seqs, lo, hi):
    """The parts of ``seqs`` (laid end to end as :func:`vlmm.selection.fold_ranges` numbers them) in [lo, hi)."""
    out, at = [], 1  # buffer index of the first token: one boundary slot before each sequence
    for s in seqs:
        a, b = max(lo - at, 0), min(hi - at, s.size)
        if b > a:
            out.append(s[a:b])
        at += s.size + 1
    return out


def forward_choice(seqs, n_symbols, max_memory, smoothing, cv=5):
    """ε by forward chaining: block k (k >= 1) predicted by a fit on the blocks before it."""
    ranges = fold_ranges([s.size for s in seqs], cv)
    bits = {e: 0.0 for e in EPSILONS}
    n = 0
    for lo, hi in ranges[1:]:
        past, block = pieces(seqs, 0, lo), pieces(seqs, lo, hi)
        n += sum(b.size for b in block)
        for e in EPSILONS:
            model = VLMM(max_memory=max_memory, epsilon=e, smoothing=smoothing).fit(past, n_symbols=n_symbols)
            bits[e] += model.log_loss(block) * sum(b.size for b in block)
    return min(EPSILONS, key=lambda e: (bits[e] / n, -e))


def judged(train, held_out, n_symbols, max_memory, smoothing):
    """(forward-chaining ε, its held-out loss, best grid ε, its held-out loss) on one split."""
    grid, best = grid_losses(train, held_out, n_symbols, max_memory, smoothing)
    eps = forward_choice(train, n_symbols, max_memory, smoothing)
    return eps, grid[eps], best, grid[best]


def main():
    text = TEXT.read_bytes()
    symbols, codes = np.unique(np.frombuffer(text, dtype=np.uint8), return_inverse=True)
    K = symbols.size
    cut = int(len(text) * 0.9)
    docs = np.split(codes, licence_starts(text)[1:])
    lines = ["# Experiment: forward-chaining cross-validation for ε (not adopted)", "",
             "From `bench/experiment_forward_cv.py` (its docstring gives the rule and why it is not adopted). "
             "Gap = held-out loss at the forward-chaining choice minus the best grid value, bits/byte.", "",
             "| split | N | Witten-Bell: chosen ε | best ε | gap | Kneser-Ney: chosen ε | best ε | gap |",
             "|---|---|---|---|---|---|---|---|"]
    splits = [("the bench's split (90% / 10%)", [codes[:cut]], codes[cut:])]
    splits += [(f"{name} held out", [d for i, d in enumerate(docs) if i != h], docs[h]) for h, name in enumerate(NAMES)]
    within = {sm: 0 for sm in SMOOTHINGS}
    for label, train, held_out in splits:
        for N in (12, 20):
            cells = []
            for sm in SMOOTHINGS:
                eps, loss, best, best_loss = judged(train, held_out, K, N, sm)
                within[sm] += loss - best_loss <= 0.002
                cells += [f"{eps:g}", f"{best:g}", f"{loss - best_loss:+.4f}"]
            lines.append(f"| {label} | {N} | " + " | ".join(cells) + " |")
            print(lines[-1], flush=True)
    lines += [""] + [f"- {sm}: within 0.002 in {within[sm]} of {2 * len(splits)} cases" for sm in SMOOTHINGS]
    _io.write_text(HERE / "experiment_forward_cv.md", "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
