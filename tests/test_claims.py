"""The claims' rules, their aggregation over replicates, and the replicate study re-run in part."""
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


@pytest.mark.parametrize("name", ["silhouette", "markers"])
def test_replicate_zero_is_reproduced(name):
    """Re-run one replicate of the study (the calibrated condition) from scratch: it must give the committed
    numbers, as written.

    Each fresh value is written as ``replicates.csv`` writes it (``%.6g``) and compared with the committed
    line: the same text on x86-64, and at the shown precision elsewhere (``tests/precision.py``).
    """
    fresh = claims.replicate(name, 0, claims.condition_variability(name, "calibrated"))
    lines = (COMMITTED_FIGURES / "replicates.csv").read_text().splitlines()
    head = f"calibrated,{name},0,"
    stored = {line.split(",")[3]: line for line in lines if line.startswith(head)}
    assert set(fresh) == set(stored)
    for k, v in fresh.items():
        assert precision.same(stored[k], f"{head}{k},{'' if np.isnan(v) else f'{v:.6g}'}"), k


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
    """``draw`` changes the Monte Carlo and the synthesis only: sizes agree, prediction ratios do not."""
    v = datasets.calibrated_variability("markers")
    a, b = (claims.replicate("markers", 0, v, synthesis=False),
            claims.replicate("markers", 0, v, synthesis=False, draw=0))
    sizes = [k for k in a if k.endswith(("n_states", "n_contexts", "n_leaves")) or k.startswith("keys/")]
    assert sizes and all(a[k] == b[k] for k in sizes)
    assert a["fig10_structured_vs_prototype/paper"] != b["fig10_structured_vs_prototype/paper"]
    assert claims.replicate_seeds("markers", 0)[:2] == claims.replicate_seeds("markers", 0, draw=3)[:2]
