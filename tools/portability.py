"""Do the committed outputs hang on the CPU's floating-point kernels?

Another machine differs from this one in the kernels its CPU gets: OpenBLAS
picks a kernel per CPU (``OPENBLAS_CORETYPE``), numpy dispatches SIMD paths per
CPU (``NPY_DISABLE_CPU_FEATURES``), numba compiles for the host
(``NUMBA_CPU_NAME``), OpenCV dispatches per CPU (``OPENCV_CPU_DISABLE``),
glibc's libm picks FMA variants of exp, log, pow, sin and cos
(``GLIBC_TUNABLES``) and Mesa's llvmpipe, which renders pyvista's figures,
compiles for the CPU's vector width (``LP_NATIVE_VECTOR_WIDTH``). Each of those can be set to what another machine would
get, so one machine can imitate several.

``python tools/portability.py check`` (``make portability``; CI runs it after
``make test``) imitates another machine with all of them at once and checks
that replicate 0 of both data sets, the notebooks' shown numbers and every
regenerated figure and CSV are the committed ones.

``python tools/portability.py measure`` (``make portability-report``) rebuilds
everything (``make data`` and a full ``make figures``) under each imitation in
turn, says which committed files move and by how much, and writes
``bench/portability.md``. ``--tree`` measures another checkout (sharing this
one's ``.venv``), e.g. an older commit.
"""
import argparse
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTHON = ROOT / ".venv" / "bin" / "python"
#: The last commit before the study was made portable: ``fragility`` measures it too.
BEFORE = "a390ca7"

# Every dispatched OpenCV feature above SSE3 (names as cv2.getCPUFeaturesLine() spells them).
OPENCV_OFF = "AVX2,FMA3,AVX,FP16,SSE4.2,SSE4.1,POPCNT"
NUMPY_OFF = "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"  # numpy's baseline (x86-64-v2) only
LIBM_OFF = "glibc.cpu.hwcaps=-AVX2,-FMA"          # glibc's non-FMA exp, log, pow, sin, cos (glibc >= 2.33's names)


def blas_kernel():
    """The OpenBLAS kernel this machine gets (threadpoolctl), in a fresh process without imitation."""
    code = "import numpy, threadpoolctl; print(threadpoolctl.threadpool_info()[0].get('architecture', ''))"
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    return subprocess.run([str(PYTHON), "-c", code], capture_output=True, text=True, env=env).stdout.strip()


def imitations():
    """Name -> environment of each imitated difference, and "another machine": all of them at once.

    The OpenBLAS kernels are two that this machine does not pick itself and can run (Sandybridge needs AVX;
    Prescott, SSE3, runs on every x86-64 CPU).
    """
    host = blas_kernel().lower()
    flags = set(Path("/proc/cpuinfo").read_text().split()) if Path("/proc/cpuinfo").exists() else set()
    kernels = [k for k, needs in (("Sandybridge", "avx"), ("Prescott", "sse3"), ("Nehalem", "sse4_2"))
               if k.lower() != host and (needs in flags or needs == "sse3")][:2]
    out = {"this machine": {}}
    for k in kernels:
        out[f"OpenBLAS {k}"] = {"OPENBLAS_CORETYPE": k}
    out["numpy baseline SIMD"] = {"NPY_DISABLE_CPU_FEATURES": NUMPY_OFF}
    out["numba generic target"] = {"NUMBA_CPU_NAME": "generic"}
    out["OpenCV baseline SIMD"] = {"OPENCV_CPU_DISABLE": OPENCV_OFF}
    out["libm without FMA"] = {"GLIBC_TUNABLES": LIBM_OFF}
    out["Mesa llvmpipe 128-bit vectors"] = {"LP_NATIVE_VECTOR_WIDTH": "128"}   # pyvista's off-screen renderer
    out["another machine"] = {k: v for env in list(out.values())[2:] for k, v in env.items()}
    out["another machine"]["OPENBLAS_CORETYPE"] = kernels[0]
    return out


def environment(tree, extra, scratch):
    """The environment of a run in ``tree``: its own code first on the path, fresh caches, and ``extra``."""
    env = dict(os.environ)
    # The project's own pin (NPY_DISABLE_CPU_FEATURES, set by the Makefile) stays unless ``extra`` changes it.
    for k in ("OPENBLAS_CORETYPE", "NUMBA_CPU_NAME", "OPENCV_CPU_DISABLE", "GLIBC_TUNABLES", "LP_NATIVE_VECTOR_WIDTH",
              "VLMM_FIGURES", "VLMM_REGENERATED"):
        env.pop(k, None)
    cache = scratch / "cache"
    if not cache.exists():
        # The real recordings, copied so that nothing is fetched; no prototype cache, so nothing made
        # under another imitation is read back.
        shutil.copytree(ROOT / ".cache", cache, ignore=shutil.ignore_patterns("prototypes"))
    env.update(PYTHONPATH=str(tree), VLMM_CACHE=str(cache), NUMBA_CACHE_DIR=str(scratch / "numba"), **extra)
    return env


def run(cmd, tree, env, log):
    started = time.perf_counter()
    with open(log, "a") as f:
        f.write(f"$ {' '.join(map(str, cmd))}\n")
        f.flush()
        done = subprocess.run([str(c) for c in cmd], cwd=tree, env=env, stdout=f, stderr=subprocess.STDOUT)
    if done.returncode:
        raise SystemExit(f"{' '.join(map(str, cmd))} failed (rc {done.returncode}); see {log}")
    return time.perf_counter() - started


# ---- check ---------------------------------------------------------------------------------------------

CONFIRM = r"""
import json, os
import numpy, threadpoolctl, cv2, numba
from numpy._core._multiarray_umath import __cpu_features__ as features
print(json.dumps(dict(kernel=threadpoolctl.threadpool_info()[0].get("architecture", ""),
                      numpy_avx2=bool(features.get("X86_V3", features.get("AVX2"))), opencv_avx2=cv2.checkHardwareSupport(11),
                      numba_cpu=numba.config.CPU_NAME or "")))
"""


def confirm(env, extra):
    """Fail unless the imitation is in force in a fresh process: a setting the libraries ignore tests nothing."""
    seen = json.loads(subprocess.run([str(PYTHON), "-c", CONFIRM], env=env, capture_output=True, text=True,
                                     check=True).stdout)
    wrong = []
    if "OPENBLAS_CORETYPE" in extra and seen["kernel"].lower() != extra["OPENBLAS_CORETYPE"].lower():
        wrong.append(f"OpenBLAS runs {seen['kernel']}, not {extra['OPENBLAS_CORETYPE']}")
    if "NPY_DISABLE_CPU_FEATURES" in extra and seen["numpy_avx2"]:
        wrong.append("numpy still dispatches AVX2")
    if "OPENCV_CPU_DISABLE" in extra and seen["opencv_avx2"]:
        wrong.append("OpenCV still uses AVX2")
    if "NUMBA_CPU_NAME" in extra and seen["numba_cpu"] != extra["NUMBA_CPU_NAME"]:
        wrong.append(f"numba compiles for {seen['numba_cpu'] or 'the host'}")
    if wrong:
        raise SystemExit("the imitation is not in force: " + "; ".join(wrong))
    print("  in force:", ", ".join(f"{k} {v}" for k, v in seen.items()))

def check(scratch):
    """Imitate another machine; the committed numbers must come out."""
    env_of = imitations()
    extra = env_of["another machine"]
    print("portability check, imitating another machine:", " ".join(f"{k}={v!r}" for k, v in extra.items()))
    env = environment(ROOT, extra, scratch)
    confirm(env, extra)
    regen = scratch / "figures"
    regen.mkdir(parents=True, exist_ok=True)
    pytest = [PYTHON, "-m", "pytest", "-q", "-p", "no:cacheprovider"]
    steps = [
        ("replicate 0 of both data sets", pytest + ["tests/test_claims.py", "-k", "replicate_zero"], {}),
        ("every notebook and solution (strict nbval)",
         pytest + ["-n", str(os.cpu_count() or 2), "--dist", "loadscope", "--nbval", "--nbval-current-env",
                   "--nbval-sanitize-with", "notebooks/sanitize.cfg",
                   *sorted(map(str, (ROOT / "notebooks").glob("[0-9][0-9]-*.ipynb"))),
                   *sorted(map(str, (ROOT / "notebooks" / "solutions").glob("*.ipynb")))],
         {"VLMM_FIGURES": str(regen)}),
        ("regenerated figures and CSVs", pytest + ["tests/test_reproducible.py", "-k", "regenerated"],
         {"VLMM_REGENERATED": str(regen)}),
    ]
    for name, cmd, more in steps:
        print(f"  {name} ...", flush=True)
        done = subprocess.run([str(c) for c in cmd], cwd=ROOT, env={**env, **more})
        if done.returncode:
            raise SystemExit(f"portability check failed: {name} differs from the committed outputs when "
                             "imitating another machine (see above)")
    print("portability check passed: the committed numbers come out under another machine's kernels")


# ---- fragility -----------------------------------------------------------------------------------------

def study(tree, env, out, log, *extra):
    """The replicate study's calibrated condition alone (``python -m vlmm.study.claims --study-only``) in ``tree``."""
    run([PYTHON, "-m", "vlmm.study.claims", "--study-only", out, "--condition", "calibrated", *extra], tree, env, log)
    import pandas as pd
    return _calibrated(pd.read_csv(out))


def _calibrated(table):
    """The calibrated condition's rows, without the condition column (the fragility is measured there)."""
    if "condition" not in table:
        return table
    return table[table.condition == "calibrated"].drop(columns="condition").reset_index(drop=True)


def old_study(commit, env, scratch, log):
    """The replicate study of an older commit (before ``--study-only``): its own main, into a scratch folder."""
    import pandas as pd
    tree = scratch / f"tree-{commit}"
    if not tree.exists():
        subprocess.run(["git", "worktree", "add", "-q", "-f", "--detach", str(tree), commit], cwd=ROOT, check=True)
    figures = scratch / f"figures-{commit}-{len(list(scratch.glob(f'figures-{commit}-*')))}"
    figures.mkdir()
    run([PYTHON, "-m", "vlmm.study.claims"], tree, {**env, "PYTHONPATH": str(tree), "VLMM_FIGURES": str(figures)}, log)
    return pd.read_csv(figures / "replicates.csv")


# The pipeline's intermediate results for one replicate, in the order they are made (run in a tree). The
# first two are continuous (they differ in the last bits whenever anything does); the rest are choices.
STAGES = r"""
import hashlib, json, sys
import numpy as np
from vlmm.study import claims
try:
    from vlmm._ties import argmax as _argmax                      # the pipeline's own tie rule, where it has one
except ImportError:
    _argmax = np.argmax
choose = lambda posterior: _argmax(posterior, axis=1)
name, r = sys.argv[1], int(sys.argv[2])
level = claims.condition_variability(name, "calibrated") if hasattr(claims, "condition_variability") else 1.0
ds, protos = claims._data(name, r, level, *(["perturb"] if len(sys.argv) > 3 else []))
digest = lambda a: hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()[:16]
out = {"features": digest(np.vstack([protos.augment(s.C) for s in ds.train])),
       "prototypes": digest(protos.vectors_),
       "training tokens": digest(np.concatenate([protos.assign(protos.augment(s.C)) for s in ds.train])),
       "test tokens": digest(np.concatenate([protos.assign(protos.augment(s.C)) for s in ds.test]))}
for variant in paper.VARIANTS:
    m = claims.structured(variant, protos, dataset=name).fit(ds.train)
    out[f"{variant}: keys"] = [k.tolist() for k in m.keys_]
    out[f"{variant}: template clusters"] = {f"{i}-{j}": [x.tolist() for x in a.members]
                                            for (i, j), a in m.atomic_behaviours_.items()}
    out[f"{variant}: templates"] = {f"{i}-{j}": [t.tolist() for t in a.templates]
                                    for (i, j), a in m.atomic_behaviours_.items()}
    beliefs = [m.beliefs(s.C) for s in ds.test]
    out[f"{variant}: template positions ξ while predicting"] = digest(np.concatenate([b.position.ravel() for b in beliefs]))
    out[f"{variant}: template chosen while predicting"] = digest(np.concatenate([choose(b.posterior) for b in beliefs]))
print(json.dumps(out))
"""
CONTINUOUS = ("features", "prototypes")


def stages(tree, env, name, r, perturb=False):
    cmd = [str(PYTHON), "-c", STAGES, name, str(r)] + (["perturb"] if perturb else [])
    done = subprocess.run(cmd, cwd=tree, env={**env, "PYTHONPATH": str(tree)}, capture_output=True, text=True,
                          check=True)
    return json.loads(done.stdout)


def differences(a, b):
    """Where two runs of the pipeline part: the first stage that differs, and the first choice that does."""
    moved = [stage for stage in a if a[stage] != b[stage]]
    first = moved[0] if moved else "none"
    choice = next((stage for stage in moved if stage not in CONTINUOUS), None)
    detail = ""
    if choice is None:
        choice = "none"
        detail = "the fitted models and the choices while predicting are the same: the difference is in generating"
    elif choice.endswith("templates"):
        clusters = a[choice.replace("templates", "template clusters")]
        changed = [(ij, k) for ij in a[choice] for k, t in enumerate(a[choice][ij])
                   if t not in b[choice].get(ij, [])]
        sizes = sorted({len(clusters[ij][k]) for ij, k in changed})
        detail = (f"{len(changed)} template{'s' * (len(changed) != 1)} re-quantised differently, from clusters whose clustering is the same, "
                  f"of {' or '.join(map(str, sizes))} members")
    return first, choice, detail


def _moved_replicates(base, other):
    merged = base.merge(other, on=["dataset", "replicate", "statistic"], suffixes=("", "_other"))
    moved = ~((merged["value"] == merged["value_other"]) | (merged["value"].isna() & merged["value_other"].isna()))
    return merged.loc[moved, ["dataset", "replicate", "statistic"]].itertuples(index=False)


def movement(base, other):
    """Per statistic: the largest |change| over replicates and how many replicates changed at all."""
    merged = base.merge(other, on=["dataset", "replicate", "statistic"], suffixes=("", "_other"))
    merged["change"] = (merged["value_other"] - merged["value"]).abs()
    same = (merged["value"] == merged["value_other"]) | (merged["value"].isna() & merged["value_other"].isna())
    merged["moved"] = ~same
    g = merged.groupby(["dataset", "statistic"])
    return g["change"].max().fillna(0.0).to_frame("largest").assign(replicates=g["moved"].sum())


def fragility(scratch, before, keep_before=False):
    """``figures/fragility.csv``: how far each claim's statistic moves under rounding-level changes.

    Beside the spread over replicates of the calibrated condition (the
    variation that matters), each claim's statistic is re-computed for every
    replicate (a) under another machine's kernels, (b) with every
    configuration value one ulp up (``--perturb``), and (c) with the pipeline
    of commit ``before``, between this machine and another machine's kernels.
    ``keep_before`` keeps (c) from the committed files instead of re-running
    that commit's whole study twice: it measures the old pipeline, which no
    later change alters.
    """
    sys.path.insert(0, str(ROOT))
    import numpy as np
    import pandas as pd

    from vlmm import _io
    from vlmm.study import claims
    log = scratch / "fragility.log"
    committed = _calibrated(pd.read_csv(ROOT / "figures" / "replicates.csv"))
    old_table = pd.read_csv(ROOT / "figures" / "fragility.csv").set_index(["dataset", "statistic"])
    old_causes = pd.read_csv(ROOT / "figures" / "fragility_causes.csv")
    other = imitations()["another machine"]
    env = environment(ROOT, {}, scratch / "here")
    print("the study under another machine's kernels ...", flush=True)
    kernels = study(ROOT, environment(ROOT, other, scratch / "other"), scratch / "kernels.csv", log)
    print("the study with the data one ulp up ...", flush=True)
    ulp = study(ROOT, env, scratch / "ulp.csv", log, "--perturb")
    changes = [("now, the data one ulp up", lambda: ROOT, {}, {}, True, committed, ulp)]
    if not keep_before:
        print(f"the study of {before} here and under another machine's kernels ...", flush=True)
        old_here = old_study(before, environment(ROOT, {}, scratch / "old-here"), scratch, log)
        old_other = old_study(before, environment(ROOT, other, scratch / "old-other"), scratch, log)
        changes.insert(0, (f"{before}, another machine's kernels", lambda: scratch / f"tree-{before}", {}, other,
                           False, old_here, old_other))
    causes = [] if not keep_before else old_causes[old_causes.change.str.startswith(before)].to_dict("records")
    for label, tree_of, env_a, env_b, perturb, base, moved in changes:
        tree = tree_of()
        for name, r in sorted({(d, r) for d, r, _ in _moved_replicates(base, moved)}):
            print(f"  where {name} replicate {r} parts ({label}) ...", flush=True)
            a = stages(tree, environment(tree, env_a, scratch / "stages-a"), name, r)
            b = stages(tree, environment(tree, env_b, scratch / "stages-b"), name, r, perturb)
            first, choice, detail = differences(a, b)
            causes.append(dict(change=label, dataset=name, replicate=r, first_difference=first,
                               first_choice_that_differs=choice, detail=detail))
    _io.write_csv(ROOT / "figures" / "fragility_causes.csv", pd.DataFrame(causes, columns=[
        "change", "dataset", "replicate", "first_difference", "first_choice_that_differs", "detail"]))
    g = committed.groupby(["dataset", "statistic"])["value"]
    table = pd.concat([g.std(ddof=1).rename("replicate_sd"), g.min().rename("replicate_min"),
                       g.max().rename("replicate_max")], axis=1)
    pairs = [("kernels", committed, kernels), ("ulp", committed, ulp)]
    if not keep_before:
        pairs.append(("before_kernels", old_here, old_other))
    for name, base, moved in pairs:
        m = movement(base, moved)
        table[f"{name}_largest"] = m["largest"]
        table[f"{name}_replicates"] = m["replicates"]
    if keep_before:
        for column in ("before_kernels_largest", "before_kernels_replicates"):
            table[column] = old_table[column].reindex(table.index)
    # The claims' statistics only, in the order of claims.csv.
    order = {}
    for c in claims.claims():
        order.setdefault((c.dataset, f"{c.claim}/{c.variant}"), len(order))
    table = table[[k in order for k in table.index]]
    table = table.iloc[np.argsort([order[k] for k in table.index], kind="stable")].reset_index()
    table.insert(2, "commit_before", before)
    _io.write_csv(ROOT / "figures" / "fragility.csv", table.reset_index(drop=True))
    print("wrote figures/fragility.csv")


# ---- measure -------------------------------------------------------------------------------------------

OUTPUTS = ("figures", "notebooks", "synthetic_data", "README.md", "book")


def restore(tree):
    subprocess.run(["git", "checkout", "-q", "--", *OUTPUTS], cwd=tree, check=True)


def changed_files(tree):
    out = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", *OUTPUTS], cwd=tree,
                         capture_output=True, text=True, check=True).stdout
    return sorted(line[3:] for line in out.splitlines())


def committed(tree, path):
    return subprocess.run(["git", "show", f"HEAD:{path}"], cwd=tree, capture_output=True, check=True).stdout


def describe_csv(old, new):
    import numpy as np
    import pandas as pd
    a, b = pd.read_csv(io.BytesIO(old)), pd.read_csv(io.BytesIO(new))
    if a.shape != b.shape or list(a.columns) != list(b.columns):
        return dict(cells=None, text=f"shape {a.shape} -> {b.shape}")
    cells, worst, where, words = 0, 0.0, "", 0
    for col in a.columns:
        x, y = a[col], b[col]
        if pd.api.types.is_numeric_dtype(x) and pd.api.types.is_numeric_dtype(y):
            x, y = x.to_numpy(float), y.to_numpy(float)
            diff = ~((x == y) | (np.isnan(x) & np.isnan(y)))
            cells += int(diff.sum())
            if diff.any():
                rel = np.abs(x - y) / np.maximum(np.maximum(np.abs(x), np.abs(y)), 1e-300)
                rel[~diff] = 0
                i = int(np.nanargmax(rel))
                if rel[i] > worst:
                    worst, where = float(rel[i]), f"{col} {x[i]:.6g} -> {y[i]:.6g}"
        else:
            diff = x.astype(str).to_numpy() != y.astype(str).to_numpy()
            cells += int(diff.sum())
            words += int(diff.sum())
    return dict(cells=cells, worst=worst, where=where, text_cells=words)


def describe_notebook(old, new):
    a, b = json.loads(old), json.loads(new)

    def texts(nb):
        out = []
        for cell in nb["cells"]:
            if cell["cell_type"] != "code":
                continue
            t = []
            for o in cell.get("outputs", []):
                t.append(o.get("text", "") if "text" in o else o.get("data", {}).get("text/plain", ""))
            out.append("".join("".join(x) if isinstance(x, list) else x for x in t))
        return out
    ta, tb = texts(a), texts(b)
    moved = [(x, y) for x, y in zip(ta, tb) if x != y]
    example = ""
    if moved:
        x, y = moved[0]
        i = next((k for k, (p, q) in enumerate(zip(x, y)) if p != q), min(len(x), len(y)))
        lo = max(x.rfind("\n", 0, i) + 1, i - 40)
        example = f"{x[lo:i + 25].strip()!r} -> {y[lo:i + 25].strip()!r}"
    images = sum(json.dumps(p) != json.dumps(q) for p, q in zip(a["cells"], b["cells"])) - len(moved)
    return dict(cells=len(moved), images=images, where=example)


def describe_text(old, new):
    a, b = old.decode().splitlines(), new.decode().splitlines()
    return dict(lines=sum(x != y for x, y in zip(a, b)) + abs(len(a) - len(b)))


def describe(tree, path):
    old, new = committed(tree, path), (Path(tree) / path).read_bytes()
    if path.endswith(".csv"):
        return describe_csv(old, new)
    if path.endswith(".ipynb"):
        return describe_notebook(old, new)
    if path.endswith(".png"):
        from matplotlib.testing.compare import compare_images
        with tempfile.TemporaryDirectory() as d:
            (Path(d) / "old.png").write_bytes(old)
            (Path(d) / "new.png").write_bytes(new)
            result = compare_images(str(Path(d) / "old.png"), str(Path(d) / "new.png"), tol=0, in_decorator=True)
        return dict(rms=None if result is None else float(result["rms"]))
    if path.endswith(".md"):
        return describe_text(old, new)
    return dict(bytes=f"{len(old)} -> {len(new)} bytes")


def prepare(tree):
    """Let another checkout share this one's .venv: a link to it, and build files older than its stamp
    (so that make does not reinstall the package from that checkout), and the real recordings marked fetched."""
    if tree == ROOT:
        return
    venv = tree / ".venv"
    if not venv.exists():
        venv.symlink_to(ROOT / ".venv")
    stamp = (ROOT / ".venv" / ".installed").stat().st_mtime
    for name in ("requirements.txt", "pyproject.toml"):
        os.utime(tree / name, (stamp - 1, stamp - 1))
    (tree / ".cache").mkdir(exist_ok=True)
    (tree / ".cache" / ".fetched").touch()


def measure_one(tree, name, extra, scratch, log):
    env = environment(tree, extra, scratch)
    result = {"env": extra}
    try:
        restore(tree)
        # The synthetic data, generated anew (what `make data` writes on that machine).
        result["data_s"] = run([PYTHON, "-m", "vlmm.study.data", "--regenerate", "silhouette", "markers"], tree, env, log)
        result["data"] = {p: describe(tree, p) for p in changed_files(tree)}
        restore(tree)
        # Every figure from the committed data (what `make figures` does on a fresh clone there): -W makes
        # make take the library as changed without touching it.
        result["figures_s"] = run(["make", "--no-print-directory", "-W", "vlmm/__init__.py", "figures"], tree, env,
                                  log)
        result["figures"] = {p: describe(tree, p) for p in changed_files(tree)}
    finally:
        restore(tree)
    return result


def measure(tree, names, scratch, out):
    if changed_files(tree):
        raise SystemExit(f"{tree} has uncommitted changes to {', '.join(changed_files(tree))}: measuring rebuilds "
                         "and restores the committed outputs, so commit or stash them first")
    prepare(tree)
    env_of = imitations()
    names = names or list(env_of)
    log = scratch / "measure.log"
    results = {}
    for name in names:
        print(f"measuring under {name} ...", flush=True)
        results[name] = measure_one(tree, name, env_of[name], scratch / name.replace(" ", "-"), log)
        print(f"  {len(results[name]['data'])} data files and {len(results[name]['figures'])} outputs moved",
              flush=True)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=tree, capture_output=True,
                            text=True).stdout.strip()
    payload = dict(commit=commit, host_kernel=blas_kernel(), results=results)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(payload, indent=1) + "\n")
    out.write_text(report(payload))
    print(f"wrote {out} and {out.with_suffix('.json')}")


def report(payload):
    lines = [f"Committed outputs of {payload['commit']} rebuilt under each imitation "
             f"(`python tools/portability.py measure`; this machine's OpenBLAS kernel: {payload['host_kernel']}).",
             "", "| imitation | settings | synthetic data moved | outputs moved | largest change |",
             "|---|---|---|---|---|"]
    for name, r in payload["results"].items():
        settings = " ".join(f"`{k}={v}`" for k, v in r["env"].items()) or "(none)"
        worst = ""
        rows = [(p, d) for p, d in r["figures"].items() if d.get("worst")]
        if rows:
            p, d = max(rows, key=lambda x: x[1]["worst"])
            worst = f"{Path(p).name}: {d['where']} (rel. {d['worst']:.1e})"
        lines.append(f"| {name} | {settings} | {len(r['data'])} | {len(r['figures'])} | {worst} |")
    moved = {name: r for name, r in payload["results"].items() if r["data"] or r["figures"]}
    if not moved:
        return "\n".join(lines + ["", "Nothing moved under any imitation: every committed file came out byte for byte."]) + "\n"
    lines += ["", "Per imitation, every output that moved:", ""]
    for name, r in moved.items():
        lines.append(f"- **{name}**")
        for p, d in {**r["data"], **r["figures"]}.items():
            if "worst" in d:
                extra = f", {d['text_cells']} text" if d.get("text_cells") else ""
                what = f"{d['cells']} cells{extra}; largest rel. {d['worst']:.1e} ({d['where']})"
            elif "rms" in d:
                what = f"image RMS {d['rms']:.2f}" if d["rms"] is not None else "bytes only"
            elif p.endswith(".ipynb"):
                what = (f"{d['cells']} cells' text outputs; e.g. {d['where']}" if d["cells"] else
                        "pictures only, no text output")
            elif "lines" in d:
                what = f"{d['lines']} lines"
            else:
                what = d.get("text") or d.get("bytes", "")
            lines.append(f"  - `{p}`: {what}")
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("check", help="imitate another machine and compare with the committed outputs")
    f = sub.add_parser("fragility", help="how far each claim moves under rounding-level changes")
    f.add_argument("--before", default=BEFORE, help=f"the older commit to compare with (default {BEFORE})")
    f.add_argument("--keep-before", action="store_true",
                   help="keep the older commit's columns from the committed fragility files (they measure that "
                        "commit, which does not change) instead of re-running its study twice")
    m = sub.add_parser("measure", help="rebuild under each imitation and report what moved")
    m.add_argument("--tree", type=Path, default=ROOT, help="the checkout to measure (default: this one)")
    m.add_argument("--only", nargs="*", help="imitations to run (default: all)")
    m.add_argument("--out", type=Path, default=ROOT / "bench" / "portability.md")
    args = parser.parse_args(argv)
    scratch = ROOT / ".tmp" / "portability"
    shutil.rmtree(scratch, ignore_errors=True)
    subprocess.run(["git", "worktree", "prune"], cwd=ROOT)         # a killed run's trees, removed just now
    scratch.mkdir(parents=True)
    if args.command == "check":
        check(scratch)
    elif args.command == "fragility":
        try:
            fragility(scratch, args.before, args.keep_before)
        finally:
            for tree in scratch.glob("tree-*"):
                subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT)
    else:
        measure(args.tree.resolve(), args.only, scratch, args.out)


if __name__ == "__main__":
    sys.exit(main())
