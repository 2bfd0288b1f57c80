"""The paper's claims as rules pinned before the numbers they judge, and the replicates that test them.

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
  triples of blocks come in the routine's order (:func:`vlmm.study.evaluation.order_fractions`);
  the statistic is the smaller of the two shares. The changes out of the
  routine's final block are not judged (``grammar_in_routine``): the
  training sequences are never joined, so what follows their end is not the
  routine's to say, and a sample longer than one routine runs past it. This
  amends the first rule, which judged every change (its statistic is kept
  beside, ``fig9_order_all_changes_N*``); it was written after the first
  results were seen (most off-grammar changes came after the final block)
  and pinned before the study was re-run. Figure 9 is the paper's for the
  silhouettes only; the marker rows are ours, "beyond the paper";
* **random order**: that statistic is at most 0.8, clearly short of 0.95.

Over R replicates (:data:`REPLICATES`) the claims are judged as an
empirical study judges an effect over independent seeds (:meth:`Rule.judge`):

* a **ratio** (Figures 4 and 10) by its *typical effect*, the geometric mean
  of the replicates' ratios with a 95% t interval on the log ratios, beside
  Wilcoxon's signed-rank test: ``holds`` when the interval lies entirely on
  the claimed side of the threshold (below 1; for "substantially", at most
  0.9), ``fails`` when entirely on the other, ``inconclusive`` otherwise;
* a **share** (Figure 9's order, Figure 10's share of horizons) by the
  *share of replicates* in which its rule holds, with its 95%
  Clopper-Pearson interval: ``holds`` above one half (most performers),
  ``fails`` below, ``inconclusive`` across. These statistics are bimodal over
  replicates (a structured model either finds the routine's keys or does
  not), so a typical share would describe no performer.

How heterogeneous performers are is reported beside the verdict, not in it:
the share of replicates holding with its Clopper-Pearson interval for every
claim, and the statistic's median, min and max.

These rules amend the first release's, under which ``holds`` meant every
replicate on the rule's side (with 10 replicates, a claim true for 90% of
performers read "holds" 35% of the time) and anything between read "mixed".
They were written after an independent reading computed them on the first
study's replicates (the issue quotes those numbers), and pinned by a test
(``tests/test_claims.py``, a digest of their text and thresholds) before the
study was re-run with 20 replicates; the first release's verdict is kept
beside the new one (``verdict_unanimity``) for this release. The first
rules and the first study landed in one commit, so that those were written
first cannot be checked from the history.

Replicates are cheaper than the headline figures in one place only, the
Monte Carlo: 5 continuations from every third frame instead of 50 from
every frame. :func:`monte_carlo_table` measures, for every claim's
statistic, how much of the spread over replicates that noise explains
(``figures/monte_carlo.csv``). Prototypes use one k-means restart instead
of five (their seed varies between replicates anyway).
"""
import dataclasses
import functools
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from ..behaviour import PrototypeVLMM
from ..prediction import predictor_error
from ..structured import StructuredModel
from . import evaluation, experiments, paper
from .data import datasets
from .paper import DIAGNOSTIC_VARIANTS, STRUCTURED_N, SYNTHESIS_N, VARIANTS

# --------------------------------------------------------------------- rules
RATIO_THRESHOLD = 1.0
SUBSTANTIAL = 0.9
CONSISTENT_SHARE = 0.9
PROGRESSION = 0.95
RANDOM = 0.8
#: The confidence of every interval: of the typical effect, and of the share of replicates holding.
CONFIDENCE = 0.95
#: A share-of-replicates verdict holds when the interval of the share lies above this: most performers.
MAJORITY = 0.5
#: The percentiles of the first release's unanimity verdict (kept beside the new one for one release).
INTERVAL = (2.5, 97.5)


@dataclass(frozen=True)
class Rule:
    """A claim's rule: ``text`` as quoted; how one replicate is judged, and how the replicates together are.

    ``kind`` says how the replicates are judged together. ``"ratio"``: the
    typical effect, the geometric mean of the replicates' ratios with a 95%
    interval (t on the log ratios), against ``threshold``; the paired test is
    Wilcoxon's signed-rank test of the log ratios against log ``threshold``.
    ``"share"``: the share of replicates in which the rule holds, with its 95%
    Clopper-Pearson interval, against :data:`MAJORITY` (for statistics that
    are shares themselves, often bimodal over replicates: a typical share
    would describe no performer); the test is the exact binomial test.
    """
    name: str
    text: str
    kind: str
    threshold: float = float("nan")

    def holds_in(self, value, ratio=None):
        """Does the rule hold in one replicate (``ratio``: the replicate's ratio, for "consistently")?"""
        return {"better": value < RATIO_THRESHOLD,
                "substantially better": value <= SUBSTANTIAL,
                "consistently better": value >= CONSISTENT_SHARE and (ratio is None or ratio < RATIO_THRESHOLD),
                "correct progression": value >= PROGRESSION,
                "random order": value <= RANDOM}[self.name]

    def judge(self, low, high):
        """The verdict from an interval: ``holds`` entirely on the claimed side, ``fails`` entirely off it."""
        if self.kind == "share":
            return "holds" if low > MAJORITY else "fails" if high < MAJORITY else "inconclusive"
        if self.name == "better":
            return "holds" if high < self.threshold else "fails" if low >= self.threshold else "inconclusive"
        return "holds" if high <= self.threshold else "fails" if low > self.threshold else "inconclusive"

    def unanimity(self, values, holding):
        """The first release's verdict (every replicate holds and its percentiles agree): shown beside, not used."""
        median = float(np.median(values))
        low, high = (float(x) for x in np.percentile(values, INTERVAL))
        agrees = {"better": high < RATIO_THRESHOLD,
                  "substantially better": median <= SUBSTANTIAL and high < RATIO_THRESHOLD,
                  "consistently better": low >= CONSISTENT_SHARE,
                  "correct progression": low >= PROGRESSION,
                  "random order": high <= RANDOM}[self.name]
        return "holds" if holding == len(values) and agrees else "fails" if holding == 0 else "mixed"


RULES = {r.name: r for r in (
    Rule("better", f"the geometric mean over replicates of the ratio of mean E_T, with its 95% interval, is "
                   f"below {RATIO_THRESHOLD:g}", "ratio", RATIO_THRESHOLD),
    Rule("substantially better", f"the geometric mean over replicates of the ratio of mean E_T, with its 95% "
                                 f"interval, is at most {SUBSTANTIAL:g}", "ratio", SUBSTANTIAL),
    Rule("consistently better", f"in most replicates (the 95% interval of the share above {MAJORITY:g}) E_T is "
                                f"lower at {100 * CONSISTENT_SHARE:.0f}% or more of the horizons T = 1..H, "
                                "with that replicate's ratio of mean E_T below 1 (our reading of 'consistently')",
         "share"),
    Rule("correct progression", f"in most replicates (the 95% interval of the share above {MAJORITY:g}) "
                                f"{100 * PROGRESSION:.0f}% or more of generated movement changes follow the "
                                "routine's grammar (the changes out of the routine's final block not judged: the "
                                "training sequences end there), and of its triples of blocks come in the "
                                "routine's order",
         "share"),
    Rule("random order", f"in most replicates (the 95% interval of the share above {MAJORITY:g}) the smaller of "
                         f"those two shares is at most {RANDOM:g}", "share"),
)}


def typical_ratio(ratios, confidence=CONFIDENCE):
    """The geometric mean of ratios over replicates and its t interval (on the log ratios).

    Replicates are independent draws of a performer, and a ratio's logarithm
    is the natural scale for "x% better" (symmetric, additive); with 10 to 20
    replicates a t interval is the standard choice (a percentile bootstrap
    over so few values covers less than its nominal 95%).

    >>> [round(x, 4) for x in typical_ratio([0.8, 0.9, 1.0])]
    [0.8963, 0.6792, 1.1827]
    """
    from scipy.stats import t
    ratios = np.asarray(ratios, float)
    if ratios.size == 0 or not np.all(np.isfinite(ratios) & (ratios > 0)):
        raise ValueError(f"ratios must be positive and finite in every replicate, got {ratios.tolist()}")
    logs = np.log(ratios)
    mean, n = float(logs.mean()), logs.size
    half = float(t.ppf(0.5 + confidence / 2, n - 1) * logs.std(ddof=1) / np.sqrt(n)) if n > 1 else float("inf")
    return float(np.exp(mean)), float(np.exp(mean - half)), float(np.exp(mean + half))


def wilcoxon_p(ratios, threshold):
    """Two-sided p of Wilcoxon's signed-rank test of log(ratio / threshold) over replicates (paired: each
    replicate's two models saw the same data); 1 when every ratio equals the threshold."""
    from scipy.stats import wilcoxon
    d = np.log(np.asarray(ratios, float) / threshold)
    return 1.0 if not np.any(d) else float(wilcoxon(d).pvalue)


@dataclass(frozen=True)
class Claim:
    """One row of ``figures/claims.csv``: which statistic, judged by which rule."""
    claim: str
    dataset: str
    variant: str
    statistic: str
    rule: str
    quote: str
    #: "paper" for the paper's own claims; "beyond the paper" where we test a claim on data the paper does not
    #: show it for (Figure 9 is under "Data set 1"; for the markers the paper only shows Figure 6).
    scope: str = "paper"


def claims():
    """Every claim tested, for both data sets (the Figure 9 N values are each data set's own)."""
    out = []
    for name in datasets.NAMES:
        s = paper.SETTINGS[name]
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
                             "random order" if N == 1 else "correct progression", paper.CLAIMS["fig9"],
                             "paper" if name == "silhouette" else "beyond the paper"))
    return out


def horizon_bands(horizon):
    """The horizon bands of the Figure 10 diagnosis, as slices of T = 1..H: short (T <= 10), middle, long.

    >>> horizon_bands(70)
    {'T1-10': (0, 10), 'T11-35': (10, 35), 'T36-70': (35, 70)}
    """
    half = horizon // 2
    return {"T1-10": (0, 10), f"T11-{half}": (10, half), f"T{half + 1}-{horizon}": (half, horizon)}
#: Replicates of the study: enough that the share-of-replicates intervals can decide (8 of 10 holding
#: gives [0.44, 0.97]; 16 of 20 gives [0.56, 0.94]).
REPLICATES = 20
#: The study's two conditions (one performer variability each, :func:`condition_variability`): the performer
#: calibrated on the paper's state counts (:mod:`vlmm.study.calibration`; the headline data's), and the first
#: release's default performer, more variable, as a stress test with fewer replicates (the build's budget).
CONDITIONS = ("calibrated", "stress test")
CONDITION_REPLICATES = {"calibrated": REPLICATES, "stress test": 10}
REPLICATE_SAMPLES = 5
REPLICATE_EVERY = 3
SYNTHESIS_SAMPLES = 100
#: Frames per synthetic routine for Figure 9: the paper's 700 at 25 fps (28 s); 26 s at 50 fps, one routine.
SYNTHESIS_FRAMES = {"silhouette": 700, "markers": 1300}
SEED = 20011


def structured(variant, prototypes, max_memory=None, dataset=None, **overrides):
    """A structured model of one variant on given prototypes (M_k's N: the paper's unless given).

    ``overrides`` change single settings (e.g. ``current_template="sample"``).
    """
    kw = dict({**VARIANTS, **DIAGNOSTIC_VARIANTS}[variant], **overrides)
    if max_memory is not None:
        kw["max_memory"] = max_memory
    if "max_memory" not in kw:
        kw["max_memory"] = STRUCTURED_N[dataset]
    return StructuredModel(prototypes=prototypes, epsilon=paper.EPSILON, **kw)


def replicate_seeds(name, r, draw=None):
    """Independent seeds of replicate r of a data set: (data, prototypes, Monte Carlo, synthesis).

    ``draw`` k (for :func:`monte_carlo_table`) keeps the data and prototype
    seeds and gives the Monte Carlo and synthesis k-th fresh seeds.
    """
    ss = np.random.SeedSequence([SEED, datasets.NAMES.index(name), r])
    seeds = [int(s.generate_state(1)[0]) for s in ss.spawn(4)]
    if draw is not None:
        seeds[2:] = [int(np.random.SeedSequence([s, draw]).generate_state(1)[0]) for s in seeds[2:]]
    return seeds


def condition_variability(name, condition):
    """The performer variability of a condition: the calibrated level, or the first release's default (1)."""
    if condition not in CONDITIONS:
        raise ValueError(f"condition must be one of {CONDITIONS}, got {condition!r}")
    return datasets.calibrated_variability(name) if condition == "calibrated" else datasets.STRESS_VARIABILITY


def replicate(name, r, variability, n_samples=REPLICATE_SAMPLES, every=REPLICATE_EVERY,
              n_synthesis=SYNTHESIS_SAMPLES, synthesis=True, draw=None, perturb=False):
    """The whole pipeline once, from fresh data: every statistic the claims and the table use.

    ``draw`` redraws only the Monte Carlo and the synthetic routines (see
    :func:`replicate_seeds`). ``perturb`` moves every configuration value of
    the data by one unit in the last place (float64), a change at the level
    of rounding: how far a statistic then moves says how near its discrete
    decisions sit to a knife edge (``tools/portability.py fragility``).

    Returns
    -------
    dict of str to float
        Ratios and shares (the claims' statistics, keyed ``claim/variant``),
        the model sizes (state counts under the three definitions, keys) and
        the Figure 9 diagnosis (grammar, triples in order, restarts, jumps).
    """
    _, _, mc_seed, syn_seed = replicate_seeds(name, r, draw)
    ds, protos = _data(name, r, variability, perturb)
    s = paper.SETTINGS[name]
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
            out[f"prototype_N{N}_{k}"] = float(getattr(m.vlmm_, f"{k}_"))
    base = errors[5]
    paper_model = None
    bands = horizon_bands(s.horizon)
    for variant in (*VARIANTS, "softmin only"):
        m = structured(variant, protos, dataset=name).fit(ds.train)
        paper_model = m if variant == "paper" else paper_model
        e = score(m)
        for band, (lo, hi) in bands.items():
            out[f"fig10_band_ratio_{band}/{variant}"] = float(e.mean[lo:hi].mean() / base.mean[lo:hi].mean())
        if variant == "softmin only":
            out["fig10_structured_vs_prototype_softmin_only"] = e.overall / base.overall
            continue
        out[f"fig10_structured_vs_prototype/{variant}"] = e.overall / base.overall
        out[f"fig10_share_of_horizons_better/{variant}"] = float(np.mean(e.mean < base.mean))
        out[f"keys/{variant}"] = float(len(m.keys_))
        out[f"structured_N/{variant}"] = float(m.max_memory_)
        # Why (the diagnosis of Figure 10, on every replicate): M_k's probability of the true next key, whether
        # the template chosen leads to it, θ's fallback, and the error if the next key were told (an oracle).
        d = evaluation.structured_diagnosis(m, ds.test)
        out[f"fig10_next_key_zero/{variant}"] = d["share_true_next_key_zero"]
        out[f"fig10_template_right/{variant}"] = d["share_argmax_right"]
        out[f"fig10_fallback_frames/{variant}"] = float(d["fallback"])
        oracle = evaluation.oracle_prediction_error(m, ds.test, horizon=s.horizon, n_samples=n_samples, every=every,
                                                    rng=np.random.default_rng(mc_seed))
        out[f"fig10_oracle_ratio/{variant}"] = oracle.overall / base.overall
    # Keys and templates do not depend on M_k's memory: one fit, M_k refitted per N.
    for N in paper.SETTINGS[name].structured_N:
        out[f"structured_N{N}_n_states"] = float(paper_model.with_max_memory(N).key_model_.n_states_)
    if synthesis:
        for N in SYNTHESIS_N[name]:
            m = paper_model.with_max_memory(N)
            order = evaluation.synthesis_order(m, ds.train, ds.routine["train"], n_samples=n_synthesis,
                                               n_frames=SYNTHESIS_FRAMES[name], seed=syn_seed)
            out[f"fig9_order_N{N}/paper"] = min(order["grammar_in_routine"], order["order"])
            out[f"fig9_order_all_changes_N{N}"] = min(order["grammar"], order["order"])
            out[f"fig9_grammar_in_routine_N{N}"] = order["grammar_in_routine"]
            out[f"fig9_after_end_share_N{N}"] = order["n_after_end"] / max(order["n_changes"], 1)
            literal = evaluation.synthesis_order(m, ds.train, ds.routine["train"], n_samples=n_synthesis,
                                                 n_frames=SYNTHESIS_FRAMES[name], seed=syn_seed,
                                                 start="training starts")
            out[f"fig9_order_training_starts_N{N}"] = min(literal["grammar_in_routine"], literal["order"])
            out[f"fig9_grammar_N{N}"] = order["grammar"]
            out[f"fig9_triples_in_order_N{N}"] = order["order"]
            out[f"fig9_restart_share_of_errors_N{N}"] = order["restarts"]
            out[f"fig9_grammar_with_restarts_N{N}"] = order["grammar_with_restarts"]
            out[f"fig9_jumps_N{N}"] = float(order["n_jumps"])
    return out


@functools.lru_cache(maxsize=2)
def _data(name, r, variability, perturb=False):
    """Replicate r's data and prototypes (kept for the Monte Carlo draws of the same replicate)."""
    data_seed, proto_seed, _, _ = replicate_seeds(name, r)
    ds = datasets.synthesise(name, data_seed, variability)
    if perturb:
        def nudged(seqs):
            return [dataclasses.replace(q, C=np.nextafter(np.asarray(q.C, float), np.inf)) for q in seqs]
        ds = dataclasses.replace(ds, train=nudged(ds.train), test=nudged(ds.test))
    return ds, experiments.prototypes_for(ds, seed=proto_seed, n_init=1, cache=False)


def _replicate_job(args):
    return args, replicate(*args[:2], **args[2])


def _replicate_group(group):
    """The jobs of one group in turn, in one process, so that they share :func:`_data`'s cached data."""
    return [_replicate_job(job) for job in group]


def _data_key(job):
    name, r, kwargs = job
    return name, r, kwargs.get("variability", 1.0), kwargs.get("perturb", False)


def run(names=datasets.NAMES, n_replicates=None, n_jobs=None, done=None, conditions=CONDITIONS, **kwargs):
    """Replicates 0 .. n - 1 of each data set in each condition, in parallel processes.

    ``n_replicates`` (default :data:`CONDITION_REPLICATES`, per condition) is
    an int for every condition alike, or a dict by condition.

    Returns
    -------
    pandas.DataFrame
        One row per (condition, dataset, replicate, statistic): ``value``.
        The same whatever ``n_jobs`` is: every replicate has its own seeds
        (replicate r has the same seeds in both conditions, which differ in
        the performer's variability only).
    """
    import pandas as pd
    jobs = _study_jobs(names, n_replicates, conditions, **kwargs)
    results = _run_jobs([job for _, job in jobs], n_jobs, done)
    rows = [dict(condition=condition, dataset=name, replicate=r, statistic=k, value=v)
            for (condition, _), ((name, r, _), stats) in zip(jobs, results) for k, v in stats.items()]
    return pd.DataFrame(rows)


def _study_jobs(names, n_replicates=None, conditions=CONDITIONS, **kwargs):
    """(condition, job) for every replicate of the study."""
    n = CONDITION_REPLICATES if n_replicates is None else n_replicates
    n = n if isinstance(n, dict) else {c: int(n) for c in conditions}
    return [(c, (name, r, dict(kwargs, variability=condition_variability(name, c))))
            for c in conditions for name in names for r in range(n[c])]


def _job_key(job):
    name, r, kwargs = job
    return name, r, tuple(sorted(kwargs.items()))


def _run_jobs(jobs, n_jobs, done=None):
    """(job, :func:`replicate` of it) for each job (name, r, kwargs), in ``n_jobs`` processes (default: all cores).

    ``done`` maps :func:`_job_key` to results already computed (``main``
    runs every job of the study, the regularity control and the Monte Carlo
    check in one pool, so no core idles between them).
    """
    import os
    done = {} if done is None else done
    todo = [job for job in jobs if _job_key(job) not in done]
    n_jobs = os.cpu_count() if n_jobs is None else n_jobs
    # Jobs on the same data (a replicate and its Monte Carlo draws) go to one process together, so the data
    # are synthesised and the prototypes fitted once; the largest groups first, so that no core idles at the end.
    groups = {}
    for job in todo:
        groups.setdefault(_data_key(job), []).append(job)
    groups = sorted(groups.values(), key=len, reverse=True)
    if n_jobs > 1 and len(groups) > 1:
        with ProcessPoolExecutor(min(n_jobs, len(groups))) as pool:
            fresh = [result for group in pool.map(_replicate_group, groups) for result in group]
    else:
        fresh = [result for group in groups for result in _replicate_group(group)]
    done = {**done, **{_job_key(job): stats for job, stats in fresh}}
    return [(job, done[_job_key(job)]) for job in jobs]


#: The columns of ``figures/claims.csv``.
COLUMNS = ("condition", "claim", "scope", "dataset", "variant", "statistic", "judged_by", "value", "ci_low", "ci_high", "test", "p_value",
           "median", "min", "max", "n_replicates", "n_holding", "holding_low", "holding_high", "verdict",
           "verdict_unanimity")


def summarise(per_replicate):
    """``figures/claims.csv``: one row per condition, claim, data set and variant, verdicts by :data:`RULES`.

    Columns (:data:`COLUMNS`): the condition (:data:`CONDITIONS`), what is judged (``judged_by``: ``typical
    effect`` for ratios, ``share of replicates`` for shares) and its value
    with a 95% interval (``ci_low``, ``ci_high``: the t interval of the
    geometric mean, or the Clopper-Pearson interval of the share holding), the
    paired test and its p; the statistic's median, min and max over the
    replicates; n_replicates, n_holding (replicates in which the rule holds)
    and its Clopper-Pearson interval; the verdict (:meth:`Rule.judge`); and
    the first release's unanimity verdict beside it (:meth:`Rule.unanimity`).
    """
    import pandas as pd
    rows = []
    if "condition" not in per_replicate:
        per_replicate = per_replicate.assign(condition=CONDITIONS[0])
    for condition in [c for c in CONDITIONS if c in set(per_replicate.condition)]:
        part = per_replicate[per_replicate.condition == condition]
        rows += _summarise(part.pivot_table(index=["dataset", "replicate"], columns="statistic", values="value"),
                           condition)
    return pd.DataFrame(rows, columns=list(COLUMNS))


def _summarise(table, condition):
    from scipy.stats import binomtest
    rows = []
    for c in claims():
        key = f"{c.claim}/{c.variant}"
        if (c.dataset, key) not in {(d, k) for d in table.index.get_level_values(0) for k in table.columns}:
            continue
        values = table.loc[c.dataset, key].to_numpy()
        ratios = (table.loc[c.dataset, f"fig10_structured_vs_prototype/{c.variant}"].to_numpy()
                  if c.rule == "consistently better" else [None] * values.size)
        rule = RULES[c.rule]
        holding = int(sum(rule.holds_in(v, q) for v, q in zip(values, ratios)))
        holding_low, holding_high = holding_interval(holding, values.size)
        if rule.kind == "ratio":
            judged, (value, low, high) = "typical effect", typical_ratio(values)
            test, p = "Wilcoxon signed-rank", wilcoxon_p(values, rule.threshold)
        else:
            judged, value, low, high = "share of replicates", holding / values.size, holding_low, holding_high
            test, p = "binomial", float(binomtest(holding, values.size, MAJORITY).pvalue)
        rows.append(dict(condition=condition, claim=c.claim, scope=c.scope, dataset=c.dataset, variant=c.variant,
                         statistic=c.statistic,
                         judged_by=judged, value=value, ci_low=low, ci_high=high, test=test, p_value=p,
                         median=float(np.median(values)), min=float(values.min()), max=float(values.max()),
                         n_replicates=int(values.size), n_holding=holding, holding_low=holding_low,
                         holding_high=holding_high, verdict=rule.judge(low, high),
                         verdict_unanimity=rule.unanimity(values, holding)))
    return rows


def holding_interval(n_holding, n_replicates, confidence=CONFIDENCE):
    """95% Clopper-Pearson interval of the probability that a rule holds on a fresh replicate.

    >>> [round(x, 3) for x in holding_interval(10, 10)]
    [0.692, 1.0]
    """
    from scipy.stats import binomtest
    ci = binomtest(int(n_holding), int(n_replicates)).proportion_ci(confidence, method="exact")
    return float(ci.low), float(ci.high)


#: Fresh Monte Carlo draws of one replicate in :func:`monte_carlo_table`.
MONTE_CARLO_DRAWS = 5
#: The files ``python -m vlmm.study.claims`` writes into ``figures/`` (no notebook writes them).
OUTPUTS = ("claims.csv", "replicates.csv", "monte_carlo.csv")


def _monte_carlo_jobs(names, r, n_draws):
    return [(name, r, dict(draw=k, variability=condition_variability(name, "calibrated")))
            for name in names for k in range(n_draws)]


def monte_carlo_draws(names=datasets.NAMES, r=0, n_draws=MONTE_CARLO_DRAWS, n_jobs=None, done=None):
    """Replicate ``r`` of the calibrated condition re-run ``n_draws`` times with the same data and prototypes
    and fresh Monte Carlo and synthesis draws (``draw`` of :func:`replicate`).

    Returns
    -------
    pandas.DataFrame
        ``dataset, draw, statistic, value``, one row per draw and statistic
        (``figures/monte_carlo_draws.csv``, written by ``make robustness``).
    """
    import pandas as pd
    results = _run_jobs(_monte_carlo_jobs(names, r, n_draws), n_jobs, done)
    return pd.DataFrame([dict(dataset=name, draw=kw["draw"], statistic=k, value=v)
                         for (name, _, kw), stats in results for k, v in stats.items()])


def monte_carlo_table(per_replicate, draws):
    """How much of each claim's spread over replicates is Monte Carlo noise (the calibrated condition).

    The standard deviation of each claim's statistic over the fresh draws of
    one replicate (:func:`monte_carlo_draws`) is set beside its standard
    deviation over the replicates.

    Returns
    -------
    pandas.DataFrame
        ``dataset, statistic, monte_carlo_sd, replicate_sd,
        share_of_variance_from_monte_carlo`` (NaN where the replicates do
        not vary), one row per claim's statistic of the data sets drawn.
    """
    import pandas as pd
    names = set(draws.dataset)
    rows = []
    for c in claims():
        key = f"{c.claim}/{c.variant}"
        if c.dataset not in names or any(row["dataset"] == c.dataset and row["statistic"] == key for row in rows):
            continue
        mc = draws[(draws.dataset == c.dataset) & (draws.statistic == key)]["value"].std(ddof=1)
        over = per_replicate[(per_replicate.condition == "calibrated") & (per_replicate.dataset == c.dataset)
                             & (per_replicate.statistic == key)]["value"]
        var = float(over.var(ddof=1))
        rows.append(dict(dataset=c.dataset, statistic=key, monte_carlo_sd=float(mc), replicate_sd=float(np.sqrt(var)),
                         share_of_variance_from_monte_carlo=float(mc) ** 2 / var if var > 0 else float("nan")))
    return pd.DataFrame(rows)


#: What ``make robustness`` (``python -m vlmm.study.claims --robustness``) writes into ``figures/``, and
#: ``make figures`` reads from the committed ones: the stress test's replicates and the Monte Carlo draws.
ROBUSTNESS = ("stress_test_replicates.csv", "monte_carlo_draws.csv")
#: What ``make study`` (``python -m vlmm.study.claims --study``) writes into ``figures/``: every replicate of the
#: study, the calibrated condition's beside the stress test's and the Monte Carlo draws (:data:`ROBUSTNESS`),
#: at every bit; ``make figures`` makes the verdicts and tables (:data:`OUTPUTS`) from the committed ones.
STUDY = ("calibrated_replicates.csv", *ROBUSTNESS)


def read_study(folder=None):
    """The committed replicates of both conditions and the Monte Carlo draws (:data:`STUDY`), with a clear
    error naming the target to run when one is missing."""
    import pandas as pd
    from . import paths
    folder = paths.COMMITTED_FIGURES if folder is None else folder
    out = []
    for name in STUDY:
        path = folder / name
        if not path.exists():
            raise ValueError(f"{path} is missing: run `make {'robustness' if name in ROBUSTNESS else 'study'}`")
        out.append(pd.read_csv(path))
    return tuple(out)


def main(argv=None):
    """``python -m vlmm.study.claims`` (run by ``make figures``): the verdicts of the replicate study.

    Reads the committed replicates of both conditions and the Monte Carlo
    draws (:data:`STUDY`) and writes ``claims.csv`` (the verdicts),
    ``replicates.csv`` (every statistic of every replicate, both conditions,
    as shown) and ``monte_carlo.csv`` (the check of :func:`monte_carlo_table`)
    into ``figures/``. ``--study`` (``make study``, about two minutes on two
    cores) runs the replicates themselves and writes the committed files, and
    ``--robustness`` (``make robustness``) the stress test's and the draws
    only: they are apart from ``make figures``, as the calibration sweep is
    (``make calibration``), for the build's time budget. ``make test`` re-runs
    replicate 0 of each condition and data set and a Monte Carlo draw and
    fails, naming the target, when a committed value is stale
    (``tests/test_claims.py``).
    """
    import argparse
    import time
    from pathlib import Path

    import pandas as pd

    from .. import _io
    from . import paths
    parser = argparse.ArgumentParser(description=main.__doc__.splitlines()[0])
    parser.add_argument("--replicates", type=int, default=None,
                        help=f"replicates per condition (default {CONDITION_REPLICATES})")
    parser.add_argument("--jobs", type=int, default=None)
    parser.add_argument("--study", action="store_true",
                        help=f"run every replicate and the Monte Carlo draws, into {', '.join(STUDY)}")
    parser.add_argument("--robustness", action="store_true",
                        help=f"the stress test and the Monte Carlo draws only, into {' and '.join(ROBUSTNESS)}")
    parser.add_argument("--study-only", metavar="CSV", type=Path,
                        help="run the replicates only and write their table to CSV (tools/portability.py)")
    parser.add_argument("--perturb", action="store_true", help="with --study-only: every value one ulp up")
    parser.add_argument("--condition", choices=CONDITIONS, action="append",
                        help="with --study-only: this condition only (repeatable; default both)")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    names = datasets.NAMES
    if args.study_only:
        _io.write_csv(args.study_only, run(n_replicates=args.replicates, n_jobs=args.jobs, perturb=args.perturb,
                                           conditions=tuple(args.condition or CONDITIONS)))
        return 0
    if args.study or args.robustness:
        conditions = CONDITIONS if args.study else ("stress test",)
        jobs = [job for _, job in _study_jobs(names, args.replicates, conditions)] + _monte_carlo_jobs(
            names, 0, MONTE_CARLO_DRAWS)
        done = {_job_key(job): stats for job, stats in _run_jobs(jobs, args.jobs)}
        # Every bit (read back exactly), so that the verdicts and the Monte Carlo table made from them are
        # the ones made from the values in memory.
        tables = {condition: run(n_replicates=args.replicates, done=done, conditions=(condition,))
                  for condition in conditions}
        if args.study:
            _io.write_csv(paths.FIGURES / STUDY[0], tables["calibrated"], float_format="%.17g")
        _io.write_csv(paths.FIGURES / ROBUSTNESS[0], tables["stress test"], float_format="%.17g")
        _io.write_csv(paths.FIGURES / ROBUSTNESS[1], monte_carlo_draws(done=done), float_format="%.17g")
        n = {condition: table.replicate.nunique() for condition, table in tables.items()}
        print(f"{'study' if args.study else 'robustness'}: replicates of each data set {n} and "
              f"{MONTE_CARLO_DRAWS} Monte Carlo draws in {time.perf_counter() - t0:.0f} s")
        return 0
    calibrated, stress, draws = read_study()
    per_replicate = pd.concat([calibrated, stress], ignore_index=True)
    _io.write_csv(paths.FIGURES / "replicates.csv", per_replicate)
    _io.write_csv(paths.FIGURES / "claims.csv", summarise(per_replicate))
    _io.write_csv(paths.FIGURES / "monte_carlo.csv", monte_carlo_table(per_replicate, draws))
    n = per_replicate.groupby("condition").replicate.nunique().to_dict()
    print(f"claims: replicates of each data set {n} (read from {', '.join(STUDY)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
