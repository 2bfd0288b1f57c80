"""The paper against the replication: one table, declared row by row.

Every number on our side is read from a CSV a notebook or ``python -m
vlmm.claims`` wrote into ``figures/`` (never retyped); the paper's come
from :mod:`vlmm.paper`. A row's verdict comes from a rule: ``same`` or
``differs`` for settings and sizes, the verdict of ``figures/claims.csv``
(:mod:`vlmm.claims`) for claims, and ``beyond the paper`` for what the paper
does not report, judged by a rule of its own (:data:`REAL_RULES`,
``vlmm.recognition.RULES``, ``vlmm.occlusion.RULES``). The ``why`` of a
"differs" or a failed claim is built from measurements in those CSVs (the
regularity control, the diagnosis of notebook 06), not written by hand.
"""
import numpy as np
import pandas as pd

from . import experiments, paper
from .claims import RULES, calibrated_level, claims
from .data import datasets
from .paths import COMMITTED_FIGURES


def _read(folder, name):
    return pd.read_csv(folder / name)


def _row(rows, quantity, dataset, paper_value, ours, verdict, why=""):
    rows.append(dict(quantity=quantity, dataset=dataset, paper=paper_value, ours=ours, verdict=verdict, why=why))


def _settings(rows, data):
    sil, mot = data["silhouette"], data["markers"]
    same = "set from the paper"
    _row(rows, "frame rate (fps)", "silhouette", paper.DATA["silhouette"]["fps"], sil.fps, "same", same)
    _row(rows, "training video (s)", "silhouette", paper.DATA["silhouette"]["seconds"], sil.train[0].seconds,
         "same", same)
    _row(rows, "control points / d", "silhouette",
         f"{paper.DATA['silhouette']['control_points']} / {paper.DATA['silhouette']['d']}",
         f"{sil.train[0].extra['control'].shape[1]} / {sil.dim}", "same", same)
    _row(rows, "frame rate (fps)", "markers", paper.DATA["markers"]["fps"], mot.fps, "same", same)
    _row(rows, "markers / d", "markers", f"{paper.DATA['markers']['markers']} / {paper.DATA['markers']['d']}",
         f"{mot.dim // 3} / {mot.dim}", "same", "the paper prints d = 72 for 2×3×13 = 78")
    _row(rows, "training sequences × seconds", "markers", f"{paper.DATA['markers']['n_train']} × ~25",
         f"{len(mot.train)} × {np.mean([s.seconds for s in mot.train]):.1f}", "same", same)
    for name in datasets.NAMES:
        s = experiments.SETTINGS[name]
        _row(rows, "λ", name, paper.DATA[name]["lam"], s.lam, "same", same)
        _row(rows, "prototypes", name, paper.DATA[name]["n_prototypes"], s.n_prototypes, "same", same)


def _range(per_replicate, name, statistic):
    v = per_replicate[(per_replicate.dataset == name) & (per_replicate.statistic == statistic)]["value"]
    return f"{v.min():.0f}–{v.max():.0f}" if v.size else "–"


def _sizes(rows, folder):
    states = _read(folder, "fig03_states.csv")
    structured_states = _read(folder, "fig08_states.csv")
    structure = _read(folder, "fig05_structure.csv")
    per_replicate = _read(folder, "replicates.csv")
    regularity = _read(folder, "regularity.csv")
    level = calibrated_level(regularity)

    def at(name, v, statistic):
        g = regularity[(regularity.dataset == name) & (regularity.variability == v)
                       & (regularity.statistic == statistic)]
        return float(g["value"].iloc[0])

    for r in states.itertuples():
        key = f"prototype_N{r.N}_n_states"
        why = (f"three definitions (automaton states / tree nodes / leaves); over 10 replicates |Q| "
               f"{_range(per_replicate, r.dataset, key)}; with identical repetitions (variability 0) "
               f"{at(r.dataset, 0.0, key):.0f}; at the calibrated variability {level[r.dataset]:g}, "
               f"{at(r.dataset, level[r.dataset], key):.0f}")
        _row(rows, f"prototype VLMM states, N = {r.N}", r.dataset, r.paper_n_states,
             f"{r.n_states} / {r.n_contexts} / {r.n_leaves}",
             "same" if r.paper_n_states in (r.n_states, r.n_contexts, r.n_leaves) else "differs", why)
    for r in structure.itertuples():
        _row(rows, "key prototypes (keys)", r.dataset, r.paper_key_prototypes, f"{r.key_prototypes} ({r.keys})",
             "same" if r.keys == r.paper_key_prototypes else "differs",
             "one pause falls on several prototypes; keys merge them (notebook 04)")
        _row(rows, "atomic behaviours", r.dataset, r.paper_atomic_behaviours, r.atomic_behaviours,
             "same" if r.atomic_behaviours == r.paper_atomic_behaviours else "differs",
             "follows from the keys")
    for r in structured_states.itertuples():
        key = f"structured_N{r.N}_n_states"
        why = (f"over 10 replicates |Q| {_range(per_replicate, r.dataset, key)}; variability 0: "
               f"{at(r.dataset, 0.0, key):.0f}; calibrated ({level[r.dataset]:g}): "
               f"{at(r.dataset, level[r.dataset], key):.0f}")
        _row(rows, f"structured M_k states, N = {r.N}", r.dataset, r.paper_n_states,
             f"{r.n_states} / {r.n_contexts} / {r.n_leaves}",
             "same" if r.paper_n_states in (r.n_states, r.n_contexts, r.n_leaves) else "differs", why)


PAPER_SAYS = {"substantially better": "< 1 ('substantially better')", "better": "< 1 ('consistently better')",
              "consistently better": "≥ 0.9 of T ('consistently')", "correct progression": "correct progression",
              "random order": "random order"}


def _claims(rows, folder):
    table = _read(folder, "claims.csv")
    per_replicate = _read(folder, "replicates.csv")
    diagnosis = _read(folder, "fig10_diagnosis.csv").set_index(["dataset", "variant"])
    regularity = _read(folder, "regularity.csv")
    level = calibrated_level(regularity)
    rule_of = {(c.claim, c.dataset, c.variant): c.rule for c in claims()}
    for r in table.itertuples():
        rule = rule_of[(r.claim, r.dataset, r.variant)]
        ours = f"{r.value:.3f} [{r.ci_low:.3f}, {r.ci_high:.3f}]; {r.n_holding}/{r.n_replicates}"
        why = f"rule: {RULES[rule].text}"
        if r.claim.startswith("fig10") and r.verdict != "holds" and (r.dataset, r.variant) in diagnosis.index:
            d = diagnosis.loc[(r.dataset, r.variant)]
            why += (f". Diagnosis (notebook 06): the true next key has P_Mk = 0 in {100 * d.true_next_key_zero:.0f}% "
                    f"of test frames, the best template leads to it in {100 * d.argmax_right:.0f}%; told the next "
                    f"key (an oracle) the ratio would be {d.oracle_ratio:.2f}")
        if r.claim.startswith("fig9"):
            N = r.claim.removeprefix("fig9_order_N")
            med = lambda k: per_replicate[(per_replicate.dataset == r.dataset)  # noqa: E731
                                          & (per_replicate.statistic == k)]["value"].median()
            why += (f". Medians over replicates: {med(f'fig9_grammar_N{N}'):.2f} of movement changes follow the "
                    f"grammar, {med(f'fig9_triples_in_order_N{N}'):.2f} of judged triples the routine's order")
        g = regularity[(regularity.dataset == r.dataset) & (regularity.statistic == f"{r.claim}/{r.variant}")]
        if not g.empty:
            v = g.set_index("variability")["value"]
            why += (f". Regularity control: {v.get(level[r.dataset], np.nan):.3f} at the calibrated variability "
                    f"{level[r.dataset]:g}, {v.get(1.0, np.nan):.3f} at the default")
        quantity = r.claim.replace("_", " ") + ("" if r.variant == "paper" else f" ({r.variant})")
        _row(rows, quantity, r.dataset, PAPER_SAYS[rule], ours, r.verdict, why)


#: Rules for the real recordings (one performance each, so one run: no interval).
REAL_RULES = {
    "vlmm_vs_first_order": "the prototype VLMM's mean E_T over the horizon is below the first-order model's",
    "structured_vs_vlmm": "the structured model's mean E_T is below the prototype VLMM's",
    "foot_strike": "the best behaviour model's error in the time to the next foot strike is below the "
                   "constant-cadence baseline's (the better of its two versions)",
}


def _real_motion(rows, folder):
    curves = _read(folder, "fig14_real_motion.csv")
    overall = curves.groupby(["dataset", "model"])["mean"].mean()
    for name in dict.fromkeys(curves.dataset):
        models = list(dict.fromkeys(curves[curves.dataset == name].model))
        first = overall[(name, "first-order")]
        vlmm = overall[(name, next(m for m in models if m.startswith("prototype VLMM")))]
        structured = overall[(name, "structured")]
        for rule, (ours, ok) in {"vlmm_vs_first_order": (vlmm / first, vlmm < first),
                                 "structured_vs_vlmm": (structured / vlmm, structured < vlmm)}.items():
            _row(rows, f"real motion: {rule.replace('_', ' ')}", name, "(not measured)", f"ratio {ours:.3f}",
                 "holds" if ok else "fails", f"beyond the paper, one recording; rule: {REAL_RULES[rule]}")
    strikes = _read(folder, "fig14_foot_strike.csv").set_index("method")["mae_ms"]
    cadence = min(v for m, v in strikes.items() if m.startswith("constant cadence"))
    models = {m: v for m, v in strikes.items() if not m.startswith(("constant cadence", "detector"))}
    best = min(models, key=models.get)
    _row(rows, "real motion: foot strike", "gait", "(not measured)",
         f"{best} {models[best]:.1f} ms, constant cadence {cadence:.1f} ms",
         "holds" if models[best] < cadence else "fails",
         f"beyond the paper, {int(_read(folder, 'fig14_foot_strike.csv').n_events.iloc[0])} test strikes; rule: "
         f"{REAL_RULES['foot_strike']}")


def _measured_claims(rows, folder):
    """The paper's closing claims it never measured: recognition and help for tracking (notebooks 10, 11)."""
    from . import occlusion, recognition
    for prefix, module, name in (("recognition", recognition, "fig12_recognition.csv"),
                                 ("tracking help", occlusion, "fig13_occlusion.csv")):
        for r in module.verdicts(_read(folder, name)).itertuples():
            _row(rows, f"{prefix}: {r.rule.split('_', 1)[1].replace('_', ' ')}", "both",
                 "claimed, not measured", r.values, r.verdict, f"beyond the paper; rule: {r.text}")


def table(folder=None):
    """The whole comparison, from the CSVs in ``folder`` (default: the committed ``figures/``).

    Returns
    -------
    pandas.DataFrame
        Columns ``quantity, dataset, paper, ours, verdict, why``.
    """
    folder = COMMITTED_FIGURES if folder is None else folder
    rows = []
    _settings(rows, {name: datasets.load(name) for name in datasets.NAMES})
    _sizes(rows, folder)
    _claims(rows, folder)
    _real_motion(rows, folder)
    _measured_claims(rows, folder)
    return pd.DataFrame(rows)
