"""Benchmark of the behaviour models against the issues' speed targets (`make bench`).

Targets on this machine: generating all synthetic data in at most 20 s; the
prototype VLMM's prediction error over the whole silhouette test set (50
samples per frame, horizon 70) in at most 5 s; fitting the structured model on
either data set in at most 10 s and its full prediction evaluation in at most
20 s. Times are the median of ``--repeat`` runs in this process.
"""
import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from vlmm import PrototypeVLMM, StructuredModel, _io, predictor_error
from vlmm.study import datasets, experiments, paper  # noqa: E402


def timed(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", default=str(HERE / "results_behaviour.md"))
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        t, _ = timed(lambda: [datasets.generate(n, tmp) for n in datasets.NAMES], 1)
    rows.append(("generate all synthetic data (`make data`)", t, 20))
    data = {n: datasets.load(n) for n in datasets.NAMES}
    for name, ds in data.items():
        s = paper.SETTINGS[name]
        # Computed, not read from the prototype cache (.cache/prototypes), which would time a file read.
        t, protos = timed(lambda: experiments.prototypes_for(ds, cache=False), args.repeat)
        rows.append((f"{name}: {s.n_prototypes} prototypes (scikit-learn k-means, 5 restarts)", t, None))
        model = PrototypeVLMM(prototypes=protos, max_memory=5, epsilon=paper.EPSILON).fit(ds.train)
        t, _ = timed(lambda: predictor_error(model, ds.test, horizon=s.horizon,
                                             n_samples=paper.N_SAMPLES, rng=np.random.default_rng(0),
                                             progress=False), args.repeat)
        rows.append((f"{name}: prototype VLMM N=5, prediction error over the test set "
                     f"(50 samples/frame, horizon {s.horizon})", t, 5 if name == "silhouette" else None))
        N = {"silhouette": 6, "markers": 4}[name]
        t, sm = timed(lambda: StructuredModel(prototypes=experiments.prototypes_for(ds, cache=False), max_memory=N).fit(
            ds.train), args.repeat)
        rows.append((f"{name}: fit the structured model N={N}, its prototypes included", t, 10))
        t, _ = timed(lambda: predictor_error(sm, ds.test, horizon=s.horizon,
                                             n_samples=paper.N_SAMPLES, rng=np.random.default_rng(0),
                                             progress=False), args.repeat)
        rows.append((f"{name}: structured model, prediction error over the test set", t, 20))
    lines = ["| step | time (s) | target (s) | within |", "|---|---|---|---|"]
    for label, t, target in rows:
        within = "–" if target is None else ("yes" if t <= target else "**no**")
        lines.append(f"| {label} | {t:.2f} | {'–' if target is None else target} | {within} |")
    text = "\n".join(lines) + "\n"
    _io.write_text(args.out, text)
    print(text)


if __name__ == "__main__":
    main()
