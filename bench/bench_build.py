"""Build timings (`make bench`): every notebook alone, a full rebuild, a rebuild with nothing to do, make test
(with kernels forked from a preloaded process, as it runs, and with new ones).

Each notebook is executed on its own (one after another, into a scratch copy,
its figures into a scratch folder), as a student rerunning a chapter would, by
the executor ``make figures`` uses (``tools/execute.py``: a kernel started and
every cell run; until this release the timing went through ``jupyter nbconvert``,
whose command line alone takes 2.7 s more per notebook on this machine):
the classroom target is 30 s; then ``make study``'s and ``make calibration``'s scripts alone (into the
scratch folder). (Its prototypes may come from the cache of
``experiments.prototypes_for``, as they would for the student.) Then, in this tree, ``touch`` the library so
``make figures`` redoes everything (target 180 s, the verdicts issue's budget), ``make figures`` again
(nothing to do; target 3 s) and ``make test`` with .venv present (target
180 s). The full rebuild starts with no cached prototypes or synthetic performers, as a fresh clone.
Then ``make solutions`` (the worked solutions, which ``make figures`` leaves to it).
After the rebuild ``git status`` must be unchanged: the same seeds give
byte-identical data, notebooks and figures.

Writes ``bench/timings.md`` (the README's timings table) and
``bench/notebook_timings.md`` (the table of notebooks/README.md).
"""
import datetime
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
from vlmm import _io  # noqa: E402

CLASSROOM, FIGURES_BUDGET, NOOP_BUDGET, TEST_BUDGET = 30, 180, 3, 180
ENV = dict(os.environ, TQDM_DISABLE="1", MPLBACKEND="Agg", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1",
           VTK_DEFAULT_OPENGL_WINDOW="vtkEGLRenderWindow", PYTHONHASHSEED="0")
# `make bench` runs this script from a make at -j1 (one benchmark at a time); its MAKEFLAGS would make the
# `make figures` timed below run one job at a time as well, not as a user's `make figures` (-j as many as cores).
for _var in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL", "MAKEOVERRIDES"):
    ENV.pop(_var, None)


def timed(cmd, **kwargs):
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, **kwargs)
    seconds = time.perf_counter() - t0
    if proc.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return seconds


# A fixed one-core workload like the chapters' (prototypes fitted to the committed markers data, a VLMM, its
# Monte Carlo prediction error, and a Python loop), timed before and after the build timings: this machine's
# speed drifts (the same chapter took from 19 s to 34 s within an hour on 2026-12-17), so a reader can see how
# fast it was while the numbers below were taken.
REFERENCE = """
import time
from vlmm import PrototypeVLMM, predictor_error
from vlmm.study import datasets
ds = datasets.load("markers")
t0 = time.perf_counter()
model = PrototypeVLMM(n_prototypes=40, lam=1.0, window=5, max_memory=5, rng=0, n_init=1).fit(ds.train)
predictor_error(model, ds.test[:1], horizon=50, n_samples=5, every=6, rng=0, progress=False)
s = 0
for i in range(1_000_000):
    s += i * i
print(time.perf_counter() - t0)
"""


def speed_reference(python, env, repeats=3):
    """Median seconds of :data:`REFERENCE` over ``repeats`` fresh processes."""
    runs = sorted(float(subprocess.run([python, "-c", REFERENCE], capture_output=True, text=True, env=env,
                                       check=True).stdout) for _ in range(repeats))
    return runs[len(runs) // 2]


def git_status():
    return subprocess.run(["git", "status", "--porcelain"], cwd=ROOT, capture_output=True, text=True).stdout


def main():
    notebooks = sorted((ROOT / "notebooks").glob("[0-9][0-9]-*.ipynb"))
    solutions = sorted((ROOT / "notebooks" / "solutions").glob("*.ipynb"))
    python = str(ROOT / ".venv" / "bin" / "python")
    rows = []
    reference_before = speed_reference(python, ENV)
    print(f"speed reference: {reference_before:.2f} s", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(ENV, VLMM_FIGURES=str(Path(tmp) / "figures"))
        for nb in notebooks + solutions:
            t = timed([python, str(ROOT / "tools" / "execute.py"), "--output", tmp, str(nb)], env=env)
            rows.append((nb.relative_to(ROOT).as_posix(), t))
            print(f"{rows[-1][0]}: {t:.1f} s", flush=True)
        t_study = timed([python, "-m", "vlmm.study.claims", "--study"], env=env)
        print(f"python -m vlmm.study.claims --study: {t_study:.1f} s", flush=True)
        t_calibration = timed([python, "-m", "vlmm.study.calibration"], env=env)
        print(f"python -m vlmm.study.calibration: {t_calibration:.1f} s", flush=True)
    # The notebook table first, and into the READMEs, so that the `make test` below checks them in sync.
    today = datetime.date.today().isoformat()
    table = ["| notebook | run time alone (s) | under 30 s |", "|---|---|---|"]
    table += [f"| `{name}` | {t:.1f} | {'yes' if t < CLASSROOM else '**no**'} |" for name, t in rows]
    table += [f"| all, one after another | {sum(t for _, t in rows):.0f} | – |"]
    _io.write_text(HERE / "notebook_timings.md",
                   f"Measured on {today} by `make bench`: each notebook executed alone, top to bottom, on this "
                   f"project's 2-core machine (speed reference {reference_before:.2f} s: see bench/timings.md).\n\n" + "\n".join(table) + "\n")
    timed(["make", "--no-print-directory", "readme"], env=ENV)
    before = git_status()
    make = ["make", "--no-print-directory"]
    # As a fresh clone would: no prototypes or synthetic performers cached from earlier runs.
    import shutil
    shutil.rmtree(ROOT / ".cache" / "prototypes", ignore_errors=True)
    shutil.rmtree(ROOT / ".cache" / "synthetic", ignore_errors=True)
    for path in list((ROOT / "vlmm").rglob("*.py")):
        path.touch()
    t_full = timed(make + ["figures"], env=ENV)
    t_solutions = timed(make + ["solutions"], env=ENV)
    after = git_status()
    t_noop = timed(make + ["figures"], env=ENV)
    t_test = timed(make + ["test"], env=ENV)
    # The same with a new process for every notebook's kernel, for the saving of tools/kernel_fork.py.
    t_test_new = timed(make + ["test"], env=dict(ENV, VLMM_FORK_KERNELS="0"))
    changed = sorted(set(after.splitlines()) - set(before.splitlines()))
    reference_after = speed_reference(python, ENV)

    lines = [f"Measured on {today} on this project's 2-core machine by `make bench` "
             "(`bench/bench_build.py`); compare within one run.", "",
             "| command | what it does | time | target |", "|---|---|---|---|",
             f"| `touch vlmm/**/*.py && make figures` | regenerate every chapter, the study's verdicts and "
             f"every figure ({os.cpu_count()} jobs at a time; no cached prototypes or performers, as a fresh "
             f"clone) | {t_full:.0f} s | {FIGURES_BUDGET} s |",
             f"| then `make solutions` | re-run the worked solutions (no figures; `make` does both) "
             f"| {t_solutions:.0f} s | – |",
             f"| `make study` | the replicate study: every replicate of both conditions and the Monte Carlo "
             f"draws ({os.cpu_count()} processes; its own target, as the calibration sweep; `make figures` "
             f"makes the verdicts from its committed CSVs) | {t_study:.0f} s | – |",
             f"| `make calibration` | the calibration sweep ({os.cpu_count()} processes; its own target, not "
             f"part of `make figures`, which reads its committed CSVs) | {t_calibration:.0f} s | – |",
             f"| `make figures` again | nothing changed, nothing to do | {t_noop:.2f} s | {NOOP_BUDGET} s |",
             f"| `make test` | unit, property and doctest tests, strict nbval over every notebook and "
             f"solution, figure comparison (each notebook's kernel forked from a process that has imported "
             f"the third-party stack: `tools/kernel_fork.py`) | {t_test:.0f} s | {TEST_BUDGET} s |",
             f"| `VLMM_FORK_KERNELS=0 make test` | the same, each kernel a new process | {t_test_new:.0f} s "
             f"| – |",
             f"| speed reference | a fixed one-core workload like a chapter's (`bench/bench_build.py`), median of 3 runs, before the "
             f"chapters and after `make test`: how fast this machine was meanwhile (its speed drifts) "
             f"| {reference_before:.2f} s, {reference_after:.2f} s | – |", "",
             ("After the full `make figures`, `git status` was unchanged: every regenerated notebook, figure "
              "and CSV was byte-identical to the one in the tree." if not changed else
              "After the full `make figures`, these files differed from the tree: "
              + ", ".join(f"`{c[3:]}`" for c in changed) + "."), ""]
    _io.write_text(HERE / "timings.md", "\n".join(lines) + "\n")
    # And this table into the README too, so that the tree is left in sync (tests/test_readme.py).
    timed(["make", "--no-print-directory", "readme"], env=ENV)
    print("\n".join(lines + table))


if __name__ == "__main__":
    main()
