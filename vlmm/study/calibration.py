"""How variable was the paper's performer? The synthetic performer calibrated on the paper's state counts.

The paper reports one training-side number we can match without its data:
how many states its prototype VLMMs have (N = 5 and 20, ε = 0.0001;
:data:`vlmm.study.paper.PROTOTYPE_STATES`). Our synthetic performer's variability
(tempo, amplitude, sway, pose noise, body proportions; 0 is identical
repetitions, 1 the first release's default) moves those counts a great
deal, so the level at which they match the paper's is the best stand-in for
the paper's performer by the paper's own numbers. The claims are then
judged there (the *calibrated condition*) and at the default (the *stress
test*), and the headline data of notebooks 01-06 are the calibrated
performer's.

The rule, declared in this module and pinned by a test
(``tests/test_calibration.py``) before the sweep it judges was run:

* **the counts**: the prototype VLMMs' state counts only, for both N, each
  the median over :data:`REPLICATES` replicates per level (replicate r has
  the replicate study's seeds r at every level, so the levels differ in
  variability only). The first release also matched M_k's counts (the
  structured model's key automaton); those barely move with variability
  (silhouette N = 6: 42 to 52.5 over the whole sweep) and sit above the
  paper's at every level, because we find 5 to 9 keys where the paper has 5,
  so they pulled the choice to the edge of the grid. That rule was amended
  after its results were seen; this module says so, and notebook 07 too.
* **two readings of "states"** (:data:`DEFINITIONS`): |Q|, the automaton's
  states (every substring of a PST context, :attr:`vlmm.VLMM.n_states_`), and
  the prediction suffix tree's nodes (:attr:`vlmm.VLMM.n_contexts_`). The
  paper's PFSA (Q, Σ, τ, γ, π) counts Q, so |Q| is :data:`PRIMARY`; the
  nodes' level is reported beside it.
* **the level**: f(v) = the mean over N of log(median count at v / the
  paper's count) is read on the sweep :data:`LEVELS`; the calibrated level
  is its first crossing of zero from v = 0 upward, linearly interpolated
  between the two levels either side, rounded to :data:`DIGITS` decimals
  (the data are generated at that rounded level). If f(0) > 0 (our counts
  exceed the paper's even for identical repetitions) or f stays below zero
  on the whole sweep, the level is *not bracketed*.
* **its interval**: the replicates are resampled with replacement within
  each level (:data:`BOOTSTRAP` draws from :data:`SEED`), the crossing found
  again in every draw, and the 2.5th and 97.5th percentiles of those levels
  taken (a draw not bracketed counts at the grid's end it falls off, so the
  interval then reaches that end; how many did is reported).
* **the logarithm's base**: ΔH of equation 5 is in nats here (the paper
  does not say; ε = 0.0001 in bits is ε = 0.0001 ln 2 in nats, a smaller
  threshold and bigger models). The sweep fits both (:data:`BASES`) and
  reports the level each gives; the nats level is the one used.

``make calibration`` runs the sweep (``python -m vlmm.study.calibration``) into
``figures/calibration.csv`` (every count) and
``figures/calibration_levels.csv`` (the levels and intervals), committed;
``make figures`` reads them and never reruns the sweep, and a test
recomputes two of its fits and fails when the committed table is stale.
"""
import math

import numpy as np

from ..behaviour import PrototypeVLMM
from . import experiments, paper
from .claims import replicate_seeds
from .data import datasets

#: Performer variability levels of the sweep (0: identical repetitions; 1: the first release's default).
LEVELS = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0)
#: Replicates per level (the replicate study's replicates 0 .. REPLICATES - 1).
REPLICATES = 5
#: The two readings of the paper's "states": automaton states |Q| and PST nodes.
DEFINITIONS = {"states": "n_states", "nodes": "n_contexts"}
PRIMARY = "states"
#: ε = 0.0001 read in nats (as :mod:`vlmm.vlmm` computes ΔH) and in bits (ε ln 2 in nats).
BASES = {"nats": 1.0, "bits": math.log(2.0)}
BASE = "nats"
#: Decimals of the calibrated level, the one the data are generated at.
DIGITS = 2
BOOTSTRAP = 2000
SEED = 2001
CONFIDENCE = 0.95
#: The files ``python -m vlmm.study.calibration`` writes into ``figures/``.
OUTPUTS = ("calibration.csv", "calibration_levels.csv")


def counts(name, r, variability):
    """State counts of replicate r's prototype VLMMs at one variability level (every N, definition and base).

    Returns
    -------
    list of dict
        ``dataset, variability, replicate, base, N, definition, count``.
    """
    data_seed, proto_seed, _, _ = replicate_seeds(name, r)
    ds = datasets.synthesise(name, data_seed, variability)
    protos = experiments.prototypes_for(ds, seed=proto_seed, n_init=1, cache=False)
    rows = []
    for base, factor in BASES.items():
        for N in paper.PROTOTYPE_STATES[name]:
            m = PrototypeVLMM(prototypes=protos, max_memory=N, epsilon=paper.EPSILON * factor).fit(ds.train)
            for definition, attribute in DEFINITIONS.items():
                rows.append(dict(dataset=name, variability=float(variability), replicate=int(r), base=base, N=int(N),
                                 definition=definition, count=int(getattr(m.vlmm_, f"{attribute}_"))))
    return rows


def _counts_job(args):
    return counts(*args)


def sweep(names=datasets.NAMES, levels=LEVELS, n_replicates=REPLICATES, n_jobs=None):
    """:func:`counts` for every data set, level and replicate, in ``n_jobs`` processes (default: every core).

    Returns
    -------
    pandas.DataFrame
        ``figures/calibration.csv``: one row per count, in a fixed order whatever ``n_jobs`` is.
    """
    import os
    from concurrent.futures import ProcessPoolExecutor

    import pandas as pd
    jobs = [(name, r, v) for name in names for v in levels for r in range(n_replicates)]
    n_jobs = os.cpu_count() if n_jobs is None else int(n_jobs)
    if n_jobs > 1:
        with ProcessPoolExecutor(min(n_jobs, len(jobs))) as pool:
            results = list(pool.map(_counts_job, jobs))
    else:
        results = [_counts_job(job) for job in jobs]
    return pd.DataFrame([row for rows in results for row in rows])


def _cube(table, name, definition, base):
    """The counts as an array (level, replicate, N), the levels and the paper's counts for those N."""
    t = table[(table.dataset == name) & (table.definition == definition) & (table.base == base)]
    levels = np.array(sorted(set(t.variability)), float)
    Ns = sorted(set(t.N))
    wide = t.pivot_table(index=["variability", "replicate"], columns="N", values="count").sort_index()
    reps = wide.index.get_level_values("replicate").nunique()
    cube = wide[Ns].to_numpy(float).reshape(levels.size, reps, len(Ns))
    return cube, levels, np.array([paper.PROTOTYPE_STATES[name][N] for N in Ns], float)


def crossing(levels, f):
    """First zero crossing of f (rows: draws) from the first level up, interpolated; -inf / +inf off the grid.

    >>> crossing([0.0, 0.5, 1.0], [[-1.0, 1.0, 3.0], [1.0, 2.0, 3.0], [-3.0, -2.0, -1.0]]).tolist()
    [0.25, -inf, inf]
    """
    levels = np.asarray(levels, float)
    f = np.atleast_2d(np.asarray(f, float))
    out = np.full(f.shape[0], np.inf)
    below = f[:, 0] > 0
    out[below] = -np.inf
    at_zero = f[:, 0] == 0
    out[at_zero] = levels[0]
    up = (f[:, :-1] < 0) & (f[:, 1:] >= 0)
    has = up.any(axis=1) & ~below & ~at_zero
    i = np.argmax(up, axis=1)[has]
    f0, f1 = f[has, i], f[has, i + 1]
    out[has] = levels[i] + (0.0 - f0) * (levels[i + 1] - levels[i]) / (f1 - f0)
    return out


def _distance(cube, paper_counts):
    """f(v) per level (last axis): the mean over N of log(median count / the paper's)."""
    return np.mean(np.log(np.median(cube, axis=-2) / paper_counts), axis=-1)


def levels(table, n_boot=BOOTSTRAP, seed=SEED, confidence=CONFIDENCE):
    """The calibrated level with its bootstrap interval, per data set, definition and base.

    Returns
    -------
    pandas.DataFrame
        ``figures/calibration_levels.csv``: ``dataset, definition, base,
        level`` (NaN when not bracketed), ``bracketed`` (``yes``, ``below``:
        our counts exceed the paper's even at 0, ``above``: they stay
        below it), ``low, high`` (the percentile interval of the bootstrap
        levels, censored at the grid's ends), ``n_censored`` (bootstrap draws
        off the grid) and ``used`` (the primary definition in nats: the
        level the data and the calibrated condition use, rounded to
        :data:`DIGITS` decimals in ``level_used``).
    """
    import pandas as pd
    rng = np.random.default_rng(seed)
    rows = []
    for name in dict.fromkeys(table.dataset):
        for definition in DEFINITIONS:
            for base in BASES:
                cube, grid, target = _cube(table, name, definition, base)
                point = float(crossing(grid, _distance(cube, target)[None])[0])
                reps = cube.shape[1]
                idx = rng.integers(0, reps, size=(n_boot, grid.size, reps))
                draws = np.take_along_axis(cube[None], idx[..., None], axis=2)
                boot = crossing(grid, _distance(draws, target))
                censored = int(np.sum(~np.isfinite(boot)))
                boot = np.clip(boot, grid[0], grid[-1])
                tail = 100 * (1 - confidence) / 2
                low, high = (float(x) for x in np.percentile(boot, [tail, 100 - tail]))
                used = definition == PRIMARY and base == BASE
                rows.append(dict(dataset=name, definition=definition, base=base,
                                 level=point if np.isfinite(point) else float("nan"),
                                 bracketed="yes" if np.isfinite(point) else "below" if point < 0 else "above",
                                 low=low, high=high, n_boot=int(n_boot), n_censored=censored,
                                 used="yes" if used else "no",
                                 level_used=round(float(np.clip(point, grid[0], grid[-1])), DIGITS) if used
                                 else float("nan")))
    return pd.DataFrame(rows)


def calibrated_levels(folder=None):
    """The level the data and the calibrated condition use, per data set, read from ``calibration_levels.csv``.

    >>> sorted(calibrated_levels())
    ['markers', 'silhouette']
    """
    from pathlib import Path

    import pandas as pd

    from .paths import COMMITTED_FIGURES
    path = Path(COMMITTED_FIGURES if folder is None else folder) / "calibration_levels.csv"
    if not path.exists():
        raise ValueError(f"{path} is missing: run `make calibration`")
    t = pd.read_csv(path)
    used = t[t.used == "yes"]
    return {r.dataset: float(r.level_used) for r in used.itertuples()}


def main(argv=None):
    """``python -m vlmm.study.calibration`` (``make calibration``): the sweep and the calibrated levels, into ``figures/``."""
    import argparse
    import time

    from .. import _io
    from .paths import FIGURES
    parser = argparse.ArgumentParser(description=main.__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=None)
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    table = sweep(n_jobs=args.jobs)
    _io.write_csv(FIGURES / "calibration.csv", table)
    result = levels(table)
    _io.write_csv(FIGURES / "calibration_levels.csv", result)
    print(result.to_string(index=False))
    print(f"calibration: {len(LEVELS)} levels x {REPLICATES} replicates of each data set "
          f"in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
