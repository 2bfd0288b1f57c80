"""The calibration of the synthetic performer (vlmm/study/calibration.py): its rule pinned, its reading, its staleness."""
import hashlib
import inspect
import multiprocessing

import numpy as np
import pandas as pd
import pytest

from vlmm.study import calibration, paper
from vlmm.study.paths import COMMITTED_FIGURES

#: The digest of the calibration rule (its constants and the functions that read the sweep). Changing the rule
#: is a deliberate commit that updates this digest; it was pinned before the sweep was first run.
DIGEST = "79011a3ce564df1e"


def _rule_text():
    """The rule's constants and the source of the functions that read the sweep (from the table's reshaping to
    the levels: everything between ``def _cube`` and ``def calibrated_levels``)."""
    constants = (calibration.LEVELS, calibration.REPLICATES, calibration.DEFINITIONS, calibration.PRIMARY,
                 calibration.BASES, calibration.BASE, calibration.DIGITS, calibration.BOOTSTRAP, calibration.SEED,
                 calibration.CONFIDENCE, paper.PROTOTYPE_STATES, paper.EPSILON)
    source = inspect.getsource(calibration)
    return repr(constants) + source[source.index("def _cube"):source.index("def calibrated_levels")]


def test_the_rule_is_pinned():
    assert hashlib.sha256(_rule_text().encode()).hexdigest()[:16] == DIGEST


def test_crossing_interpolates_the_first_upward_crossing():
    f = [[-1.0, -0.5, 0.5, -0.2, 1.0]]
    # The first crossing from below (not the later one back down and up): half-way between 0.1 and 0.2.
    assert calibration.crossing([0.0, 0.1, 0.2, 0.3, 0.4], f)[0] == pytest.approx(0.15)
    assert calibration.crossing([0.0, 1.0], [[0.0, 1.0]])[0] == 0.0
    assert calibration.crossing([0.0, 1.0], [[0.2, 1.0]])[0] == -np.inf
    assert calibration.crossing([0.0, 1.0], [[-0.2, -0.1]])[0] == np.inf


def _table(name="silhouette", factor=(1.0, 2.0, 4.0)):
    """Counts that are the paper's times ``factor`` at levels 0, 0.5, 1 (every replicate alike)."""
    rows = []
    for v, k in zip((0.0, 0.5, 1.0), factor):
        for r in range(3):
            for N, n in paper.PROTOTYPE_STATES[name].items():
                for definition in calibration.DEFINITIONS:
                    for base in calibration.BASES:
                        rows.append(dict(dataset=name, variability=v, replicate=r, base=base, N=N,
                                         definition=definition, count=n * k))
    return pd.DataFrame(rows)


def test_levels_read_the_sweep_as_declared():
    # The paper's counts at level 0 exactly: calibrated at 0.
    out = calibration.levels(_table(factor=(1.0, 2.0, 4.0)), n_boot=50)
    assert (out.level == 0.0).all() and (out.bracketed == "yes").all()
    # Half the paper's at 0, twice at 0.5: log ratio -log 2 → +log 2, crossing half-way, at 0.25.
    out = calibration.levels(_table(factor=(0.5, 2.0, 4.0)), n_boot=50)
    assert out.level.to_numpy() == pytest.approx(0.25)
    used = out[out.used == "yes"]
    assert len(used) == 1 and used.definition.item() == calibration.PRIMARY and used.level_used.item() == 0.25
    # Identical replicates: the bootstrap interval is the point.
    assert (out.low == out.level).all() and (out.high == out.level).all()
    # Above the paper's even at 0: not bracketed, below the grid.
    out = calibration.levels(_table(factor=(1.5, 2.0, 4.0)), n_boot=50)
    assert out.level.isna().all() and (out.bracketed == "below").all() and (out.n_censored == 50).all()


def test_the_bootstrap_interval_covers_the_point_and_is_reproducible():
    t = _table(factor=(0.5, 2.0, 4.0))
    rng = np.random.default_rng(0)
    t["count"] = t["count"] * np.exp(0.3 * rng.standard_normal(len(t)))
    a, b = calibration.levels(t, n_boot=200), calibration.levels(t, n_boot=200)
    pd.testing.assert_frame_equal(a, b)
    assert ((a.low <= a.level) & (a.level <= a.high)).all() and (a.high > a.low).all()


def test_the_committed_sweep_is_not_stale():
    """Two of the committed fits are recomputed: a change to the generator, prototypes or VLMM shows here."""
    committed = pd.read_csv(COMMITTED_FIGURES / "calibration.csv")
    assert sorted(set(committed.variability)) == list(calibration.LEVELS)
    assert committed.groupby(["dataset", "variability"]).replicate.nunique().eq(calibration.REPLICATES).all()
    # One fit through the sweep itself (replicate 0 of one level, in this process), one through counts.
    fresh = calibration.sweep(names=("silhouette",), levels=(0.3,), n_replicates=1, n_jobs=1)
    old = committed[(committed.dataset == "silhouette") & (committed.replicate == 0) & (committed.variability == 0.3)]
    pd.testing.assert_frame_equal(fresh, old.reset_index(drop=True), check_dtype=False,
                                  obj="figures/calibration.csv is stale: run `make calibration`; it")
    for name, r, v in (("markers", 2, 0.6),):
        fresh = pd.DataFrame(calibration.counts(name, r, v))
        old = committed[(committed.dataset == name) & (committed.replicate == r) & (committed.variability == v)]
        assert fresh["count"].tolist() == old["count"].tolist(), "figures/calibration.csv is stale: run `make calibration`"
    levels = pd.read_csv(COMMITTED_FIGURES / "calibration_levels.csv")
    pd.testing.assert_frame_equal(calibration.levels(committed), levels, check_dtype=False)


def _counts(name, r, variability):
    """A stand-in for :func:`calibration.counts`: one count, 100 v + r."""
    return [dict(dataset=name, variability=variability, replicate=r, count=int(100 * variability) + r)]


def test_the_sweep_runs_data_set_level_replicate_in_order(monkeypatch):
    monkeypatch.setattr(calibration, "counts", _counts)
    one = calibration.sweep(levels=(0.0, 0.5), n_replicates=2, n_jobs=1)
    assert one[["dataset", "variability", "replicate"]].values.tolist() == [
        [name, v, r] for name in ("silhouette", "markers") for v in (0.0, 0.5) for r in (0, 1)]
    assert one["count"].tolist() == [0, 1, 50, 51] * 2


#: Worker processes see a stand-in set in this one only when they are forked (Linux's default before Python 3.14).
FORKED = multiprocessing.get_start_method() == "fork"


@pytest.mark.skipif(not FORKED, reason="the workers would not see the stand-in (not forked)")
def test_the_sweep_is_the_same_in_one_process_or_two(monkeypatch):
    monkeypatch.setattr(calibration, "counts", _counts)
    pd.testing.assert_frame_equal(calibration.sweep(levels=(0.0, 0.5), n_replicates=2, n_jobs=2),
                                  calibration.sweep(levels=(0.0, 0.5), n_replicates=2, n_jobs=1))


def test_main_writes_the_sweep_and_its_levels(monkeypatch, tmp_path, capsys):
    from vlmm.study import paths
    table = _table(factor=(0.5, 2.0, 4.0))
    monkeypatch.setattr(calibration, "sweep", lambda n_jobs=None: table)
    monkeypatch.setattr(paths, "FIGURES", tmp_path)
    assert calibration.main(["--jobs", "1"]) == 0
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "calibration.csv"), table, check_dtype=False)
    levels = pd.read_csv(tmp_path / "calibration_levels.csv")
    pd.testing.assert_frame_equal(levels, calibration.levels(table), check_dtype=False)
    assert calibration.calibrated_levels(tmp_path) == {"silhouette": 0.25}
    out = capsys.readouterr().out
    assert "calibration: 9 levels x 5 replicates of each data set in" in out


def test_calibrated_levels_say_how_to_make_a_missing_table(tmp_path):
    with pytest.raises(ValueError, match="calibration_levels.csv is missing: run `make calibration`"):
        calibration.calibrated_levels(tmp_path)
