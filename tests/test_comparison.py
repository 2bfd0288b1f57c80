"""The paper-versus-replication table (vlmm/study/comparison.py), row by row, on CSVs made by hand.

Every number on our side of the table is read from a CSV in ``figures/``; here a folder of small hand-made CSVs
(the same columns) stands in for it, so each row's value, verdict and reason can be worked out by hand. The last
test checks the committed table is what the committed CSVs give.
"""
import numpy as np
import pandas as pd
import precision
import pytest

from vlmm import recognition
from vlmm.study import claims, comparison, experiments, paper
from vlmm.study.data import datasets
from vlmm.study.paths import COMMITTED_FIGURES
from vlmm.study.plotting import figures


def _write(folder, name, rows):
    pd.DataFrame(rows).to_csv(folder / name, index=False)


def _replicates(condition, dataset, statistic, values):
    return [dict(condition=condition, dataset=dataset, replicate=r, statistic=statistic, value=v)
            for r, v in enumerate(values)]


def _claim(condition, claim, dataset, variant, judged_by, value, ci, p, spread, holding, verdicts,
           scope="paper"):
    (median, low, high), (n_holding, n, holding_low, holding_high) = spread, holding
    return dict(condition=condition, claim=claim, scope=scope, dataset=dataset, variant=variant, statistic="s",
                judged_by=judged_by, value=value, ci_low=ci[0], ci_high=ci[1], test="t", p_value=p, median=median,
                min=low, max=high, n_replicates=n, n_holding=n_holding, holding_low=holding_low,
                holding_high=holding_high, verdict=verdicts[0], verdict_unanimity=verdicts[1])


#: Figure 10's diagnosis statistics of markers' "improved" variant over 4 replicates, chosen so that every
#: median is exact: band ratios 0.75, 0.50, 0.25; P_Mk = 0 in 10%; the right template in 75%; the oracle 0.50;
#: the softmin likelihood alone 0.25, better than the paper's variant at T = 1-10 in 2 replicates (0.8, 0.9 < 1);
#: θ's fallback in 1 replicate.
DIAGNOSIS = {"fig10_band_ratio_T1-10/improved": [0.5, 0.75, 0.75, 1.0],
             "fig10_band_ratio_T11-75/improved": [0.5] * 4, "fig10_band_ratio_T76-150/improved": [0.25] * 4,
             "fig10_band_ratio_T1-10/softmin only": [0.8, 0.9, 1.0, 1.1],
             "fig10_band_ratio_T1-10/paper": [1.0] * 4,
             "fig10_fallback_frames/improved": [0, 0, 3, 0], "fig10_next_key_zero/improved": [0.0, 0.1, 0.1, 0.2],
             "fig10_template_right/improved": [0.5, 0.75, 0.75, 1.0], "fig10_oracle_ratio/improved": [0.5] * 4,
             "fig10_structured_vs_prototype_softmin_only": [0.25] * 4,
             # Figure 9's, N = 4
             "fig9_grammar_in_routine_N4": [0.98] * 4, "fig9_triples_in_order_N4": [0.99] * 4,
             "fig9_after_end_share_N4": [0.25] * 4, "fig9_order_all_changes_N4": [0.5] * 4,
             "fig9_order_training_starts_N4": [0.75] * 4, "fig9_jumps_N4": [3] * 4}


def _folder(tmp_path):
    """A figures/ folder of hand-made CSVs, every file :func:`comparison.table` reads."""
    _write(tmp_path, "fig03_states.csv", [
        dict(dataset="silhouette", N=5, n_states=117, n_contexts=100, n_leaves=90, paper_n_states=117),
        dict(dataset="markers", N=20, n_states=200, n_contexts=150, n_leaves=120, paper_n_states=226)])
    _write(tmp_path, "fig05_structure.csv", [
        dict(dataset="silhouette", key_prototypes=6, keys=5, paper_key_prototypes=5, atomic_behaviours=8,
             paper_atomic_behaviours=8, templates=8),
        dict(dataset="markers", key_prototypes=6, keys=6, paper_key_prototypes=5, atomic_behaviours=10,
             paper_atomic_behaviours=8, templates=10)])
    _write(tmp_path, "fig08_states.csv", [
        dict(dataset="silhouette", N=4, n_states=22, n_contexts=16, n_leaves=9, paper_n_states=22)])
    per_replicate = (_replicates("calibrated", "silhouette", "prototype_N5_n_states", [110, 117, 121])
                     + _replicates("stress test", "silhouette", "prototype_N5_n_states", [150, 160])
                     + _replicates("calibrated", "silhouette", "keys/paper", [4, 5, 6])
                     + _replicates("calibrated", "silhouette", "structured_N4_n_states", [20, 22, 24])
                     + _replicates("stress test", "silhouette", "structured_N4_n_states", [30, 31]))
    for statistic, values in DIAGNOSIS.items():
        per_replicate += _replicates("calibrated", "markers", statistic, values)
    _write(tmp_path, "replicates.csv", per_replicate)
    # The sweep: only variability 0, N, |Q| and nats count for "identical repetitions" (median 62 and 81).
    sweep = [dict(dataset="silhouette", variability=0.0, replicate=r, base="nats", N=5, definition="states", count=c)
             for r, c in enumerate([60, 62, 70])]
    sweep += [dict(dataset="markers", variability=0.0, replicate=r, base="nats", N=20, definition="states", count=c)
              for r, c in enumerate([80, 82])]
    sweep += [dict(dataset="silhouette", variability=0.0, replicate=0, base="bits", N=5, definition="states",
                   count=999),
              dict(dataset="silhouette", variability=0.5, replicate=0, base="nats", N=5, definition="states",
                   count=500),
              dict(dataset="silhouette", variability=0.0, replicate=0, base="nats", N=5, definition="nodes",
                   count=400),
              dict(dataset="silhouette", variability=0.0, replicate=0, base="nats", N=20, definition="states",
                   count=300)]
    _write(tmp_path, "calibration.csv", sweep)
    _write(tmp_path, "calibration_levels.csv", LEVELS)
    _write(tmp_path, "claims.csv", [
        _claim("calibrated", "fig4_vlmm5_vs_first_order", "silhouette", "paper", "typical effect", 0.8,
               (0.75, 0.85), 1e-4, (0.81, 0.7, 0.9), (19, 20, 0.75, 1.0), ("holds", "mixed")),
        _claim("stress test", "fig4_vlmm5_vs_first_order", "silhouette", "paper", "typical effect", 0.9,
               (0.85, 0.95), 0.25, (0.9, 0.8, 1.0), (4, 10, 0.12, 0.74), ("inconclusive", "mixed")),
        _claim("calibrated", "fig10_share_of_horizons_better", "markers", "improved", "share of replicates", 0.65,
               (0.41, 0.85), 0.26, (0.987, 0.64, 1.0), (13, 20, 0.41, 0.85), ("inconclusive", "mixed")),
        _claim("calibrated", "fig9_order_N4", "markers", "paper", "share of replicates", 0.95, (0.75, 1.0),
               1e-4, (0.991, 0.896, 0.997), (19, 20, 0.75, 1.0), ("holds", "holds"), scope="beyond the paper")])
    _write(tmp_path, "fig14_comparisons.csv", [
        dict(dataset="acting", comparison="structured_vs_vlmm", model="structured", baseline="prototype VLMM N=5",
             value=1.4, low=1.3, high=1.5, mc_low=1.39, mc_high=1.41, n_runs=5, closer=np.nan, farther=np.nan,
             n_events=np.nan, identical=False, same_share=0.0)])
    _write(tmp_path, "fig12_recognition.csv", RECOGNITION)
    _write(tmp_path, "fig12_recognition_tasks.csv", TASKS)
    _write(tmp_path, "fig13_occlusion.csv", OCCLUSION)
    _write(tmp_path, "fig13_occlusion_paired.csv", PAIRED)
    return tmp_path


#: calibration_levels.csv: the silhouettes' level bracketed by |Q| in nats only (nodes: above the paper even at
#: 0; in bits: below it at 1); the markers' bracketed everywhere.
LEVELS = [dict(dataset="silhouette", definition="states", base="nats", level=0.3, bracketed="yes", low=0.2,
               high=0.45, n_boot=50, n_censored=0, used="yes", level_used=0.3),
          dict(dataset="silhouette", definition="states", base="bits", level=np.nan, bracketed="above", low=1.0,
               high=1.0, n_boot=50, n_censored=50, used="no", level_used=np.nan),
          dict(dataset="silhouette", definition="nodes", base="nats", level=np.nan, bracketed="below", low=0.0,
               high=0.0, n_boot=50, n_censored=50, used="no", level_used=np.nan),
          dict(dataset="silhouette", definition="nodes", base="bits", level=0.6, bracketed="yes", low=0.5,
               high=0.7, n_boot=50, n_censored=0, used="no", level_used=np.nan)]
LEVELS += [dict(r, dataset="markers", level=0.25, bracketed="yes", low=0.125, high=0.375, n_censored=0,
                level_used=0.25 if r["used"] == "yes" else np.nan) for r in LEVELS]
SILHOUETTE_CALIBRATION = ("calibrated variability (prototype VLMM states, N = 5 and 20; bootstrap 95% interval): by "
                          "|Q| 0.30 [0.20, 0.45] (used: 0.3), by PST nodes not bracketed (above the paper even at 0); "
                          "with ε read in bits, not bracketed (below it at 1) by |Q|")

#: fig12_recognition.csv for one data set: the VLMM names 95% of the prefixes; first order 90% (the VLMM alone
#: names 5 segments, first order none: sign test 1/32 < 0.05, better), the HMM 70% (6 to 1: 8/128 = 0.0625, not
#: significant); online 0.85 and 0.9.
RECOGNITION = [dict(dataset="silhouette", method=recognition.METHODS[key],
                    mode=recognition.MODES[mode], accuracy=acc, n=20, vlmm_only=a, method_only=b)
               for key, mode, acc, a, b in (("vlmm", "repetition", 1.0, 0, 0), ("vlmm", "prefix", 0.95, 0, 0),
                                            ("first", "prefix", 0.9, 5, 0), ("hmm", "prefix", 0.7, 6, 1),
                                            ("structured", "online", 0.85, np.nan, np.nan),
                                            ("window_first", "online", 0.88, np.nan, np.nan),
                                            ("window", "online", 0.9, np.nan, np.nan),
                                            ("majority", "online", 0.3, np.nan, np.nan))]
#: The fresh performers' rows: the VLMM 0.9; first order 0.8 (6:0, p = 1/64, better), N = 0 0.85 (4:1, p = 0.19,
#: unclear), the HMM 0.7 (8:0, better): inconclusive; the majority class 0.4, below every recogniser.
RECOGNITION += [dict(dataset="silhouette", method=recognition.METHODS[key], mode=comparison.FRESH_MODE, accuracy=acc,
                     n=40, vlmm_only=a, method_only=b)
                for key, acc, a, b in (("vlmm", 0.9, 0, 0), ("first", 0.8, 6, 0), ("bag", 0.85, 4, 1),
                                       ("hmm", 0.7, 8, 0), ("majority", 0.4, 0, 0))]
#: fig12_recognition_tasks.csv: on GunPoint the VLMM 0.98, ahead of every baseline by the sign test but not of
#: first order (3:1); on the order task the bag and first order at chance, the VLMM at 1 (16:0).
TASKS = [dict(task=task, method=recognition.METHODS[key], accuracy=acc, n=n, vlmm_only=a, method_only=b)
         for task, n, rows in ((comparison.GUNPOINT_MODE, 150, (
             ("vlmm", 0.98, 0, 0), ("first", 0.967, 3, 1), ("bag", 0.9, 12, 0), ("hmm", 0.8, 27, 0),
             ("nn_euclidean", 0.913, 11, 1), ("nn_dtw_full", 0.907, 12, 1), ("nn_dtw", 0.913, 11, 1),
             ("majority", 0.493, 73, 0))),
             (comparison.MEMORY_MODE, 32, (("vlmm", 1.0, 0, 0), ("first", 0.5, 16, 0), ("bag", 0.5, 16, 0))))
         for key, acc, a, b in rows]
#: fig13_occlusion_paired.csv for case c: the bridge against its best same-information fill (the lookup, mean 0.4;
#: the spline beside it is weaker) at 1 s below 1 (holds), at 0.5 s straddling 1 (inconclusive); the
#: extrapolation against the first-order model at 1 s above 1 (fails).
PAIRED = [dict(dataset="c", gap_s=g, model=m, baseline=b, ratio=r, low=lo, high=hi, n=10, model_mean=r * mean,
               baseline_mean=mean)
          for g, m, b, r, lo, hi, mean in ((0.5, "bridge", "lookup", 1.0, 0.9, 1.1, 0.4),
                                           (0.5, "bridge", "spline", 0.4, 0.3, 0.5, 1.0),
                                           (1.0, "bridge", "lookup", 0.8, 0.7, 0.9, 0.4),
                                           (1.0, "bridge", "spline", 0.3, 0.2, 0.4, 1.0),
                                           (0.5, "extrapolation", "first_order", 0.9, 0.8, 1.05, 0.5),
                                           (1.0, "extrapolation", "first_order", 1.2, 1.1, 1.3, 0.5),
                                           (1.0, "extrapolation", "hold", 0.3, 0.2, 0.4, 2.0))]
#: fig13_occlusion.csv for one case: at 0.5 s the better interpolation is the line (0.8), at 1 s the spline (1.0).
OCCLUSION = [dict(dataset="c", method=m, gap_s=g, mean=v, mad=0.1, n=5)
             for m, values in dict(spline=(1.0, 1.0), linear=(0.8, 2.0), extrapolation=(0.4, 1.0),
                                   bridge=(0.6, 0.5)).items() for g, v in zip((0.5, 1.0), values)]


def test_calibration_text_reads_the_levels():
    levels = pd.DataFrame(LEVELS)
    assert comparison.calibration_text(levels, "silhouette") == SILHOUETTE_CALIBRATION
    assert comparison.calibration_text(levels, "markers") == (
        "calibrated variability (prototype VLMM states, N = 5 and 20; bootstrap 95% interval): by |Q| 0.25 "
        "[0.12, 0.38] (used: 0.25), by PST nodes 0.25 [0.12, 0.38]; with ε read in bits, 0.25 [0.12, 0.38] by |Q|")


@pytest.fixture(scope="module")
def rows(tmp_path_factory):
    """The table of the hand-made folder (made once: the tests only read it)."""
    return comparison.table(_folder(tmp_path_factory.mktemp("figures")))


def _row(table, quantity, dataset):
    (i,) = np.flatnonzero((table.quantity == quantity) & (table.dataset == dataset))
    return table.iloc[i]


def test_the_table_has_every_row_in_order(rows):
    assert list(rows.columns) == ["quantity", "dataset", "paper", "ours", "verdict", "stress_test", "why"]
    # 10 settings, 2 + 2 x 2 + 1 sizes, 3 claims, 1 real-motion comparison, 5 + 6 + 3 claims the paper never measured.
    assert len(rows) == 35
    assert rows.quantity.tolist()[10:] == [
        "prototype VLMM states, N = 5", "prototype VLMM states, N = 20", "key prototypes (keys)",
        "atomic behaviours", "key prototypes (keys)", "atomic behaviours", "structured M_k states, N = 4",
        "fig4 vlmm5 vs first order", "fig10 share of horizons better (improved)", "fig9 order N4 (beyond the paper)",
        "real motion: structured vs vlmm", "recognition: offline", "recognition: vs baselines",
        "recognition: online", "recognition: fresh performers", "recognition: above majority",
        "recognition: gunpoint published", "recognition: gunpoint", "recognition: gunpoint memory",
        "recognition: gunpoint above majority", "recognition: order control", "recognition: order memory",
        "tracking help: bridge", "tracking help: extrapolation", "tracking help: short gaps"]
    tasks = rows[rows.quantity.str.startswith(("recognition: gunpoint", "recognition: order"))]
    assert tasks.verdict.tolist() == ["holds", "holds", "inconclusive", "holds", "holds", "holds"]
    assert tasks.dataset.tolist() == ["gunpoint"] * 4 + ["markers (order task)"] * 2


def test_settings_rows_are_the_papers_and_the_data_sets(rows):
    settings = rows.iloc[:10]
    assert (settings.verdict == "same").all()
    assert settings[["quantity", "dataset"]].values.tolist() == [
        ["frame rate (fps)", "silhouette"], ["training video (s)", "silhouette"], ["control points / d", "silhouette"],
        ["frame rate (fps)", "markers"], ["markers / d", "markers"], ["training sequences × seconds", "markers"],
        ["λ", "silhouette"], ["prototypes", "silhouette"], ["λ", "markers"], ["prototypes", "markers"]]
    sil, mot = datasets.load("silhouette"), datasets.load("markers")
    assert (settings.paper.iloc[0], settings.ours.iloc[0]) == (25, sil.fps)
    assert settings.ours.iloc[2] == "32 / 64" and settings.ours.iloc[4] == f"13 / {mot.dim}"
    assert settings.paper.iloc[7] == paper.DATA["silhouette"]["n_prototypes"] == 71
    assert settings.why.iloc[4] == "the paper prints d = 72 for 2×3×13 = 78"


def test_state_count_rows(rows):
    sil = _row(rows, "prototype VLMM states, N = 5", "silhouette")
    assert (sil.paper, sil.ours, sil.verdict) == (117, "117 / 100 / 90", "same")
    assert sil.why == (f"ours: automaton states |Q| / tree nodes / leaves, on the calibrated performer's data; "
                       f"{comparison.STATES_RULE}. |Q| over 3 replicates 110–121 (calibrated), over 2 replicates "
                       f"150–160 (stress test); identical repetitions (variability 0) give 62. "
                       f"{SILHOUETTE_CALIBRATION}")
    mot = _row(rows, "prototype VLMM states, N = 20", "markers")
    # No replicate statistics for it: the ranges say so ("–"); the median of 80 and 82 at variability 0.
    assert (mot.paper, mot.ours, mot.verdict) == (226, "200 / 150 / 120", "differs")
    assert "|Q| – (calibrated), – (stress test); identical repetitions (variability 0) give 81." in mot.why
    structured = _row(rows, "structured M_k states, N = 4", "silhouette")
    assert (structured.paper, structured.ours, structured.verdict) == (22, "22 / 16 / 9", "same")
    assert structured.why.startswith("as above; |Q| over 3 replicates 20–24 (calibrated), over 2 replicates 30–31 "
                                     "(stress test). ")
    # The calibrated median is the paper's 22, not above it: the reason says so, from the medians.
    assert ("Not used to calibrate (the first release's rule did): above the paper's in the stress test only (medians "
            "22.0 calibrated, 30.5 stress test), with keys over 3 replicates 4–6 (calibrated) against the paper's "
            "5") in structured.why


def test_key_rows_say_whether_keys_merge_prototypes(rows):
    sil = _row(rows, "key prototypes (keys)", "silhouette")
    assert (sil.paper, sil.ours, sil.verdict) == (5, "6 (5)", "same")       # judged by the keys, not the prototypes
    assert sil.why == ("one pause falls on several prototypes; keys merge them (notebook 04); keys over 3 replicates "
                       "4–6 (calibrated), – (stress test)")
    mot = _row(rows, "key prototypes (keys)", "markers")
    assert (mot.ours, mot.verdict) == ("6 (6)", "differs")
    assert mot.why.startswith("each pause falls on one prototype here, so no key prototypes are merged; keys – ")
    atomic = _row(rows, "atomic behaviours", "markers")
    assert (atomic.paper, atomic.ours, atomic.verdict, atomic.why) == (8, 10, "differs", "follows from the keys")
    assert _row(rows, "atomic behaviours", "silhouette").verdict == "same"


def test_a_ratio_claim_row(rows):
    r = _row(rows, "fig4 vlmm5 vs first order", "silhouette")
    assert r.paper == "'substantially better' (ratio ≤ 0.9)" and r.verdict == "holds"
    assert r.ours == ("0.800 [0.750, 0.850] (geometric mean, 95% CI; Wilcoxon p < 0.001); holds in 19/20 replicates "
                      "(95% CI 0.75–1.00)")
    assert r.why == f"rule: {claims.RULES['substantially better'].text} (the first release's unanimity rule: mixed)"
    assert r.stress_test == ("inconclusive: 0.900 [0.850, 0.950] (geometric mean, 95% CI; Wilcoxon p = 0.250); "
                             "holds in 4/10 replicates (95% CI 0.12–0.74)")


def test_a_figure_10_claim_that_does_not_hold_carries_its_diagnosis(rows):
    r = _row(rows, "fig10 share of horizons better (improved)", "markers")
    assert r.verdict == "inconclusive" and r.stress_test == ""           # no stress-test row: an empty cell
    assert r.ours == "holds in 13/20 replicates (95% CI 0.41–0.85); median 0.987 [range 0.640–1.000]"
    assert r.why == (
        f"rule: {claims.RULES['consistently better'].text} (the first release's unanimity rule: mixed). Diagnosis over "
        "the 4 replicates (medians): ratio by horizon band T = 1-10 0.75, T = 11-75 0.50, T = 76-150 0.25; the true "
        "next key has P_Mk = 0 in 10% of test frames; the template chosen leads to the true next key in 75%; told the "
        "next key (an oracle) the ratio is 0.50; the softmin likelihood alone (the paper's variant otherwise) gives "
        "0.25 and improves T = 1-10 in 2 of 4 replicates; θ's fallback fired in 1 of 4 replicates")


def test_fig10_diagnosis_says_when_the_fallback_never_fires():
    per_replicate = pd.DataFrame([row for statistic, values in DIAGNOSIS.items()
                                  for row in _replicates("stress test", "markers", statistic,
                                                         [0] * 4 if "fallback" in statistic else values)])
    text = comparison.fig10_diagnosis(per_replicate, "markers", "improved", condition="stress test")
    assert text.endswith("θ's fallback fired in no frame of any replicate: it is inert here")
    assert text.startswith("Diagnosis over the 4 replicates (medians): ratio by horizon band T = 1-10 0.75")


def test_a_figure_9_claim_beyond_the_paper(rows):
    r = _row(rows, "fig9 order N4 (beyond the paper)", "markers")
    assert r.paper == "correct progression" and r.verdict == "holds"
    assert r.why == (
        f"rule: {claims.RULES['correct progression'].text}. Medians over replicates: 0.98 of movement changes within "
        "the routine follow its grammar, 0.99 of judged triples its order; 25% of changes come out of the routine's "
        "final block (not judged); judging every change (the first rule) gives 0.500; starting at the training "
        "sequences' first keys (Section 4.3's π_k read literally) 0.750; 3 direct key jumps per 100 routines. "
        "Beyond the paper: its Figure 9 is under 'Data set 1' (the silhouettes); for the markers it shows Figure 6 "
        "only")


def test_rows_beyond_the_paper(rows):
    real = _row(rows, "real motion: structured vs vlmm", "acting")
    assert (real.paper, real.ours, real.verdict) == ("(not measured)", "ratio 1.400 [1.300, 1.500]", "fails")
    measured = rows[rows.dataset == "both"].set_index("quantity")
    assert (measured.paper == "claimed, not measured").all()
    assert measured.verdict.to_dict() == {
        "recognition: offline": "holds", "recognition: vs baselines": "inconclusive", "recognition: online": "holds",
        "recognition: fresh performers": "inconclusive", "recognition: above majority": "holds",
        "tracking help: bridge": "holds", "tracking help: extrapolation": "fails",
        "tracking help: short gaps": "inconclusive"}
    assert measured.ours["recognition: vs baselines"] == (
        "silhouette first 0.5 s: VLMM 0.950, first order 0.900 (5:0, p = 0.03), HMM 0.700 (6:1, p = 0.06) (a:b: "
        "segments only the VLMM, only the baseline names)")
    assert measured.ours["tracking help: bridge"] == "c 1 s: against lookup 0.800 [0.700, 0.900]"
    assert measured.ours["tracking help: extrapolation"] == "c 1 s: against first_order 1.200 [1.100, 1.300]"
    assert measured.ours["tracking help: short gaps"] == "c 0.5 s: against lookup 1.000 [0.900, 1.100]"
    assert measured.ours["recognition: fresh performers"].startswith(
        "silhouette (40 segments): VLMM 0.900, first order 0.800 (6:0, p = 0.016), N = 0 0.850 (4:1, p = 0.188)")
    rule = comparison.OCCLUSION_RULES["occlusion_bridge"]
    assert measured.why["tracking help: bridge"] == f"beyond the paper; rule: {rule}"


def test_a_missing_csv_names_itself(tmp_path):
    folder = _folder(tmp_path)
    (folder / "fig08_states.csv").unlink()
    with pytest.raises(FileNotFoundError, match="fig08_states.csv"):
        comparison.table(folder)


def test_compact_html_shows_the_headline_and_hides_the_rest():
    table = pd.DataFrame([
        dict(quantity="q <1>", dataset="d", paper=5, ours="0.8 [0.7, 0.9] (geometric mean, 95% CI; Wilcoxon p = 0.1)",
             verdict="holds", stress_test="fails: 1.1 [1.0, 1.2]", why="because & so"),
        dict(quantity="r", dataset="d", paper="x", ours="holds in 3/4 replicates (95% CI 0.2–1.0); median 1.0",
             verdict="inconclusive", stress_test="", why="w")])
    html = comparison.compact_html(table)
    assert html.startswith("<table class='vlmm-compact'><thead>") and html.endswith("</tbody></table>")
    assert html.count("<details>") == 2 and html.count("<tr>") == 5            # the head, then two rows per row
    # The headline value only, and the stress test's verdict only; all of it, escaped, behind "why".
    assert ("<td>q &lt;1&gt;</td><td>d</td><td>5</td><td>0.8 [0.7, 0.9]</td><td>holds</td><td>fails</td>") in html
    assert ("<details><summary>why</summary>0.8 [0.7, 0.9] (geometric mean, 95% CI; Wilcoxon p = 0.1). Stress test: "
            "fails: 1.1 [1.0, 1.2]. because &amp; so</details>") in html
    assert "<td>holds in 3/4 replicates</td><td>inconclusive</td><td></td>" in html
    assert "<summary>why</summary>holds in 3/4 replicates (95% CI 0.2–1.0); median 1.0. w</details>" in html


def test_the_committed_table_is_what_the_committed_csvs_give(tmp_path):
    """``figures/table_paper_vs_replication.csv`` (notebook 07) is :func:`comparison.table` of the committed CSVs."""
    fresh = figures.save_table(comparison.table(), "table.csv", folder=tmp_path).read_bytes()
    assert precision.same((COMMITTED_FIGURES / "table_paper_vs_replication.csv").read_bytes(), fresh)


# ---------------------------------------------- the real recordings (notebooks 09-11)
#: sha256 of the real-motion rules' text and settings (REAL_RULES, NOT_APPLICABLE_RULES, REAL_SELECTION,
#: GAIT_ROLLING), pinned before notebook 09 first ran the warm start, the rolling-origin settings, N by
#: log-loss and the rolling-origin foot strikes: a change to a rule shows here.
REAL_RULES_DIGEST = "2c1c122acdf23fa0"


def test_the_real_motion_rules_are_pinned():
    import hashlib
    text = repr((comparison.REAL_RULES, comparison.NOT_APPLICABLE_RULES, comparison.REAL_SELECTION,
                 comparison.GAIT_ROLLING))
    assert hashlib.sha256(text.encode()).hexdigest()[:16] == REAL_RULES_DIGEST


# ------------------------------------------- the settings chapter 09 hands to chapters 10 and 11
def test_the_real_settings_read_back_every_bit(tmp_path):
    """What notebook 09 chose is what notebooks 10 and 11 fit with: the same ints, None and the same floats."""
    chosen = {"gait": dict(window=3, n_prototypes=32, lam=30 * 100 / 50 / 81, max_memory=5, key_speed=0.75,
                           key_merge=1.0),
              "acting": dict(window=None, n_prototypes=16, lam=30 * 30 / 50 / 27, max_memory=12, key_speed=0.45,
                             key_merge=2.0)}
    path = experiments.save_real_settings(chosen, tmp_path)
    assert path == tmp_path / experiments.REAL_SETTINGS
    back = experiments.real_settings(tmp_path)
    assert back == chosen
    assert [type(back[n]["window"]) for n in chosen] == [int, type(None)]
    assert all(type(back[n]["lam"]) is float and type(back[n]["n_prototypes"]) is int for n in chosen)


def test_the_real_settings_say_what_is_wrong(tmp_path):
    with pytest.raises(ValueError, match=r"settings lack \{'gait': \['key_merge', 'key_speed'\]\}"):
        experiments.save_real_settings({"gait": dict(window=3, n_prototypes=32, lam=1.0, max_memory=5)}, tmp_path)
    with pytest.raises(ValueError, match="does not exist: notebook 09 writes it"):
        experiments.real_settings(tmp_path)
    (tmp_path / experiments.REAL_SETTINGS).write_text("dataset,window\ngait,3\n")
    with pytest.raises(ValueError, match="has columns"):
        experiments.real_settings(tmp_path)


def test_the_committed_real_settings_are_one_row_per_recording():
    settings = experiments.real_settings()
    assert list(settings) == list(datasets.REAL)
    assert set(experiments.REAL_HORIZON) == set(datasets.REAL)


def test_real_models_are_the_models_chapter_09_fits():
    """Prototype-level models on one prototype set, in chapter 09's order; the structured model when keys are set."""
    from toy_behaviour import figure_eight

    from vlmm import PrototypeVLMM
    C = figure_eight(1200)
    setting = dict(window=None, n_prototypes=12, lam=5.0, max_memory=3)
    models = experiments.real_models(C, setting, (1, 2, 3), 1e-4)
    assert list(models)[:2] == ["first-order", "prototype VLMM N=3"]
    assert list(models)[2].startswith("prototype VLMM N=") and list(models)[2].endswith(" (log-loss)")
    assert "structured" not in models
    vlmm = PrototypeVLMM(max_memory=3, rng=0, n_init=2, window=None, n_prototypes=12, lam=5.0).fit(C)
    np.testing.assert_array_equal(models["prototype VLMM N=3"].prototypes_.vectors_, vlmm.prototypes_.vectors_)
    assert all(m.prototypes_ is models["prototype VLMM N=3"].prototypes_ for m in models.values())
