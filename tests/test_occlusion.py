"""Occlusion filling (vlmm.occlusion): exact fills, the ground truth regenerated, the rules, bad input."""
import numpy as np
import pandas as pd
import pytest

from vlmm import PrototypeVLMM, occlusion
from vlmm.study import datasets
from vlmm.study.data import markers
from vlmm import motion
from vlmm.study import experiments
from vlmm.study import comparison

import toy_behaviour as toy


@pytest.fixture(scope="module")
def eight():
    """A noisy figure of eight that pauses at both ends, and a prototype VLMM of it."""
    C = toy.figure_eight()
    model = PrototypeVLMM(n_prototypes=24, lam=10, window=7, max_memory=5, rng=0).fit(C[:3000])
    return model, C[3000:]


def test_interpolations_are_exact_on_what_they_can_represent():
    t = np.arange(40.0)
    line = np.column_stack([2 * t - 1, -0.5 * t])
    cubic = np.column_stack([t ** 3 - 4 * t, 0.1 * t ** 2])
    starts = [3, 10, 30]
    for fill in (occlusion.linear_fill, occlusion.spline_fill):
        np.testing.assert_allclose(fill(line, starts, 5), line[np.add.outer(starts, np.arange(5))], atol=1e-9)
    np.testing.assert_allclose(occlusion.spline_fill(cubic, starts, 6), cubic[np.add.outer(starts, np.arange(6))],
                               rtol=1e-9, atol=1e-6)
    # Only the hidden columns come back, in the order given.
    assert occlusion.linear_fill(line, starts, 5, columns=[1]).shape == (3, 5, 1)


def test_the_spline_is_fill_gaps(rng):
    X = np.cumsum(rng.normal(size=(60, 2, 3)), axis=0)
    hidden = X.copy()
    hidden[20:27] = np.nan
    expected = motion.fill_gaps(hidden)[20:27].reshape(7, 6)
    np.testing.assert_allclose(occlusion.spline_fill(X.reshape(60, 6), [20], 7)[0], expected)


def test_fill_errors_by_hand():
    C = np.zeros((10, 2))
    filled = np.tile([3.0, 4.0], (1, 4, 1))
    np.testing.assert_allclose(occlusion.fill_errors(filled, C, [2], 4), [5.0])
    np.testing.assert_allclose(occlusion.fill_errors(filled[:, :, :1], C, [2], 4, columns=[1]), [3.0])


def test_gap_starts_are_seeded_and_in_bounds():
    a = occlusion.gap_starts(100, 20, 500, np.random.default_rng(1), before=7, after=5)
    assert a.min() >= 7 and a.max() + 20 + 5 <= 100 and a.min() == 7 and a.max() == 75
    np.testing.assert_array_equal(a, occlusion.gap_starts(100, 20, 500, np.random.default_rng(1), before=7, after=5))
    assert occlusion.gap_frames(0.5, 25) == 12 and occlusion.gap_frames(0.01, 25) == 1


def test_model_fills(eight):
    model, C = eight
    starts = occlusion.gap_starts(len(C), 25, 8, np.random.default_rng(2), before=7, after=5)
    ml = occlusion.extrapolation_fill(model, C, starts, 25)
    assert ml.shape == (8, 25, 2)
    # The extrapolation reads the frames before the gap only.
    last = starts == starts.max()
    spoiled = C.copy()
    spoiled[starts.max():] += 1.0
    np.testing.assert_allclose(occlusion.extrapolation_fill(model, spoiled, starts[last], 25), ml[last])
    bridge = occlusion.bridge_fill(model, C, starts, 25, n_samples=20, rng=3, match=5)
    np.testing.assert_array_equal(bridge, occlusion.bridge_fill(model, C, starts, 25, n_samples=20, rng=3, match=5))
    # Blended in: the bridge ends nearer the frame after the gap than the extrapolation does.
    after = C[starts + 25]
    assert np.linalg.norm(bridge[:, -1] - after, axis=1).mean() < np.linalg.norm(ml[:, -1] - after, axis=1).mean()


def test_on_a_regular_motion_the_bridge_beats_the_line_on_long_gaps(eight):
    model, C = eight
    table, errors = occlusion.occlusion_errors(model, [C], 25, gaps_s=(2.0,), n_gaps=30, rng=np.random.default_rng(4),
                                               n_samples=30)
    assert list(table.method) == list(occlusion.METHODS) and (table.n == 30).all()
    mean = table.set_index("method")["mean"]
    assert mean["bridge"] < 0.7 * mean["linear"]
    assert errors[("bridge", 2.0)].shape == (30,)


def test_marker_ground_truth_is_the_capture_before_its_gaps():
    ds = datasets.load("markers")
    p = datasets.PARAMS["markers"]
    # The test captures as the data set's generator draws them: one seed each, after the training ones.
    seeds = np.random.SeedSequence(p["seed"]).spawn(p["n_train"] + p["n_test"])[p["n_train"]:]

    def capture(seed, gap_rate):
        return markers.capture(np.random.default_rng(seed), noise_mm=p["noise_mm"], gap_rate=gap_rate,
                               gap_frames=tuple(p["gap_frames"]), variability=p["variability"])

    with_gaps = [capture(s, p["gap_rate"]) for s in seeds]
    full = [capture(s, 0.0) for s in seeds]
    # The regenerated capture is the stored one, exactly ...
    for rec, s in zip(with_gaps, ds.test):
        np.testing.assert_array_equal(markers.acquire(rec).astype(np.float32), s.C.astype(np.float32))
    # ... and without gaps it is the same motion and noise wherever a marker was seen.
    for rec, whole in zip(with_gaps, full):
        seen = np.isfinite(rec["raw"])
        np.testing.assert_array_equal(whole["raw"][seen], rec["raw"][seen])
        assert np.isfinite(whole["raw"]).all()
    truth = experiments.marker_ground_truth("test")
    for t, whole in zip(truth, full):
        np.testing.assert_array_equal(t, markers.acquire(whole))
    assert [t.shape for t in truth] == [s.C.shape for s in ds.test]
    np.testing.assert_array_equal(experiments.marker_columns(["head", "r_wrist"]), [0, 1, 2, 18, 19, 20])


def _table(bridge=(0.9, 0.5, 0.4), extrapolation=(1.5, 0.9, 1.1), linear=(0.5, 1.0, 1.0), spline=(0.6, 2.0, 3.0)):
    rows = []
    for d in ("a", "b"):
        for m, values in dict(spline=spline, linear=linear, extrapolation=extrapolation, bridge=bridge).items():
            for g, v in zip((0.2, 1.0, 2.0), values):
                rows.append(dict(dataset=d, method=m, gap_s=g, mean=v, mad=0.1, n=5))
    return pd.DataFrame(rows)


def test_verdicts_and_crossover():
    v = comparison.occlusion_verdicts(_table()).set_index("rule").verdict.to_dict()
    # At the short gap (0.2 s) the line (0.5) beats both model fills (0.9, 1.5): the paper's claim fails there.
    assert v == {"occlusion_bridge": "holds", "occlusion_extrapolation": "fails", "occlusion_short_gaps": "fails"}
    # "holds" means the model helps, as the rule says: one model fill below the line at the short gap is enough.
    helps = comparison.occlusion_verdicts(_table(bridge=(0.4, 0.5, 0.4))).set_index("rule").verdict
    assert helps["occlusion_short_gaps"] == "holds"
    assert comparison.occlusion_verdicts(_table(extrapolation=(0.45, 0.9, 1.1))).set_index("rule").verdict[
        "occlusion_short_gaps"] == "holds"
    assert comparison.crossover(_table()).to_dict() == {"a": 1.0, "b": 1.0}
    assert np.isnan(comparison.crossover(_table(bridge=(0.9, 0.5, 1.2)))["a"])
    wins = comparison.interpolation_wins(_table())
    assert list(zip(wins.dataset, wins.gap_s, wins.interpolation)) == [("a", 0.2, "linear"), ("b", 0.2, "linear")]
    # Compared with the better interpolation: a bridge below the spline but above the line fails.
    assert comparison.occlusion_verdicts(_table(linear=(0.5, 0.4, 0.3))).verdict.iloc[0] == "fails"


def test_bad_input(eight):
    model, C = eight
    with pytest.raises(ValueError, match="does not fit"):
        occlusion.gap_starts(30, 25, 1, 0, before=7, after=5)
    with pytest.raises(ValueError, match="observed frames before"):
        occlusion.extrapolation_fill(model, C, [3], 10)
    with pytest.raises(ValueError, match="observed frames before"):
        occlusion.linear_fill(C, [len(C) - 5], 10)
    with pytest.raises(ValueError, match="each once"):
        occlusion.spline_fill(C, [100], 10, columns=[0, 0])
    with pytest.raises(ValueError, match="NaN"):
        occlusion.spline_fill(np.full((50, 2), np.nan), [10], 5)
    with pytest.raises(TypeError, match="integers"):
        occlusion.spline_fill(C, [10.5], 5)
    with pytest.raises(ValueError, match="unknown markers"):
        experiments.marker_columns(["tail"])
    with pytest.raises(ValueError, match="split"):
        experiments.marker_ground_truth("validation")
    with pytest.raises(ValueError, match="lacks columns"):
        comparison.occlusion_verdicts(pd.DataFrame(dict(dataset=["a"])))
    with pytest.raises(ValueError, match="needs the methods"):
        comparison.occlusion_verdicts(_table().query("method != 'linear'"))
