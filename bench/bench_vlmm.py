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
    as symbols) against what bz2 and xz achieve on the same split;
  * both with Witten-Bell and with Kneser-Ney smoothing (issue 13, section 4);
  * ``epsilon="auto"`` (ε chosen by 5-fold cross-validation, issue 13,
    section 3) on both: its time against single fits in the same run, the ε
    it chose and its held-out loss against the best value of its grid.
"""
import argparse
import bz2
import json
import lzma
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
# A worker process (--worker) must carry nothing but the library it measures: the driver's own imports
# (scipy.stats, the study's symbol sources) are made inside the functions that use them.
from vlmm import _io  # noqa: E402
from vlmm.selection import EPSILONS  # noqa: E402

SMOOTHINGS = ("witten-bell", "kneser-ney")

TEXT = HERE / "data" / "gnu-licenses.txt"


def rss_mb():
    """Peak resident set of this process since it started (MB).

    Linux's ``VmHWM`` belongs to the address space, which ``exec`` replaces; ``ru_maxrss`` would also count
    the parent's pages this process shared between its fork and its exec (a driver that has loaded numpy
    makes every worker look at least as big as itself).
    """
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


# --------------------------------------------------------------- worker side
def worker(spec_path):
    spec = json.loads(Path(spec_path).read_text())
    data = np.load(spec["data"])
    train = [data[k] for k in sorted(data.files) if k.startswith("train")]
    test = [data[k] for k in sorted(data.files) if k.startswith("test")]
    K, N = spec["n_symbols"], spec["max_memory"]
    smoothing = spec.get("smoothing", SMOOTHINGS[0])
    if spec["library"] == "vlmm":
        if not isinstance(spec["epsilon"], float):
            import pandas  # noqa: F401  (selection_ is a DataFrame: import it before the clock, once per process)

        from vlmm import VLMM
        make = lambda: VLMM(max_memory=N, epsilon=spec["epsilon"], smoothing=smoothing)  # noqa: E731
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
        out["n_states"] = model.n_states_
        if spec["score"]:
            out["log_loss"] = model.log_loss(test)
            for other in spec.get("also", ()):  # the same tree, another predictive distribution
                again = VLMM(max_memory=N, epsilon=spec["epsilon"], smoothing=other).fit(train, n_symbols=K)
                out[f"log_loss_{other}"] = again.log_loss(test)
        if hasattr(model, "selection_"):
            chosen = model.selection_[model.selection_["chosen"]].iloc[0]
            out.update(epsilon=model.epsilon_, max_memory=int(chosen["max_memory"]),
                       cv_bits=float(chosen["bits_per_symbol"]))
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
IMPORTS = ("pass", "import numpy", "from vlmm import VLMM", "import vlmm.study.data.datasets")
IMPORT_RUNS = 7


def import_cost(code, runs=IMPORT_RUNS):
    """Median wall time (s) and peak resident set (MB) of ``python -c code`` in a fresh process."""
    times, peaks = [], []
    probe = (f"{code}\nfrom pathlib import Path\n"
             "print(next(int(l.split()[1]) for l in Path('/proc/self/status').read_text().splitlines() "
             "if l.startswith('VmHWM:')) / 1024)")
    for _ in range(runs):
        t0 = time.perf_counter()
        out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True,
                             cwd=HERE.parent)
        times.append(time.perf_counter() - t0)
        peaks.append(float(out.stdout.strip().splitlines()[-1]))
    return float(np.median(times)), float(np.median(peaks))


def run(library, data, n_symbols, max_memory, epsilon=None, repeat=1, score=False,
        smoothing=SMOOTHINGS[0], also=()):
    """Fit in fresh subprocesses; median time, max peak memory, log-loss once.

    ``also``: other smoothings to score the same (N, ε) with (not timed).
    """
    results = []
    for r in range(repeat):
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            json.dump(dict(library=library, data=data, n_symbols=n_symbols, max_memory=max_memory,
                           epsilon=epsilon, score=score and r == 0, smoothing=smoothing,
                           also=list(also)), f)
        proc = subprocess.run([sys.executable, __file__, "--worker", f.name],
                              capture_output=True, text=True, check=False)
        Path(f.name).unlink()
        if proc.returncode:
            raise RuntimeError(f"{library} worker failed:\n{proc.stderr}")
        results.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    return merge(results)


def merge(results):
    """Several runs of one fit as one: the first's scores, the median time, the largest memory."""
    out = dict(results[0])
    out["seconds"] = float(np.median([r["seconds"] for r in results]))
    out["each"] = [r["seconds"] for r in results]
    out["peak_mb"] = max(r["peak_mb"] for r in results)
    out["increment_mb"] = max(r["increment_mb"] for r in results)
    return out


def fold_overlap(train, test, n, cv=5):
    """Shares of n-grams already seen: of each held-out fold in the other folds, and of the test in training.

    The folds are ``epsilon="auto"``'s for one sequence: ``cv`` contiguous
    blocks. Where the first share is well above the second, cross-validation
    scores text the model has in effect already seen (near-duplicate
    passages in different folds), and so favours a small ε.
    """
    cuts = [len(train) * f // cv for f in range(cv + 1)]
    folds = [train[cuts[f]:cuts[f + 1]] for f in range(cv)]
    in_folds = [seen_share(folds[:f] + folds[f + 1:], folds[f], n) for f in range(cv)]
    return float(np.mean(in_folds)), seen_share([train], test, n)


def licence_starts(text):
    """Byte offsets where each licence of the text corpus begins.

    A licence begins at its title, a centred line "GNU ... License" (any case)
    directly followed by a "Version ..." line; the section headers that repeat
    a licence's name inside it are not followed by one.
    """
    lines = text.split(b"\n")
    offsets = np.cumsum([0] + [len(line) + 1 for line in lines])
    return [int(offsets[i]) for i in range(len(lines) - 1)
            if re.fullmatch(rb"\s+GNU [A-Za-z ]+LICEN[SC]E\s*", lines[i].upper())
            and re.match(rb"\s+VERSION ", lines[i + 1].upper())]


def grid_losses(train, held_out, n_symbols, max_memory, smoothing):
    """Held-out loss of a single fit at every ε of the grid, and the best ε (ties to the larger, as "auto")."""
    from vlmm import VLMM
    grid = {e: VLMM(max_memory=max_memory, epsilon=e, smoothing=smoothing).fit(train, n_symbols=n_symbols)
            .log_loss(held_out) for e in EPSILONS}
    return grid, min(grid, key=lambda e: (grid[e], -e))


def leave_one_licence_out(codes, starts, n_symbols, memories, cv=5):
    """Judge ``epsilon="auto"`` on each licence in turn, trained on the others (nested evaluation).

    Each licence is held out once; the model is chosen by ``epsilon="auto"``
    on the other licences (one sequence each, so the inner folds are whole
    licences) and scored on the held-out one, against the best single fit of
    the grid on the same split. Returns rows of (licence index, N, smoothing,
    chosen ε, its held-out loss, best grid ε, its held-out loss, the held-out
    loss at every ε of the grid as a dict). Ties go to the larger ε, as
    ``epsilon="auto"``'s own.
    """
    from vlmm import VLMM
    docs = np.split(codes, starts[1:])
    rows = []
    for h, held_out in enumerate(docs):
        train = [d for i, d in enumerate(docs) if i != h]
        for N in memories:
            for sm in SMOOTHINGS:
                auto = VLMM(max_memory=N, epsilon="auto", smoothing=sm, cv=cv).fit(train, n_symbols=n_symbols)
                grid, best = grid_losses(train, held_out, n_symbols, N, sm)
                loss = auto.log_loss(held_out)
                if abs(loss - grid[auto.epsilon_]) > 1e-9:  # auto = a fit at the chosen ε, exactly
                    raise RuntimeError(f"epsilon='auto' scored {loss}, a fit at {auto.epsilon_} "
                                       f"{grid[auto.epsilon_]}")
                rows.append((h, N, sm, auto.epsilon_, loss, best, grid[best], grid))
    return rows


def seen_share(others, held_out, n):
    """Share of the n-grams of ``held_out`` (bytes) that occur in any of ``others``."""
    seen = {o[i:i + n] for o in others for i in range(len(o) - n + 1)}
    return float(np.mean([held_out[i:i + n] in seen for i in range(len(held_out) - n + 1)]))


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
    parser.add_argument("--rounds", type=int, default=5,
                        help="interleaved rounds of the epsilon='auto' timings")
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
    from vlmm.study.data.sources import ContextTreeSource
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
    # The budgets of the speed issue, from the rows above (same run).
    budgets = [("fit time, alphabet 10, 1M tokens, N=5: vlmm / vlmc", "alphabet 10, 1M tokens, N=5", "seconds", 0.5),
               ("peak RSS of the fitting process, the same case: vlmm / vlmc", "alphabet 10, 1M tokens, N=5",
                "peak_mb", 1.5),
               ("fit time, alphabet 70, 300k tokens, N=20: vlmm / vlmc", "alphabet 70, 300k tokens, N=20",
                "seconds", 0.1)]
    lines += ["", "| budget | ratio | at most | met |", "|---|---|---|---|"]
    for label, case, key, limit in budgets:
        mine, theirs = speed[case]
        ratio = mine[key] / theirs[key]
        lines.append(f"| {label} | {ratio:.3f} | {limit:g} | {'yes' if ratio <= limit else '**no**'} |")

    # ---- the import ----------------------------------------------------------
    lines += ["", "## The import", "",
              f"Wall time and peak resident set of a fresh `python -c ...`, the median of {IMPORT_RUNS} runs "
              "(the interpreter's own start included; its cost alone is the first row).", "",
              "| command | seconds | peak RSS (MB) |", "|---|---|---|"]
    imports = {code: import_cost(code) for code in IMPORTS}
    for code, (seconds, mb) in imports.items():
        lines.append(f"| `python -c \"{code}\"` | {seconds:.2f} | {mb:.0f} |")
    seconds, mb = imports["from vlmm import VLMM"]
    lines += ["", "| budget | measured | at most | met |", "|---|---|---|---|",
              f"| `from vlmm import VLMM`: seconds | {seconds:.2f} | 0.6 | {'yes' if seconds <= 0.6 else '**no**'} |",
              f"| `from vlmm import VLMM`: peak RSS (MB) | {mb:.0f} | 90 | {'yes' if mb <= 90 else '**no**'} |"]
    print("\n".join(lines[-8:]), flush=True)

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
              f"**{source_test:.4f}** on the held-out tokens (the floor; excess = model - this). "
              "The same PST scored with both predictive distributions (`smoothing=`).", "",
              "| library | N | ε | states | held-out bits/symbol | excess over the source "
              "| Kneser-Ney bits/symbol | Kneser-Ney excess |",
              "|---|---|---|---|---|---|---|---|"]
    sweep = {}
    for eps in sorted(EPSILONS, reverse=True):
        r = run("vlmm", str(path), 10, 20, epsilon=eps, score=True, also=SMOOTHINGS[1:])
        sweep[eps] = {SMOOTHINGS[0]: r["log_loss"], SMOOTHINGS[1]: r[f"log_loss_{SMOOTHINGS[1]}"]}
        kn = sweep[eps][SMOOTHINGS[1]]
        lines.append(f"| vlmm | 20 | {eps:g} | {r['n_states']} | {r['log_loss']:.4f} | "
                     f"{r['log_loss'] - source_test:+.4f} | {kn:.4f} | {kn - source_test:+.4f} |")
        print(lines[-1], flush=True)
    r = run("vlmc", str(path), 10, 20, score=True)
    lines.append(f"| vlmc (BCT) | 20 | – | {r['n_states']} | {r['log_loss']:.4f} | "
                 f"{r['log_loss'] - source_test:+.4f} | – | – |")
    vlmc_excess = r["log_loss"] - source_test
    best = {sm: min(sweep, key=lambda e: sweep[e][sm]) for sm in SMOOTHINGS}
    lines += ["", f"Best ε for vlmm: {best[SMOOTHINGS[0]]:g}, excess "
              f"{sweep[best[SMOOTHINGS[0]]][SMOOTHINGS[0]] - source_test:+.4f} bits/symbol with Witten-Bell; "
              f"{best[SMOOTHINGS[1]]:g}, excess {sweep[best[SMOOTHINGS[1]]][SMOOTHINGS[1]] - source_test:+.4f} "
              f"with Kneser-Ney (vlmc BCT: {vlmc_excess:+.4f}).", ""]
    auto_cases = [("variable-order source, 1M tokens", str(path), 10, 20, sweep)]

    # ---- natural-language text --------------------------------------------
    text = TEXT.read_bytes()
    cut = int(len(text) * 0.9)
    train_b, test_b = text[:cut], text[cut:]
    symbols, codes = np.unique(np.frombuffer(text, dtype=np.uint8), return_inverse=True)
    path = tmp / "text.npz"
    np.savez(path, train000=codes[:cut], test000=codes[cut:])
    K = int(symbols.size)

    def conditional_bits(compress):
        return 8 * (len(compress(train_b + test_b)) - len(compress(train_b))) / len(test_b)

    bz2_bits = conditional_bits(lambda b: bz2.compress(b, 9))
    text_sweep, text_states = {}, {}
    for N in (5, 8, 12, 20):
        text_sweep[N] = {}
        for eps in sorted(EPSILONS, reverse=True):
            r = run("vlmm", str(path), K, N, epsilon=eps, score=True, also=SMOOTHINGS[1:])
            text_sweep[N][eps] = {SMOOTHINGS[0]: r["log_loss"],
                                  SMOOTHINGS[1]: r[f"log_loss_{SMOOTHINGS[1]}"]}
            text_states[N, eps] = r["n_states"]
            print(N, eps, text_sweep[N][eps], flush=True)
    cells = [(N, e) for N in text_sweep for e in text_sweep[N]]
    top = {sm: min(cells, key=lambda k: text_sweep[k[0]][k[1]][sm]) for sm in SMOOTHINGS}
    lines += ["## Natural-language text", "",
              f"`bench/data/gnu-licenses.txt` ({len(text):,} bytes of English: GPL-3, LGPL-3, "
              "GPL-2, LGPL-2.1, GPL-1 and GFDL-1.3 as Debian ships them, which their terms let "
              f"anyone copy verbatim), {symbols.size} distinct bytes; "
              "first 90% to train, last 10% held out (the second half of the GFDL, the one "
              "text not repeated in another licence). A compressor's rate is the extra compressed "
              "size of the held-out part given the training part; the vlmm rows are the best "
              "(N, ε) of the sweep below for each smoothing.", "",
              "| method | held-out bits/byte |", "|---|---|",
              f"| bz2 (level 9) | {bz2_bits:.3f} |",
              f"| xz (preset 9, extreme) | "
              f"{conditional_bits(lambda b: lzma.compress(b, preset=9 | lzma.PRESET_EXTREME)):.3f} |"]
    for sm in SMOOTHINGS:
        N, eps = top[sm]
        lines.append(f"| vlmm {sm}, N={N}, ε={eps:g} ({text_states[N, eps]} states) | "
                     f"{text_sweep[N][eps][sm]:.3f} |")
    r = run("vlmc", str(path), K, 8, score=True)
    lines.append(f"| vlmc BCT, depth 8 ({r['n_states']} contexts) | {r['log_loss']:.3f} |")
    kn_best = text_sweep[top[SMOOTHINGS[1]][0]][top[SMOOTHINGS[1]][1]][SMOOTHINGS[1]]
    lines += ["", f"Kneser-Ney against bz2: {kn_best:.3f} / {bz2_bits:.3f} = {kn_best / bz2_bits:.3f} "
              f"(goal: at most 1.05, **{'met' if kn_best <= 1.05 * bz2_bits else 'not met'}**).", "",
              "Every (N, ε), both smoothings (held-out bits/byte):", "",
              "| N | ε | states | Witten-Bell | Kneser-Ney |", "|---|---|---|---|---|"]
    for N in text_sweep:
        for eps, v in text_sweep[N].items():
            lines.append(f"| {N} | {eps:g} | {text_states[N, eps]} | {v[SMOOTHINGS[0]]:.3f} | "
                         f"{v[SMOOTHINGS[1]]:.3f} |")
    auto_cases += [(f"text, N={N}", str(path), K, N, text_sweep[N]) for N in (12, 20)]

    # ---- epsilon="auto" -----------------------------------------------------
    lines += ["", "## ε chosen by cross-validation (`epsilon=\"auto\"`)", "",
              "5-fold cross-validated held-out log-loss over the default grid (decades and half-decades "
              "from 1e-6 to 1e-2, searched coarse to fine), folds over the 10 training sequences of the "
              "source and 5 contiguous blocks of the one text, then a fit on all the training data at "
              "the chosen ε. Held-out = the same held-out data as above; best grid value = the best "
              "held-out loss of single fits over the same grid (the sweeps above). Times: median of "
              f"{args.rounds} rounds, each fitting auto, then at the chosen ε, then at ε=1e-4 (the same "
              "smoothing), each in a fresh process: interleaved, so that a burst of load on the shared "
              "machine slows the three fits of its round alike rather than one of them.", "",
              "| data | smoothing | N | chosen ε | CV bits/symbol | held-out | best grid ε "
              "| its held-out | gap | auto (s) | fit at chosen ε (s) | ratio | fit at ε=1e-4 (s) | ratio "
              "| peak MB auto / fit |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    verdicts = []
    for name, data, n_sym, N, grid_losses in auto_cases:
        for sm in SMOOTHINGS:
            rounds = []
            for r in range(args.rounds):
                a = run("vlmm", data, n_sym, N, epsilon="auto", score=r == 0, smoothing=sm)
                chosen = rounds[0][0]["epsilon"] if rounds else a["epsilon"]
                rounds.append((a, run("vlmm", data, n_sym, N, epsilon=chosen, smoothing=sm),
                               run("vlmm", data, n_sym, N, epsilon=1e-4, smoothing=sm)))
            auto, at_chosen, default = (merge(list(fits)) for fits in zip(*rounds))
            spread = [a["seconds"] / max(c["seconds"], d["seconds"]) for a, c, d in rounds] + \
                [a["seconds"] / min(c["seconds"], d["seconds"]) for a, c, d in rounds]
            best_eps = min(grid_losses, key=lambda e: grid_losses[e][sm])
            gap = auto["log_loss"] - grid_losses[best_eps][sm]
            ratio = auto["seconds"] / at_chosen["seconds"]
            ratio_default = auto["seconds"] / default["seconds"]
            lines.append(f"| {name} | {sm} | {N} | {auto['epsilon']:g} | {auto['cv_bits']:.4f} | "
                         f"{auto['log_loss']:.4f} | {best_eps:g} | {grid_losses[best_eps][sm]:.4f} | "
                         f"{gap:+.4f} | {auto['seconds']:.2f} | {at_chosen['seconds']:.2f} | {ratio:.1f} | "
                         f"{default['seconds']:.2f} | {ratio_default:.1f} | "
                         f"{auto['peak_mb']:.0f} / {at_chosen['peak_mb']:.0f} |")
            print(lines[-1], flush=True)
            verdicts.append((name, sm, gap, ratio, ratio_default, min(spread), max(spread)))
    lines += ["", "Claims (issue 13): the choice within 0.002 bits/symbol of the best grid value; "
              "auto at most 5x a single fit on the source (judged on the medians; the range is of "
              "single rounds, against either fit)."]
    for name, sm, gap, ratio, ratio_default, low, high in verdicts:
        met = "met" if max(ratio, ratio_default) <= 5 else "not met"
        cost = (f"; cost {ratio:.1f}x the fit at the chosen ε, {ratio_default:.1f}x the fit at "
                f"ε=1e-4 (**{met}**; single rounds {low:.1f}x-{high:.1f}x)" if name.startswith("variable") else "")
        why = "; why: below" if gap > 0.002 and name.startswith("text") else ""
        lines.append(f"- {name}, {sm}: gap {gap:+.4f} (**{'met' if gap <= 0.002 else 'not met'}**){cost}{why}")
    lines += ["", "Why Witten-Bell's choice misses on the text (measured): the licences repeat one "
              "another's passages, so a contiguous fold of the training text is much more often already "
              "seen in the other folds than the held-out GFDL half is in the training text. Shares of "
              "n-grams seen before:", "", "| n | held-out fold in the other folds | test in training |",
              "|---|---|---|"]
    for n in (8, 12, 20):
        in_folds, in_train = fold_overlap(train_b, test_b, n)
        lines.append(f"| {n} | {in_folds:.3f} | {in_train:.3f} |")
    lines += ["", "Cross-validation therefore rewards memorising (a small ε) more than the test does; "
              "Kneser-Ney's discounting is less hurt by it."]

    # ---- nested evaluation: each licence held out once ----------------------
    starts = licence_starts(text)
    names = ["GPL-3", "LGPL-3", "GPL-2", "LGPL-2.1", "GPL-1", "GFDL-1.3"]
    if len(starts) != len(names) or starts[0] != 0:
        raise RuntimeError(f"expected {len(names)} licences starting at byte 0, found starts {starts}")
    nested = leave_one_licence_out(codes, starts, K, (12, 20))
    docs = [text[a:b] for a, b in zip(starts, starts[1:] + [len(text)])]
    seen = [seen_share([d for i, d in enumerate(docs) if i != h], docs[h], 12) for h in range(len(docs))]
    lines += ["", "Is it the split? Each licence held out in turn (nested evaluation: `epsilon=\"auto\"` "
              "on the other five, one sequence each, so the inner folds are whole licences; the "
              "held-out licence judges, against the best single fit of the grid on the same split):", "",
              "| held-out licence | its 12-grams seen in the others | N | Witten-Bell: chosen ε | best ε "
              "| gap | Kneser-Ney: chosen ε | best ε | gap |", "|---|---|---|---|---|---|---|---|---|"]
    by = {tuple(row[:3]): row[3:] for row in nested}
    for h, name in enumerate(names):
        for N in (12, 20):
            cells = []
            for sm in SMOOTHINGS:
                eps, loss, best, best_loss, _ = by[h, N, sm]
                cells += [f"{eps:g}", f"{best:g}", f"{loss - best_loss:+.4f}"]
            lines.append(f"| {name} | {seen[h]:.2f} | {N} | " + " | ".join(cells) + " |")
    lines.append("")
    regret = {}
    for sm in SMOOTHINGS:
        rows = [r for r in nested if r[2] == sm]
        gaps = np.array([loss - best_loss for *_, loss, _, best_loss, _ in rows])
        bests = sorted({r[5] for r in rows})
        # The best any one fixed ε could do: its largest regret over the splits, for each ε of the grid.
        regret[sm] = {e: max(r[7][e] - r[6] for r in rows) for e in EPSILONS}
        fixed = min(regret[sm], key=regret[sm].get)
        misses = sorted({names[r[0]] for r in rows if r[4] - r[6] > 0.002})
        lines.append(f"- {sm}: within 0.002 in {int((gaps <= 0.002).sum())} of {gaps.size} splits"
                     f"{' (missed with ' + ', '.join(misses) + ' held out)' if misses else ''}; "
                     f"mean gap {gaps.mean():+.4f}, largest {gaps.max():+.4f}; the best grid ε ranges "
                     f"over {', '.join(f'{b:g}' for b in bests)}; the best single fixed ε ({fixed:g}) is up "
                     f"to {regret[sm][fixed]:+.4f} from the best on some split")
    wb = {N: [r for r in nested if r[1] == N and r[2] == SMOOTHINGS[0]] for N in (12, 20)}
    from scipy.stats import spearmanr
    rho_seen = {N: spearmanr([seen[r[0]] for r in rows], np.log10([r[5] for r in rows])).statistic
                for N, rows in wb.items()}
    rho_chosen = {N: spearmanr(np.log10([r[3] for r in rows]), np.log10([r[5] for r in rows])).statistic
                  for N, rows in wb.items()}
    kn_largest = max(r[4] - r[6] for r in nested if r[2] == SMOOTHINGS[1])
    lines += ["", "On these six licences Witten-Bell's best ε falls as more of the held-out licence repeats "
              "the others (Spearman ρ between the share of its 12-grams seen in the others and log ε of "
              "the best grid value, over the six licences: "
              + ", ".join(f"{rho_seen[N]:+.2f} at N={N}" for N in wb) + "; descriptive, six points), and "
              "cross-validation on the other five did not track it (ρ between the chosen and the best log ε: "
              + ", ".join(f"{rho_chosen[N]:+.2f} at N={N}" for N in wb) + "; negative: the choice moves "
              "against the best). No fixed ε does well on every split either (the "
              f"best one is {min(regret[SMOOTHINGS[0]].values()):+.4f} bits/byte off on some split). We found "
              "no training-only rule that tracks this. Kneser-Ney's best ε hardly moves, so its choice stays "
              f"close (largest gap {kn_largest:+.4f}); it is also far better on the text outright (the table "
              "above)."]
    _io.write_text(args.out, "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
