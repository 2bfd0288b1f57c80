"""The paper's claims as rules written down before the numbers, and the replicates that test them.

Each claim of the paper becomes a statistic computed on one run of the whole
pipeline (a *replicate*: a fresh synthetic performer, video or capture, fresh
prototypes, fresh Monte Carlo draws) and a rule for that statistic, fixed in
this module before any replicate was run:

* **better**: the ratio of mean E_T is below 1;
* **substantially better**: the ratio is at most 0.9;
* **consistently better**: E_T is lower at 90% or more of the horizons
  T = 1..H *and* the ratio is below 1;
* **correct progression** (Figure 9): 95% or more of generated movement
  changes follow the routine's grammar, *and* 95% or more of its judged
  triples of blocks come in the routine's order (:func:`vlmm.evaluation.order_fractions`);
  the statistic is the smaller of the two shares;
* **random order**: that statistic is at most 0.8, clearly short of 0.95.

Over R replicates a claim's value is the median of its statistic, its
interval the central 95% of the replicates (2.5th to 97.5th percentile),
and its verdict is ``holds`` when the rule holds in every replicate and the
interval lies on the rule's side of the threshold (for ratios: below 1; for
"substantially", the median too at most 0.9), ``fails`` when the rule holds
in none, and ``mixed`` otherwise.

Replicates are cheaper than the headline figures in one place only, the
Monte Carlo: 5 continuations from every third frame instead of 50 from
every frame. :func:`monte_carlo_spread` measures how much of the interval
that noise explains (well under 1% of its variance when this was set).
Prototypes use one k-means restart instead of five (their seed varies
between replicates anyway).
"""
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from . import evaluation, experiments, paper
from .behaviour import PrototypeVLMM
from .data import datasets
from .prediction import predictor_error
from .structured import StructuredModel

# --------------------------------------------------------------------- rules
RATIO_THRESHOLD = 1.0
SUBSTANTIAL = 0.9
CONSISTENT_SHARE = 0.9
PROGRESSION = 0.95
RANDOM = 0.8
INTERVAL = (2.5, 97.5)


@dataclass(frozen=True)
class Rule:
    """A claim's rule: ``text`` as quoted, a test of one replicate and of the interval over all."""
    name: str
    text: str

    def holds_in(self, value, ratio=None):
        """Does the rule hold in one replicate (``ratio``: the replicate's ratio, for "consistently")?"""
        return {"better": value < RATIO_THRESHOLD,
                "substantially better": value <= SUBSTANTIAL,
                "consistently better": value >= CONSISTENT_SHARE and (ratio is None or ratio < RATIO_THRESHOLD),
                "correct progression": value >= PROGRESSION,
                "random order": value <= RANDOM}[self.name]

    def interval_agrees(self, median, low, high):
        """Is the interval over replicates on the rule's side?"""
        return {"better": high < RATIO_THRESHOLD,
                "substantially better": median <= SUBSTANTIAL and high < RATIO_THRESHOLD,
                "consistently better": low >= CONSISTENT_SHARE,
                "correct progression": low >= PROGRESSION,
                "random order": high <= RANDOM}[self.name]


RULES = {r.name: r for r in (
    Rule("better", f"the ratio of mean E_T is below {RATIO_THRESHOLD:g}, and so is the upper end of its "
                   "95% interval"),
    Rule("substantially better", f"the ratio of mean E_T is at most {SUBSTANTIAL:g}, and the upper end of "
                                 f"its 95% interval below {RATIO_THRESHOLD:g}"),
    Rule("consistently better", f"lower E_T at {100 * CONSISTENT_SHARE:.0f}% or more of the horizons "
                                "T = 1..H, with the ratio of mean E_T below 1"),
    Rule("correct progression", f"{100 * PROGRESSION:.0f}% or more of generated movement changes follow the "
                                "routine's grammar, and of its triples of blocks come in the routine's order"),
    Rule("random order", f"the smaller of those two shares is at most {RANDOM:g}"),
)}


@dataclass(frozen=True)
class Claim:
    """One row of ``figures/claims.csv``: which statistic, judged by which rule."""
    claim: str
    dataset: str
    variant: str
    statistic: str
    rule: str
    quote: str


def claims():
    """Every claim tested, for both data sets (the Figure 9 N values are each data set's own)."""
    out = []
    for name in datasets.NAMES:
        s = experiments.SETTINGS[name]
        for N in s.prototype_N:
            out.append(Claim(f"fig4_vlmm{N}_vs_first_order", name, "paper", f"ratio of mean E_T, VLMM N = {N} "
                             "/ first order", "substantially better", paper.CLAIMS["fig4"]))
        for variant in VARIANTS:
            out.append(Claim("fig10_structured_vs_prototype", name, variant, "ratio of mean E_T, structured / "
                             "prototype VLMM N = 5", "better", paper.CLAIMS["fig10"]))
            out.append(Claim("fig10_share_of_horizons_better", name, variant, "share of T = 1..H with lower "
                             "E_T", "consistently better", paper.CLAIMS["fig10"]))
        for N in SYNTHESIS_N[name]:
            out.append(Claim(f"fig9_order_N{N}", name, "paper", "min(grammar, order) of synthetic routines",
                             "random order" if N == 1 else "correct progression", paper.CLAIMS["fig9"]))
    return out


# --------------------------------------------------------------- the pipeline
#: The structured-model variants. "paper" is Section 4 as written (with our
#: stated rules where the paper chose by inspection); "improved" changes, on
#: principle and before any replicate was run: keys from recurring pauses
#: (pause_merge fixed at 8 spacings, the best training key recall of 6, 8
#: and 10), M_k smoothed (no zero probability for an unseen key transition)
#: with N_k by cross-validation on the training key sequences, and the
#: softmin likelihood (τ fixed at one prototype spacing beforehand), since
#: equation 14 barely separates templates.
VARIANTS = {
    "paper": dict(),
    "improved": dict(keys="pauses", key_prior="smoothed", max_memory="auto", likelihood="softmin"),
}
#: M_k's memory in Figure 10 (the paper's) and the N values of Figure 9.
STRUCTURED_N = {"silhouette": 6, "markers": 4}
SYNTHESIS_N = {"silhouette": (1, 4, 8), "markers": (1, 2, 4)}
REPLICATE_SAMPLES = 5
REPLICATE_EVERY = 3
SYNTHESIS_SAMPLES = 20
#: Frames per synthetic routine for Figure 9: the paper's 700 at 25 fps (28 s); 26 s at 50 fps, one routine.
SYNTHESIS_FRAMES = {"silhouette": 700, "markers": 1300}
SEED = 20011


def structured(variant, prototypes, max_memory=None, dataset=None, **overrides):
    """A structured model of one variant on given prototypes (M_k's N: the paper's unless given).

    ``overrides`` change single settings (e.g. ``current_template="sample"``).
    """
    kw = dict(VARIANTS[variant], **overrides)
    if max_memory is not None:
        kw["max_memory"] = max_memory
    if "max_memory" not in kw:
        kw["max_memory"] = STRUCTURED_N[dataset]
    return StructuredModel(prototypes=prototypes, epsilon=paper.EPSILON, **kw)


def replicate_seeds(name, r):
    """Independent seeds of replicate r of a data set: (data, prototypes, Monte Carlo, synthesis)."""
    ss = np.random.SeedSequence([SEED, datasets.NAMES.index(name), r])
    return [int(s.generate_state(1)[0]) for s in ss.spawn(4)]


def replicate(name, r, variability=1.0, n_samples=REPLICATE_SAMPLES, every=REPLICATE_EVERY,
              n_synthesis=SYNTHESIS_SAMPLES, synthesis=True):
    """The whole pipeline once, from fresh data: every statistic the claims and the table use.

    Returns
    -------
    dict of str to float
        Ratios and shares (the claims' statistics, keyed ``claim/variant``)
        and the model sizes (state counts under the three definitions, keys).
    """
    data_seed, proto_seed, mc_seed, syn_seed = replicate_seeds(name, r)
    ds = datasets.synthesise(name, data_seed, variability)
    s = experiments.SETTINGS[name]
    protos = experiments.prototypes_for(ds, seed=proto_seed, n_init=1, cache=False)
    out = {}
    errors = {}

    def score(model):
        return predictor_error(model, ds.test, horizon=s.horizon, n_samples=n_samples, every=every,
                               rng=np.random.default_rng(mc_seed), progress=False)

    errors["first"] = score(PrototypeVLMM(prototypes=protos, max_memory=1, epsilon=0.0).fit(ds.train))
    for N in s.prototype_N:
        m = PrototypeVLMM(prototypes=protos, max_memory=N, epsilon=paper.EPSILON).fit(ds.train)
        errors[N] = score(m)
        out[f"fig4_vlmm{N}_vs_first_order/paper"] = errors[N].overall / errors["first"].overall
        for k in ("n_states", "n_contexts", "n_leaves"):
            out[f"prototype_N{N}_{k}"] = float(getattr(m.vlmm_, k))
    base = errors[5]
    paper_model = None
    for variant in VARIANTS:
        m = structured(variant, protos, dataset=name).fit(ds.train)
        paper_model = m if variant == "paper" else paper_model
        e = score(m)
        out[f"fig10_structured_vs_prototype/{variant}"] = e.overall / base.overall
        out[f"fig10_share_of_horizons_better/{variant}"] = float(np.mean(e.mean < base.mean))
        out[f"keys/{variant}"] = float(len(m.keys_))
        out[f"structured_N/{variant}"] = float(m.max_memory_)
    # Keys and templates do not depend on M_k's memory: one fit, M_k refitted per N.
    for N in experiments.SETTINGS[name].structured_N:
        out[f"structured_N{N}_n_states"] = float(paper_model.with_max_memory(N).key_model_.n_states)
    if synthesis:
        for N in SYNTHESIS_N[name]:
            m = paper_model.with_max_memory(N)
            order = evaluation.synthesis_order(m, ds.train, ds.routine["train"], n_samples=n_synthesis,
                                               n_frames=SYNTHESIS_FRAMES[name], seed=syn_seed)
            out[f"fig9_order_N{N}/paper"] = min(order["grammar"], order["order"])
            out[f"fig9_grammar_N{N}"] = order["grammar"]
            out[f"fig9_triples_in_order_N{N}"] = order["order"]
    return out


def _replicate_job(args):
    return args, replicate(*args[:2], **args[2])


def run(names=datasets.NAMES, n_replicates=10, n_jobs=None, **kwargs):
    """Replicates 0 .. n_replicates - 1 of each data set, in parallel processes.

    Returns
    -------
    pandas.DataFrame
        One row per (dataset, replicate, statistic): ``value``. The same
        whatever ``n_jobs`` is: every replicate has its own seeds.
    """
    import os

    import pandas as pd
    jobs = [(name, r, kwargs) for name in names for r in range(n_replicates)]
    n_jobs = os.cpu_count() if n_jobs is None else n_jobs
    if n_jobs > 1:
        with ProcessPoolExecutor(n_jobs) as pool:
            results = list(pool.map(_replicate_job, jobs))
    else:
        results = [_replicate_job(job) for job in jobs]
    rows = [dict(dataset=name, replicate=r, statistic=k, value=v)
            for (name, r, _), stats in results for k, v in stats.items()]
    return pd.DataFrame(rows)


def summarise(per_replicate):
    """``figures/claims.csv``: one row per claim, data set and variant, verdicts by :data:`RULES`.

    Columns: claim, dataset, variant, statistic, value (the median over
    replicates), ci_low, ci_high (the central 95% of them), n_replicates,
    n_holding (replicates in which the rule holds), verdict.
    """
    import pandas as pd
    table = per_replicate.pivot_table(index=["dataset", "replicate"], columns="statistic", values="value")
    rows = []
    for c in claims():
        key = f"{c.claim}/{c.variant}"
        if (c.dataset, key) not in {(d, k) for d in table.index.get_level_values(0) for k in table.columns}:
            continue
        values = table.loc[c.dataset, key].to_numpy()
        ratios = (table.loc[c.dataset, f"fig10_structured_vs_prototype/{c.variant}"].to_numpy()
                  if c.rule == "consistently better" else [None] * values.size)
        rule = RULES[c.rule]
        holding = sum(rule.holds_in(v, q) for v, q in zip(values, ratios))
        median = float(np.median(values))
        low, high = (float(x) for x in np.percentile(values, INTERVAL))
        if holding == values.size and rule.interval_agrees(median, low, high):
            verdict = "holds"
        elif holding == 0:
            verdict = "fails"
        else:
            verdict = "mixed"
        rows.append(dict(claim=c.claim, dataset=c.dataset, variant=c.variant, statistic=c.statistic,
                         value=median, ci_low=low, ci_high=high, n_replicates=int(values.size),
                         n_holding=int(holding), verdict=verdict))
    return pd.DataFrame(rows)


def monte_carlo_spread(name, r=0, n_repeats=5, n_samples=REPLICATE_SAMPLES, every=REPLICATE_EVERY):
    """How much of a replicate's Figure 10 ratio is Monte Carlo noise: one replicate, ``n_repeats`` draws.

    Returns
    -------
    dict
        ``ratios`` (paper variant, one per Monte Carlo seed) and their standard deviation.
    """
    data_seed, proto_seed, mc_seed, _ = replicate_seeds(name, r)
    ds = datasets.synthesise(name, data_seed)
    s = experiments.SETTINGS[name]
    protos = experiments.prototypes_for(ds, seed=proto_seed, n_init=1, cache=False)
    vlmm = PrototypeVLMM(prototypes=protos, max_memory=5, epsilon=paper.EPSILON).fit(ds.train)
    sm = structured("paper", protos, dataset=name).fit(ds.train)
    ratios = []
    for k in range(n_repeats):
        def score(model):
            return predictor_error(model, ds.test, horizon=s.horizon, n_samples=n_samples, every=every,
                                   rng=np.random.default_rng([mc_seed, k]), progress=False).overall
        ratios.append(score(sm) / score(vlmm))
    return dict(ratios=ratios, sd=float(np.std(ratios, ddof=1)))


#: The files ``python -m vlmm.claims`` writes into ``figures/`` (no notebook writes them).
OUTPUTS = ("claims.csv", "replicates.csv", "regularity.csv", "monte_carlo.csv")


def monte_carlo_table(per_replicate, names=datasets.NAMES):
    """:func:`monte_carlo_spread` of replicate 0 beside the spread over replicates, per data set.

    Returns
    -------
    pandas.DataFrame
        ``dataset, monte_carlo_sd, replicate_sd, share_of_variance_from_monte_carlo``
        for the paper's Figure 10 ratio.
    """
    import pandas as pd
    rows = []
    for name in names:
        mc = monte_carlo_spread(name)
        over = per_replicate[(per_replicate.dataset == name)
                             & (per_replicate.statistic == "fig10_structured_vs_prototype/paper")]["value"]
        rows.append(dict(dataset=name, monte_carlo_sd=mc["sd"], replicate_sd=float(over.std(ddof=1)),
                         share_of_variance_from_monte_carlo=mc["sd"] ** 2 / float(over.var(ddof=1))))
    return pd.DataFrame(rows)


# ------------------------------------------------------ the regularity control
#: How variable the synthetic performer is, relative to the default data (1).
LEVELS = (0.0, 0.25, 0.5, 0.75, 1.0)


def regularity(names=datasets.NAMES, levels=LEVELS, r=0, n_jobs=None, per_replicate=None, **kwargs):
    """The pipeline at each level of performer variability (replicate r's seeds at every level).

    ``per_replicate`` (:func:`run`'s table) supplies the default level (1)
    from replicate r instead of computing it again.

    Returns
    -------
    pandas.DataFrame
        One row per (dataset, variability, statistic): ``value``.
    """
    import os

    import pandas as pd
    reuse = per_replicate is not None and 1.0 in levels
    jobs = [(name, r, dict(kwargs, variability=v, synthesis=False)) for name in names for v in levels
            if not (reuse and v == 1.0)]
    n_jobs = os.cpu_count() if n_jobs is None else n_jobs
    if n_jobs > 1:
        with ProcessPoolExecutor(n_jobs) as pool:
            results = list(pool.map(_replicate_job, jobs))
    else:
        results = [_replicate_job(job) for job in jobs]
    table = pd.DataFrame([dict(dataset=name, variability=kw["variability"], statistic=k, value=v)
                          for (name, _, kw), stats in results for k, v in stats.items()])
    if reuse:
        default = per_replicate[(per_replicate.replicate == r) & per_replicate.dataset.isin(names)
                                & ~per_replicate.statistic.str.startswith("fig9")]
        table = pd.concat([table, default.drop(columns="replicate").assign(variability=1.0)])
        table = table.sort_values(["dataset", "variability"], kind="stable", key=lambda c: c.map(
            {n: i for i, n in enumerate(names)}) if c.name == "dataset" else c).reset_index(drop=True)
    return table


def calibrated_level(table):
    """The variability at which our state counts are nearest the paper's, per data set.

    The rule, fixed before the sweep: the paper reports automaton states for
    the prototype VLMM (N = 5, 20) and for M_k (its N values); the calibrated
    level minimises the mean |log(ours / paper)| over those counts. Only the
    training side decides; the claims are then read at that level as an
    out-of-sample check.

    Returns
    -------
    dict of str to float
    """
    out = {}
    for name, g in table.groupby("dataset"):
        pairs = [(f"prototype_N{N}_n_states", n) for N, n in paper.PROTOTYPE_STATES[name].items()]
        pairs += [(f"structured_N{N}_n_states", n) for N, n in paper.STRUCTURED_STATES[name].items()]
        wide = g.pivot_table(index="variability", columns="statistic", values="value")
        distance = sum(np.abs(np.log(wide[k] / n)) for k, n in pairs) / len(pairs)
        out[name] = float(distance.idxmin())
    return out


def main(argv=None):
    """``python -m vlmm.claims`` (run by ``make figures``): the replicate study and the regularity control.

    Writes ``claims.csv`` (the verdicts), ``replicates.csv`` (every statistic
    of every replicate), ``regularity.csv`` and ``monte_carlo.csv`` (the
    check of :func:`monte_carlo_spread`) into ``figures/``.
    """
    import argparse
    import time

    from . import _io
    from .paths import FIGURES
    parser = argparse.ArgumentParser(description=main.__doc__.splitlines()[0])
    parser.add_argument("--replicates", type=int, default=10)
    parser.add_argument("--jobs", type=int, default=None)
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    per_replicate = run(n_replicates=args.replicates, n_jobs=args.jobs)
    _io.write_csv(FIGURES / "replicates.csv", per_replicate)
    _io.write_csv(FIGURES / "claims.csv", summarise(per_replicate))
    _io.write_csv(FIGURES / "regularity.csv", regularity(n_jobs=args.jobs, per_replicate=per_replicate))
    _io.write_csv(FIGURES / "monte_carlo.csv", monte_carlo_table(per_replicate))
    print(f"claims: {args.replicates} replicates of each data set and the regularity control "
          f"in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
