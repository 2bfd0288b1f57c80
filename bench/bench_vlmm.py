"""Benchmark: vlmm against the PyPI package ``vlmc`` (BCT), in one run.

Run with ``make bench``. Every fit runs in a fresh subprocess so that its peak
resident memory is its own; times are the median of ``--repeat`` fits. The
machine is shared and noisy, so compare the two libraries within one run (the
ratio column), not absolute times across runs.

Cases (from issue 2):
  * |Σ| = 70, 300k tokens, N = 20 (both libraries); 1M tokens, N = 20 (vlmm);
  * |Σ| = 10, 1M tokens, N = 5 (both);
  * held-out log-loss on a |Σ| = 10 source at 1M tokens, ε swept over decades,
    against the source's entropy rate;
  * held-out log-loss on natural-language text (the GNU licence texts, bytes
    as symbols) against what bz2 and xz achieve on the same split.
"""
import argparse
import bz2
import json
import lzma
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from vlmm import _io  # noqa: E402
from vlmm.sources import ContextTreeSource  # noqa: E402

TEXT = HERE / "data" / "gnu-licenses.txt"


def rss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


# --------------------------------------------------------------- worker side
def worker(spec_path):
    spec = json.loads(Path(spec_path).read_text())
    data = np.load(spec["data"])
    train = [data[k] for k in sorted(data.files) if k.startswith("train")]
    test = [data[k] for k in sorted(data.files) if k.startswith("test")]
    K, N = spec["n_symbols"], spec["max_memory"]
    if spec["library"] == "vlmm":
        from vlmm import VLMM
        make = lambda: VLMM(max_memory=N, epsilon=spec["epsilon"])  # noqa: E731
        fit = lambda m: m.fit(train, n_symbols=K)  # noqa: E731
    else:
        import vlmc
        rows = [t.tolist() for t in train]
        beta = float(np.nextafter(1.0, 0)) if K > 40 else None  # default rounds to 1 for big Σ
        make = lambda: vlmc.VLMC(alphabet_size=K, max_depth=N, beta=beta)  # noqa: E731
        fit = lambda m: m.fit(rows)  # noqa: E731
    before = rss_mb()
    model = make()
    t0 = time.perf_counter()
    fit(model)
    seconds = time.perf_counter() - t0
    peak = rss_mb()
    out = dict(seconds=seconds, peak_mb=peak, increment_mb=peak - before)
    if spec["library"] == "vlmm":
        out["n_states"] = model.n_states
        if spec["score"]:
            out["log_loss"] = model.log_loss(test)
    else:
        out["n_states"] = model.context_count
        if spec["score"]:
            total, count = 0.0, 0
            for s in test:
                s = s.tolist()
                for t in range(len(s)):
                    p = model.predict_proba(s[max(0, t - N):t])
                    total -= np.log2(p[s[t]])
                    count += 1
            out["log_loss"] = total / count
    print(json.dumps(out))


# ----------------------------------------------------------- driver side
def run(library, data, n_symbols, max_memory, epsilon=None, repeat=1, score=False):
    """Fit in fresh subprocesses; median time, max peak memory, log-loss once."""
    results = []
    for r in range(repeat):
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            json.dump(dict(library=library, data=data, n_symbols=n_symbols, max_memory=max_memory,
                           epsilon=epsilon, score=score and r == 0), f)
        proc = subprocess.run([sys.executable, __file__, "--worker", f.name],
                              capture_output=True, text=True, check=False)
        Path(f.name).unlink()
        if proc.returncode:
            raise RuntimeError(f"{library} worker failed:\n{proc.stderr}")
        results.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    out = dict(results[0])
    out["seconds"] = float(np.median([r["seconds"] for r in results]))
    out["peak_mb"] = max(r["peak_mb"] for r in results)
    out["increment_mb"] = max(r["increment_mb"] for r in results)
    return out


def save_source_data(path, src, n_train, n_test, rng, n_sequences=10):
    train = src.generate(n_train // n_sequences, rng=rng, n_sequences=n_sequences)
    test = src.generate(n_test // n_sequences, rng=rng, n_sequences=n_sequences) if n_test else []
    arrays = {f"train{i:03d}": s for i, s in enumerate(train)}
    arrays.update({f"test{i:03d}": s for i, s in enumerate(test)})
    np.savez(path, **arrays)
    return train, test


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worker")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", default=str(HERE / "results.md"))
    args = parser.parse_args()
    if args.worker:
        return worker(args.worker)

    rng = np.random.default_rng(2001)
    lines = ["# Benchmark results (`make bench`)", "",
             "Each fit in a fresh process; time is the median of "
             f"{args.repeat} fits, memory the peak resident set of the process "
             "(data loading included). Shared 2-core machine: compare within this run.", ""]
    tmp = Path(tempfile.mkdtemp(prefix="vlmm-bench-"))

    # ---- speed and memory -------------------------------------------------
    lines += ["## Fit time and memory", "",
              "| case | library | states | fit (s) | peak RSS (MB) | fit increment (MB) | time vs vlmc |",
              "|---|---|---|---|---|---|---|"]
    src70 = ContextTreeSource.random(70, 6, rng)
    src10 = ContextTreeSource.random(10, 6, rng)
    cases = [("alphabet 70, 300k tokens, N=20", src70, 300_000, 20, True),
             ("alphabet 70, 1M tokens, N=20", src70, 1_000_000, 20, False),
             ("alphabet 10, 1M tokens, N=5", src10, 1_000_000, 5, True)]
    speed = {}
    for name, src, n, N, with_vlmc in cases:
        path = tmp / f"speed-{src.n_symbols}-{n}.npz"
        save_source_data(path, src, n, 0, rng)
        mine = run("vlmm", str(path), src.n_symbols, N, epsilon=1e-4, repeat=args.repeat)
        theirs = run("vlmc", str(path), src.n_symbols, N, repeat=args.repeat) if with_vlmc else None
        speed[name] = (mine, theirs)
        ratio = f"{mine['seconds'] / theirs['seconds']:.3f}" if theirs else "(vlmc not run)"
        lines.append(f"| {name} | vlmm (ε=1e-4) | {mine['n_states']} | {mine['seconds']:.2f} | "
                     f"{mine['peak_mb']:.0f} | {mine['increment_mb']:.0f} | {ratio} |")
        if theirs:
            lines.append(f"| {name} | vlmc (BCT) | {theirs['n_states']} | {theirs['seconds']:.2f} | "
                         f"{theirs['peak_mb']:.0f} | {theirs['increment_mb']:.0f} | 1 |")
        print(lines[-1], flush=True)

    # ---- log-loss against the source --------------------------------------
    path = tmp / "entropy.npz"
    train, test = save_source_data(path, src10, 1_000_000, 200_000, rng)
    source_test = src10.log_loss(test)
    big = src10.generate(10_000, rng=rng, n_sequences=1000)
    per_seq = np.array([src10.log_loss(s) for s in big])
    rate, rate_se = per_seq.mean(), per_seq.std(ddof=1) / np.sqrt(per_seq.size)
    lines += ["", "## Held-out log-loss on a variable-order source", "",
              f"Alphabet of 10, context tree of depth {src10.depth} with {len(src10.contexts)} leaves; "
              "1M training tokens, 200k held-out. Entropy rate estimated on 10M fresh tokens: "
              f"**{rate:.4f} ± {rate_se:.4f}** bits/symbol; the source itself scores "
              f"**{source_test:.4f}** on the held-out tokens (the floor; excess = model - this).", "",
              "| library | N | ε | states | held-out bits/symbol | excess over the source |",
              "|---|---|---|---|---|---|"]
    best = None
    for eps in (1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6):
        r = run("vlmm", str(path), 10, 20, epsilon=eps, score=True)
        if best is None or r["log_loss"] < best[1]["log_loss"]:
            best = (eps, r)
        lines.append(f"| vlmm | 20 | {eps:g} | {r['n_states']} | {r['log_loss']:.4f} | "
                     f"{r['log_loss'] - source_test:+.4f} |")
        print(lines[-1], flush=True)
    r = run("vlmc", str(path), 10, 20, score=True)
    lines.append(f"| vlmc (BCT) | 20 | – | {r['n_states']} | {r['log_loss']:.4f} | "
                 f"{r['log_loss'] - source_test:+.4f} |")
    vlmc_excess = r["log_loss"] - source_test
    lines += ["", f"Best ε for vlmm: {best[0]:g}, excess {best[1]['log_loss'] - source_test:+.4f} "
              f"bits/symbol (vlmc BCT: {vlmc_excess:+.4f}).", ""]

    # ---- natural-language text --------------------------------------------
    text = TEXT.read_bytes()
    cut = int(len(text) * 0.9)
    train_b, test_b = text[:cut], text[cut:]
    symbols, codes = np.unique(np.frombuffer(text, dtype=np.uint8), return_inverse=True)
    path = tmp / "text.npz"
    np.savez(path, train000=codes[:cut], test000=codes[cut:])

    def conditional_bits(compress):
        return 8 * (len(compress(train_b + test_b)) - len(compress(train_b))) / len(test_b)

    lines += ["## Natural-language text", "",
              f"`bench/data/gnu-licenses.txt` ({len(text):,} bytes of English: GPL-3, LGPL-3, "
              "GPL-2, LGPL-2.1, GPL-1 and GFDL-1.3 as Debian ships them, which their terms let "
              f"anyone copy verbatim), {symbols.size} distinct bytes; "
              "first 90% to train, last 10% held out (the second half of the GFDL, the one "
              "text not repeated in another licence). A compressor's rate is the extra compressed "
              "size of the held-out part given the training part.", "",
              "| method | held-out bits/byte |", "|---|---|",
              f"| bz2 (level 9) | {conditional_bits(lambda b: bz2.compress(b, 9)):.3f} |",
              f"| xz (preset 9, extreme) | "
              f"{conditional_bits(lambda b: lzma.compress(b, preset=9 | lzma.PRESET_EXTREME)):.3f} |"]
    for N, eps in ((5, 1e-4), (8, 3e-5), (8, 1e-5), (12, 1e-6)):
        r = run("vlmm", str(path), int(symbols.size), N, epsilon=eps, score=True)
        lines.append(f"| vlmm N={N}, ε={eps:g} ({r['n_states']} states) | {r['log_loss']:.3f} |")
        print(lines[-1], flush=True)
    r = run("vlmc", str(path), int(symbols.size), 8, score=True)
    lines.append(f"| vlmc BCT, depth 8 ({r['n_states']} contexts) | {r['log_loss']:.3f} |")
    _io.write_text(args.out, "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
