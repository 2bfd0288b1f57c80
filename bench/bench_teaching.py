"""How long a student waits for each slider of the course (`make bench`).

The sliders of notebooks 00 and 02 (``vlmm.study.plotting.explore``) call one
function per move and show its figure. For each slider this times that call
for every value the slider is moved to, from the notebook's default setting
(the other sliders stay at theirs), figure rendered to PNG as Jupyter's
inline backend does, nothing cached (the primer caches nothing; the prototype
exploration caches only the data set's own setting, which is not moved to).
Issue 12 kept the sliders on condition that a change takes under a second.

Writes ``bench/teaching.md``, which ``tools/readme.py`` copies into
notebooks/README.md. The solutions' run times are measured with the
notebooks' (``bench/bench_build.py``, ``bench/notebook_timings.md``).
"""
import argparse
import io
import statistics
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from vlmm import _io
from vlmm.study import datasets  # noqa: E402
from vlmm.study.plotting import explore  # noqa: E402
from vlmm.study import paper

BUDGET = 1.0  # seconds per change


def render_inline():
    """What ``plt.show()`` costs under Jupyter's inline backend: every open figure drawn to PNG."""
    for num in plt.get_fignums():
        plt.figure(num).savefig(io.BytesIO(), format="png", bbox_inches="tight")
    plt.close("all")


def timed(call, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        call()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per value (the median is kept)")
    parser.add_argument("--out", default=str(HERE / "teaching.md"))
    args = parser.parse_args()
    plt.show = render_inline  # explore's functions end with plt.show(), as in a notebook
    sil = datasets.load("silhouette")
    s = paper.SETTINGS["silhouette"]
    primer = dict(epsilon=0.02, max_memory=3, slip=0.05)
    explore_sil = lambda **kw: explore.prototypes(sil, **kw)  # noqa: E731
    sliders = [  # (notebook, slider, function, [(value, its call's arguments)])
        ("00", "ε", explore.primer, [(e, dict(primer, epsilon=e)) for e in explore.EPSILONS if e != 0.02]),
        ("00", "N", explore.primer, [(n, dict(primer, max_memory=n)) for n in range(0, 9) if n != 3]),
        ("00", "slip", explore.primer, [(p, dict(primer, slip=p)) for p in (0.0, 0.1, 0.2, 0.3)]),
        ("02", "prototypes", explore_sil, [(k, dict(n_prototypes=k)) for k in (10, 30, 50, 100, 140, 200)]),
        ("02", "λ", explore_sil, [(lam, dict(lam=lam)) for lam in explore.LAMBDAS if lam != s.lam]),
    ]
    lines = ["| notebook | slider | values moved to | median (s) | slowest (s) | under 1 s |",
             "|---|---|---|---|---|---|"]
    for notebook, name, function, moves in sliders:
        times = []
        for value, kwargs in moves:
            times.append(timed(lambda: function(**kwargs), args.repeat))
            print(f"{notebook} {name} = {value:g}: {times[-1]:.2f} s", file=sys.stderr, flush=True)
        lines.append(f"| {notebook} | {name} | {', '.join(f'{v:g}' for v, _ in moves)} | "
                     f"{statistics.median(times):.2f} | {max(times):.2f} | "
                     f"{'yes' if max(times) < BUDGET else '**no**'} |")
    text = ("Measured by `make bench` (`bench/bench_teaching.py`) on this project's 2-core machine, one thread "
            "per process as `make lab` runs: the time from a slider's move to its redrawn figure, for each "
            "value it was moved to from the notebook's default (median of "
            f"{args.repeat} runs each).\n\n" + "\n".join(lines) + "\n")
    _io.write_text(args.out, text)
    print(text)


if __name__ == "__main__":
    main()
