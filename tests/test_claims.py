"""The claims' rules, their aggregation over replicates, and the replicate study re-run in part."""
import multiprocessing

import numpy as np
import pandas as pd
import precision
import pytest

from vlmm.study import claims
from vlmm.study.data import datasets
from vlmm.study.paths import COMMITTED_FIGURES


@pytest.mark.parametrize("rule,value,ratio,holds", [
    ("better", 0.99, None, True), ("better", 1.0, None, False),
    ("substantially better", 0.9, None, True), ("substantially better", 0.91, None, False),
    ("consistently better", 0.9, 0.95, True), ("consistently better", 0.95, 1.01, False),
    ("consistently better", 0.89, 0.5, False),
    ("correct progression", 0.95, None, True), ("correct progression", 0.949, None, False),
    ("random order", 0.8, None, True), ("random order", 0.81, None, False),
])
def test_rules_in_one_replicate(rule, value, ratio, holds):
    assert claims.RULES[rule].holds_in(value, ratio) is holds


#: sha256 of the rules' text, kinds and thresholds, pinned on 2026-12-16 for the amended rules (typical effect for
#: ratios, share of replicates for shares), before the study they judge was re-run with 20 replicates.
DIGEST = "f7da6fba8e321bbe"


def _rules_text():
    return repr([(r.name, r.text, r.kind, r.threshold) for r in claims.RULES.values()]) + repr(
        (claims.RATIO_THRESHOLD, claims.SUBSTANTIAL, claims.CONSISTENT_SHARE, claims.PROGRESSION, claims.RANDOM,
         claims.CONFIDENCE, claims.MAJORITY))


def test_the_rules_are_pinned():
    """The rules decide the verdicts, so changing one must be a deliberate commit that updates this digest."""
    import hashlib
    assert hashlib.sha256(_rules_text().encode()).hexdigest()[:16] == DIGEST


def _table(values, claim="fig10_structured_vs_prototype", dataset="silhouette", variant="paper"):
    return pd.DataFrame([dict(dataset=dataset, replicate=r, statistic=f"{claim}/{variant}", value=v)
                         for r, v in enumerate(values)])


def test_a_ratio_is_judged_by_its_typical_effect():
    from scipy import stats
    values = [0.8, 0.82, 0.85, 0.88, 0.9, 0.92, 0.95, 1.02]
    row = claims.summarise(_table(values)).iloc[0]
    logs = np.log(values)
    half = stats.t.ppf(0.975, 7) * logs.std(ddof=1) / np.sqrt(8)
    assert row.judged_by == "typical effect" and row.test == "Wilcoxon signed-rank"
    assert (row.value, row.ci_low, row.ci_high) == pytest.approx(
        (np.exp(logs.mean()), np.exp(logs.mean() - half), np.exp(logs.mean() + half)))
    assert row.ci_high < 1 and row.verdict == "holds"           # one replicate above 1 does not make it "mixed"
    assert row.verdict_unanimity == "mixed" and row.n_holding == 7
    assert row.p_value == pytest.approx(stats.wilcoxon(logs).pvalue)
    # An interval across 1: inconclusive; entirely above: fails.
    assert claims.summarise(_table([0.8, 1.2, 0.9, 1.1])).iloc[0].verdict == "inconclusive"
    assert claims.summarise(_table([1.05, 1.1, 1.08, 1.12, 1.06])).iloc[0].verdict == "fails"
    # "Substantially better" judges the interval against 0.9.
    fig4 = "fig4_vlmm5_vs_first_order"
    assert claims.summarise(_table([0.8, 0.82, 0.84], claim=fig4)).iloc[0].verdict == "holds"
    assert claims.summarise(_table([0.86, 0.9, 0.94], claim=fig4)).iloc[0].verdict == "inconclusive"
    assert claims.summarise(_table([0.95, 0.97, 0.96], claim=fig4)).iloc[0].verdict == "fails"


def test_a_share_is_judged_by_the_share_of_replicates():
    # Bimodal, as Figure 9 on the silhouettes: 8 of 10 replicates at 1, 2 far below.
    values = [1.0] * 8 + [0.29, 0.53]
    row = claims.summarise(_table(values, claim="fig9_order_N4")).iloc[0]
    assert (row.judged_by, row.n_holding, row.value) == ("share of replicates", 8, 0.8)
    assert (row.ci_low, row.ci_high) == pytest.approx(claims.holding_interval(8, 10))
    assert row.verdict == "inconclusive"                      # [0.44, 0.97] straddles one half
    assert claims.summarise(_table([1.0] * 16 + [0.3] * 4, claim="fig9_order_N4")).iloc[0].verdict == "holds"
    assert claims.summarise(_table([0.3] * 10, claim="fig9_order_N4")).iloc[0].verdict == "fails"
    # 5 of 5: the exact (Clopper-Pearson) 95% interval is [0.025^(1/5), 1]; 0 of 5: [0, 1 - 0.025^(1/5)].
    assert claims.holding_interval(5, 5) == (pytest.approx(0.025 ** 0.2), 1.0)
    assert claims.holding_interval(0, 5) == (0.0, pytest.approx(1 - 0.025 ** 0.2))
    # "Consistently better" needs the ratio of the same replicate below 1 too.
    shares = _table([0.95, 0.97], claim="fig10_share_of_horizons_better")
    ratios = _table([0.9, 1.02])
    row = claims.summarise(pd.concat([shares, ratios])).set_index("claim").loc["fig10_share_of_horizons_better"]
    assert row.n_holding == 1


@pytest.fixture(scope="module")
def committed():
    return pd.read_csv(COMMITTED_FIGURES / "replicates.csv")


def test_committed_claims_follow_from_committed_replicates(committed):
    again = claims.summarise(committed)
    stored = pd.read_csv(COMMITTED_FIGURES / "claims.csv")
    assert list(again.columns) == list(stored.columns) == list(claims.COLUMNS)
    for col in ("judged_by", "test", "verdict", "verdict_unanimity", "n_holding"):
        assert (again[col] == stored[col]).all(), col
    numbers = ["value", "ci_low", "ci_high", "p_value", "median", "min", "max", "holding_low", "holding_high"]
    np.testing.assert_allclose(again[numbers], stored[numbers], rtol=1e-5)
    for condition, n in claims.CONDITION_REPLICATES.items():
        assert (stored.loc[stored.condition == condition, "n_replicates"] == n).all()


def _shown(v):
    return "" if np.isnan(v) else f"{v:.6g}"


def _same_bits(stored, v):
    """A value ``make study`` wrote (``%.17g``, every bit) against a fresh one: every bit on Linux x86-64,
    at ``replicates.csv``'s shown precision elsewhere (``tests/precision.py``)."""
    if precision.exact():
        return stored == ("" if np.isnan(v) else f"{v:.17g}")
    return precision.same(_shown(float(stored) if stored else np.nan), _shown(v))


# The markers' calibrated replicate last, so that the Monte Carlo draw test after it finds its data and prototypes
# in claims._data's cache (the same process under xdist's --dist loadscope): 3 s less.
@pytest.mark.parametrize("name,condition", [("silhouette", "calibrated"), ("silhouette", "stress test"),
                                            ("markers", "stress test"), ("markers", "calibrated")])
def test_replicate_zero_is_reproduced(name, condition):
    """Re-run one replicate of the study from scratch: it must give the committed numbers, as written.

    Each fresh value is written as ``replicates.csv`` writes it (``%.6g``) and compared with the committed
    line: the same text on x86-64, and at the shown precision elsewhere (``tests/precision.py``). The
    replicates are committed by ``make study`` (every bit) and read by ``make figures``: here they are checked
    against a fresh replicate (every bit on x86-64), so a change of the library that moves them fails until
    ``make study`` (or, for the stress test, ``make robustness``) is run again.
    """
    fresh = claims.replicate(name, 0, claims.condition_variability(name, condition))
    files = ["replicates.csv", "calibrated_replicates.csv" if condition == "calibrated" else "stress_test_replicates.csv"]
    target = "study" if condition == "calibrated" else "robustness"
    head = f"{condition},{name},0,"
    for file in files:
        lines = (COMMITTED_FIGURES / file).read_text().splitlines()
        stored = {line.split(",")[3]: line.rsplit(",", 1)[1] for line in lines if line.startswith(head)}
        assert set(fresh) == set(stored), file
        for k, v in fresh.items():
            if file == "replicates.csv":
                assert precision.same(f"{head}{k},{stored[k]}", f"{head}{k},{_shown(v)}"), k
            else:
                assert _same_bits(stored[k], v), f"{file} is stale ({k}): run `make {target}`"


def test_a_committed_monte_carlo_draw_is_reproduced():
    """Draw 0 of the Monte Carlo check (``make robustness``), re-run: the committed draw, at the shown precision."""
    fresh = claims.replicate("markers", 0, claims.condition_variability("markers", "calibrated"), draw=0)
    draws = pd.read_csv(COMMITTED_FIGURES / "monte_carlo_draws.csv")
    stored = draws[(draws.dataset == "markers") & (draws.draw == 0)].set_index("statistic")["value"]
    assert set(stored.index) == set(fresh)
    text = {line.split(",")[2]: line.rsplit(",", 1)[1] for line in
            (COMMITTED_FIGURES / "monte_carlo_draws.csv").read_text().splitlines() if line.startswith("markers,0,")}
    for k, v in fresh.items():
        assert _same_bits(text[k], v), f"monte_carlo_draws.csv is stale ({k}): run `make robustness`"


def test_fragility_is_measured_on_the_committed_replicates(committed):
    """figures/fragility.csv (`make fragility`) sets its changes beside the committed replicates' spread: if the
    study has changed since, the spread differs and the fragility is stale."""
    fragility = pd.read_csv(COMMITTED_FIGURES / "fragility.csv").set_index(["dataset", "statistic"])
    g = committed[committed.condition == "calibrated"].groupby(["dataset", "statistic"])["value"]
    spread = pd.concat([g.std(ddof=1).rename("replicate_sd"), g.min().rename("replicate_min"),
                        g.max().rename("replicate_max")], axis=1).loc[fragility.index]
    np.testing.assert_allclose(fragility[spread.columns], spread, rtol=1e-5, atol=1e-12,
                               err_msg="figures/fragility.csv is stale: run `make fragility`")
    keys = {(c.dataset, f"{c.claim}/{c.variant}") for c in claims.claims()}
    assert set(fragility.index) == keys
    # The study itself no longer moves under another machine's kernels.
    assert (fragility["kernels_replicates"] == 0).all()


def test_the_two_conditions_differ_in_the_performer_only():
    """Replicate r has the same seeds in both conditions; the calibrated one reads its level from the calibration."""
    assert claims.condition_variability("markers", "calibrated") == datasets.calibrated_variability("markers")
    assert claims.condition_variability("markers", "stress test") == datasets.STRESS_VARIABILITY == 1.0
    assert claims.CONDITION_REPLICATES == {"calibrated": claims.REPLICATES, "stress test": 10}
    with pytest.raises(ValueError, match="condition must be one of"):
        claims.condition_variability("markers", "calibrate")


def test_the_committed_study_has_both_conditions(committed):
    n = committed.groupby(["condition", "dataset"]).replicate.nunique()
    for condition, expected in claims.CONDITION_REPLICATES.items():
        assert (n.loc[condition] == expected).all(), condition
    stored = pd.read_csv(COMMITTED_FIGURES / "claims.csv")
    assert stored.groupby("condition").size().to_dict() == {c: len(claims.claims()) for c in claims.CONDITIONS}
    beyond = stored[stored.scope == "beyond the paper"]
    assert set(beyond.dataset) == {"markers"} and beyond.claim.str.startswith("fig9").all()


def test_a_monte_carlo_draw_keeps_the_data_and_redraws_the_rest():
    """``draw`` changes the Monte Carlo and the synthesis only: the committed draw 0 has replicate 0's sizes,
    not its prediction ratios (replicate 0 of both data sets and the markers' draw 0 are checked against fresh
    runs above)."""
    draws = pd.read_csv(COMMITTED_FIGURES / "monte_carlo_draws.csv")
    reps = pd.read_csv(COMMITTED_FIGURES / "calibrated_replicates.csv")
    for name in datasets.NAMES:
        b = draws[(draws.dataset == name) & (draws.draw == 0)].set_index("statistic")["value"]
        a = reps[(reps.dataset == name) & (reps.replicate == 0)].set_index("statistic")["value"].loc[b.index]
        sizes = [k for k in b.index if k.endswith(("n_states", "n_contexts", "n_leaves")) or k.startswith("keys/")]
        assert sizes and (a[sizes] == b[sizes]).all()
        assert a["fig4_vlmm5_vs_first_order/paper"] != b["fig4_vlmm5_vs_first_order/paper"]
    assert claims.replicate_seeds("markers", 0)[:2] == claims.replicate_seeds("markers", 0, draw=3)[:2]
    assert claims.replicate_seeds("markers", 0)[2:] != claims.replicate_seeds("markers", 0, draw=3)[2:]


def test_typical_ratio_refuses_what_has_no_logarithm():
    for bad in ([], [0.9, 0.0], [0.9, -1.0], [0.9, np.nan]):
        with pytest.raises(ValueError, match="ratios must be positive and finite"):
            claims.typical_ratio(bad)


def test_structured_takes_the_variant_and_the_papers_memory():
    protos = datasets.load("silhouette")  # any object: the model is only configured, not fitted
    assert claims.structured("paper", protos, dataset="markers").max_memory == claims.STRUCTURED_N["markers"] == 4
    assert claims.structured("paper", protos, max_memory=3).max_memory == 3
    improved = claims.structured("improved", protos, dataset="silhouette", current_template="sample")
    assert (improved.max_memory, improved.likelihood, improved.current_template) == ("auto", "softmin", "sample")
    assert claims.structured("softmin only", protos, dataset="silhouette").likelihood == "softmin"


# ------------------------------------------- the study's bookkeeping, with a stand-in for one replicate's pipeline
@pytest.fixture
def fake_replicate(monkeypatch):
    """:func:`claims.replicate` replaced by a cheap stand-in: Figure 4's ratio 0.80 + 0.01 r (+ 0.001 per Monte
    Carlo draw), Figure 9's share 1. Every call is recorded."""
    calls = []

    def replicate(name, r, variability, draw=None, perturb=False, **kwargs):
        calls.append((name, r, variability, draw, perturb))
        return {"fig4_vlmm5_vs_first_order/paper": 0.8 + 0.01 * r + 0.001 * (draw or 0),
                "fig9_order_N4/paper": 1.0}
    monkeypatch.setattr(claims, "replicate", replicate)
    return calls


def test_run_has_every_statistic_of_every_replicate(fake_replicate):
    one = claims.run(n_replicates={"calibrated": 3, "stress test": 2}, n_jobs=1)
    assert len(fake_replicate) == 2 * (3 + 2)
    assert one.columns.tolist() == ["condition", "dataset", "replicate", "statistic", "value"]
    assert one.groupby("condition").replicate.nunique().to_dict() == {"calibrated": 3, "stress test": 2}
    # Each condition's performer: replicate r has the same seeds, the variability differs.
    assert {(c[0], c[2]) for c in fake_replicate} == {(n, claims.condition_variability(n, c))
                                                     for n in datasets.NAMES for c in claims.CONDITIONS}
    # The Monte Carlo check of one data set: replicate 0 redrawn, the other data set's claims left out.
    draws = claims.monte_carlo_draws(names=("markers",), n_draws=2, n_jobs=1)
    assert fake_replicate[-2:] == [
        ("markers", 0, claims.condition_variability("markers", "calibrated"), k, False) for k in range(2)]
    assert draws.columns.tolist() == ["dataset", "draw", "statistic", "value"] and set(draws.draw) == {0, 1}
    mc = claims.monte_carlo_table(one, draws)
    assert set(mc.dataset) == {"markers"}


#: Worker processes see a stand-in set in this one only when they are forked (Linux's default before Python 3.14).
FORKED = multiprocessing.get_start_method() == "fork"


@pytest.mark.skipif(not FORKED, reason="the workers would not see the stand-in (not forked)")
def test_run_is_the_same_in_one_process_or_two(fake_replicate):
    n = {"calibrated": 3, "stress test": 2}
    pd.testing.assert_frame_equal(claims.run(n_replicates=n, n_jobs=2), claims.run(n_replicates=n, n_jobs=1))


def test_main_writes_the_study_and_its_monte_carlo_check(fake_replicate, tmp_path, monkeypatch, capsys):
    from vlmm.study import paths
    monkeypatch.setattr(paths, "FIGURES", tmp_path)
    # The committed files are read from tmp_path: the calibrated levels copied, the study's files made below.
    (tmp_path / "calibration_levels.csv").write_bytes((COMMITTED_FIGURES / "calibration_levels.csv").read_bytes())
    monkeypatch.setattr(paths, "COMMITTED_FIGURES", tmp_path)
    with pytest.raises(ValueError, match=r"calibrated_replicates.csv is missing: run `make study`"):
        claims.main([])
    # `make robustness`: the stress test's 2 data sets x 3 replicates and 5 Monte Carlo draws of replicate 0 of
    # each, at every bit; the calibrated replicates are still missing.
    del fake_replicate[:]
    assert claims.main(["--robustness", "--replicates", "3", "--jobs", "1"]) == 0
    assert len(fake_replicate) == 6 + 2 * claims.MONTE_CARLO_DRAWS == len(set(fake_replicate))
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["calibration_levels.csv", *claims.ROBUSTNESS])
    assert capsys.readouterr().out.startswith("robustness: replicates of each data set {'stress test': 3} and 5 Monte")
    with pytest.raises(ValueError, match=r"calibrated_replicates.csv is missing: run `make study`"):
        claims.main([])
    # `make study`: both conditions' 2 data sets x 3 replicates and the draws, at every bit.
    del fake_replicate[:]
    assert claims.main(["--study", "--replicates", "3", "--jobs", "1"]) == 0
    assert len(fake_replicate) == 12 + 2 * claims.MONTE_CARLO_DRAWS == len(set(fake_replicate))
    assert {(c[0], c[2]) for c in fake_replicate if c[3] is None} == {
        (n, claims.condition_variability(n, c)) for n in datasets.NAMES for c in claims.CONDITIONS}
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["calibration_levels.csv", *claims.STUDY])
    assert capsys.readouterr().out.startswith("study: replicates of each data set {'calibrated': 3, 'stress test': 3}")
    stress = pd.read_csv(tmp_path / "stress_test_replicates.csv")
    assert set(stress.condition) == {"stress test"} and len(stress) == 6 * 2
    # `make figures`: nothing run; the verdicts and tables made from the committed replicates and draws.
    del fake_replicate[:]
    assert claims.main([]) == 0
    assert not fake_replicate
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["calibration_levels.csv", *claims.STUDY,
                                                                *claims.OUTPUTS])
    per_replicate = pd.read_csv(tmp_path / "replicates.csv")
    assert len(per_replicate) == 12 * 2
    pd.testing.assert_frame_equal(per_replicate[per_replicate.condition == "stress test"].reset_index(drop=True),
                                  stress)
    pd.testing.assert_frame_equal(per_replicate[per_replicate.condition == "calibrated"].reset_index(drop=True),
                                  pd.read_csv(tmp_path / "calibrated_replicates.csv"))
    verdicts = pd.read_csv(tmp_path / "claims.csv").set_index(["condition", "dataset", "claim"]).verdict
    assert len(verdicts) == 8
    # Ratios 0.80, 0.81, 0.82: substantially better; a share 3 of 3 (Clopper-Pearson from 0.29): inconclusive.
    assert (verdicts.xs("fig4_vlmm5_vs_first_order", level="claim") == "holds").all()
    assert (verdicts.xs("fig9_order_N4", level="claim") == "inconclusive").all()
    mc = pd.read_csv(tmp_path / "monte_carlo.csv").set_index(["dataset", "statistic"])
    assert len(mc) == len({(c.dataset, f"{c.claim}/{c.variant}") for c in claims.claims()})
    # Draws 0.800 .. 0.804 against replicates 0.80, 0.81, 0.82: sd 0.001 sqrt(2.5) against 0.01.
    fig4 = mc.loc[("markers", "fig4_vlmm5_vs_first_order/paper")]
    assert (fig4.monte_carlo_sd, fig4.replicate_sd) == (pytest.approx(0.001 * np.sqrt(2.5)), pytest.approx(0.01))
    assert fig4.share_of_variance_from_monte_carlo == pytest.approx(0.025)
    assert np.isnan(mc.loc[("markers", "fig9_order_N4/paper")].share_of_variance_from_monte_carlo)  # no spread
    assert capsys.readouterr().out.startswith("claims: replicates of each data set {'calibrated': 3, 'stress test': 3}")


def test_main_study_only_runs_the_replicates_asked_for(fake_replicate, tmp_path):
    out = tmp_path / "study.csv"
    assert claims.main(["--study-only", str(out), "--replicates", "2", "--jobs", "1", "--perturb",
                        "--condition", "stress test"]) == 0
    table = pd.read_csv(out)
    assert set(table.condition) == {"stress test"} and sorted(set(table.replicate)) == [0, 1]
    assert len(fake_replicate) == 4 and all(perturb for *_, perturb in fake_replicate)
