"""Choosing settings on training data only (vlmm.tuning)."""
import numpy as np
import pytest

from vlmm import PrototypeVLMM, predictor_error, tuning
from vlmm.prototypes import smallest_window


@pytest.fixture(scope="module")
def eight():
    """A noisy figure of eight, two sequences."""
    t = np.linspace(0, 24 * np.pi, 1200)
    rng = np.random.default_rng(3)
    C = 0.5 + 0.3 * np.column_stack([np.cos(t), np.sin(2 * t)])
    return [C + 0.003 * rng.normal(size=C.shape), C[:700] + 0.003 * rng.normal(size=(700, 2))]


def test_holdout_splits_every_sequence_in_time(eight):
    fit, validate = tuning.holdout(eight, 0.7)
    assert [len(f) for f in fit] == [840, 490] and [len(v) for v in validate] == [360, 210]
    np.testing.assert_array_equal(np.vstack([fit[0], validate[0]]), eight[0])
    with pytest.raises(ValueError, match="strictly between 0 and 1"):
        tuning.holdout(eight, 1.0)
    with pytest.raises(ValueError, match="too short to split"):
        tuning.holdout(np.zeros((3, 2)), 0.5)


def test_grid_search_scores_on_validation_frames_and_picks_the_lowest(eight):
    def make(**s):
        return PrototypeVLMM(lam=10, window=7, rng=0, n_init=1, **s)
    grid = [dict(n_prototypes=6), dict(n_prototypes=24), dict(n_prototypes=5000)]  # the last cannot be fitted
    table, best, model = tuning.grid_search(make, grid, eight, horizon=20, n_samples=3, every=5, rng=1)
    assert table.n_prototypes.tolist() == [6, 24, 5000]
    assert np.isnan(table.mean_E[2]) and "cannot make 5000 prototypes" in table.failed[2]
    assert best == grid[int(np.nanargmin(table.mean_E))] and model.n_prototypes == best["n_prototypes"]
    # The score is the validation error of a model fitted on the fitting part only.
    fit, validate = tuning.holdout(eight)
    again = make(**grid[0]).fit(fit)
    want = predictor_error(again, validate, horizon=20, n_samples=3, rng=1, every=5, progress=False).overall
    assert table.mean_E[0] == want
    np.testing.assert_array_equal(model.prototypes_.vectors_, make(**best).fit(fit).prototypes_.vectors_)
    with pytest.raises(ValueError, match="grid is empty"):
        tuning.grid_search(make, [], eight, horizon=20)
    with pytest.raises(ValueError, match="no setting of the grid could be fitted"):
        tuning.grid_search(make, grid[2:], eight, horizon=20)


def test_refit_takes_the_best_usable_setting(eight):
    def make(**s):
        return PrototypeVLMM(lam=10, window=7, rng=0, n_init=1, **s)
    grid = [dict(n_prototypes=6), dict(n_prototypes=12), dict(n_prototypes=24)]
    table, best, _ = tuning.grid_search(make, grid, eight, horizon=20, n_samples=3, every=5)
    ranked = [grid[i] for i in np.argsort(table.mean_E.to_numpy(), kind="stable")]
    setting, model = tuning.refit(make, grid, table, eight)
    assert setting == ranked[0] == best and len(model.prototype_sequence(eight[0])[0]) > 0
    setting, _ = tuning.refit(make, grid, table, eight, usable=lambda m: m.n_prototypes != best["n_prototypes"])
    assert setting == ranked[1]
    with pytest.raises(ValueError, match="no setting of the grid gives a usable model"):
        tuning.refit(make, grid, table, eight, usable=lambda m: False)


def test_smallest_window_stops_at_the_first_that_passes(eight):
    table, window = smallest_window(eight, [9, 3, 5, 7], n_prototypes=24, lam=10)
    assert table.window.tolist() == sorted(table.window.tolist()) and table.window.tolist()[0] == 3
    assert window == table.window.iloc[-1] and table.flicker.iloc[-1] < 0.03
    assert (table.flicker.iloc[:-1] >= 0.03).all()
    table, window = smallest_window(eight, [3, 5], n_prototypes=24, lam=10, limit=0.0)
    assert window is None and table.window.tolist() == [3, 5]
