"""The claims' rules, their aggregation over replicates, and the replicate study re-run in part."""
import numpy as np
import pandas as pd
import pytest

from vlmm import claims
from vlmm.paths import COMMITTED_FIGURES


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


def _table(values, claim="fig10_structured_vs_prototype", dataset="silhouette", variant="paper"):
    return pd.DataFrame([dict(dataset=dataset, replicate=r, statistic=f"{claim}/{variant}", value=v)
                         for r, v in enumerate(values)])


def test_verdicts_from_replicates():
    # Every replicate below 1 and the interval too: holds.
    values = [0.8, 0.85, 0.9, 0.95, 0.97]
    row = claims.summarise(_table(values)).iloc[0]
    assert (row.verdict, row.n_holding, row.n_replicates) == ("holds", 5, 5)
    assert row.value == pytest.approx(0.9) and row.ci_high == pytest.approx(np.percentile(values, 97.5))
    # Some above 1: mixed; all above: fails.
    assert claims.summarise(_table([0.8, 0.9, 1.1])).iloc[0].verdict == "mixed"
    assert claims.summarise(_table([1.05, 1.2])).iloc[0].verdict == "fails"
    # "Consistently better" needs the ratio of the same replicate below 1 too.
    shares = _table([0.95, 0.97], claim="fig10_share_of_horizons_better")
    ratios = _table([0.9, 1.02])
    row = claims.summarise(pd.concat([shares, ratios])).set_index("claim").loc["fig10_share_of_horizons_better"]
    assert (row.n_holding, row.verdict) == (1, "mixed")


@pytest.fixture(scope="module")
def committed():
    return pd.read_csv(COMMITTED_FIGURES / "replicates.csv")


def test_committed_claims_follow_from_committed_replicates(committed):
    again = claims.summarise(committed)
    stored = pd.read_csv(COMMITTED_FIGURES / "claims.csv")
    assert list(again.columns) == ["claim", "dataset", "variant", "statistic", "value", "ci_low", "ci_high",
                                   "n_replicates", "n_holding", "verdict"]
    assert (again["verdict"] == stored["verdict"]).all() and (again["n_holding"] == stored["n_holding"]).all()
    np.testing.assert_allclose(again[["value", "ci_low", "ci_high"]], stored[["value", "ci_low", "ci_high"]],
                               rtol=1e-5)
    assert (stored["n_replicates"] >= 10).all()


@pytest.mark.parametrize("name", ["silhouette", "markers"])
def test_replicate_zero_is_reproduced(name, committed):
    """Re-run one replicate of the study from scratch: it must give the committed numbers."""
    fresh = claims.replicate(name, 0)
    stored = committed[(committed.dataset == name) & (committed.replicate == 0)].set_index("statistic")["value"]
    assert set(fresh) == set(stored.index)
    for k, v in fresh.items():
        assert v == pytest.approx(stored[k], rel=1e-5), k
