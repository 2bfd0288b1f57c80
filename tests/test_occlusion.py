"""Occlusion filling (vlmm.occlusion): exact fills, the ground truth regenerated, the rules, bad input."""
import numpy as np
import pandas as pd
import pytest

from vlmm import PrototypeVLMM, occlusion
from vlmm.study import datasets
from vlmm.study.data import markers
from vlmm import motion
from vlmm.prediction import predicted_frames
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
    # The model's own lookup from the same draws: k = 1 is the bridge; k = every sample, the mean of all of
    # them joined at the far end as the bridge is; one set of draws gives the bridge and the lookup alike.
    np.testing.assert_array_equal(occlusion.model_lookup_fill(model, C, starts, 25, n_samples=20, rng=3, match=5, k=1),
                                  bridge)
    cont = model.continuations(C, 30, 20, np.random.default_rng(3), mode="stochastic", frames=starts - 1,
                               beyond_data=True)
    P = model.prototypes_
    pred = predicted_frames(C, cont, P.configuration, P.velocity, 30).reshape(starts.size, 20, 30, C.shape[1])
    mean = pred.mean(axis=1)
    w = (lambda u: u * u * (3 - 2 * u))(np.arange(1, 26) / 26)
    by_hand = mean[:, :25] + w[None, :, None] * (C[starts + 25] - mean[:, 25])[:, None]
    np.testing.assert_allclose(occlusion.model_lookup_fill(model, C, starts, 25, n_samples=20, rng=3, match=5, k=20),
                               by_hand, rtol=1e-12, atol=1e-12)
    both = occlusion.bridge_fills(model, C, starts, 25, None, 20, np.random.default_rng(3), 5, occlusion.LOOKUP_K)
    np.testing.assert_array_equal(both["bridge"], bridge)
    np.testing.assert_array_equal(both["model_lookup"], occlusion.model_lookup_fill(model, C, starts, 25, n_samples=20,
                                                                                     rng=3, match=5))
    with pytest.raises(ValueError, match="k=21 but only n_samples=20"):
        occlusion.model_lookup_fill(model, C, starts, 25, n_samples=20, rng=3, match=5, k=21)


def test_on_a_regular_motion_the_bridge_beats_the_line_on_long_gaps(eight):
    model, C = eight
    table, errors = occlusion.occlusion_errors(model, [C], 25, gaps_s=(2.0,), n_gaps=30, rng=np.random.default_rng(4),
                                               n_samples=30)
    assert list(table.method) == [*occlusion.METHODS, "hermite", "hold", "velocity", "model_lookup",
                                  "oracle_sample"] and (table.n == 30).all()
    mean = table.set_index("method")["mean"]
    assert mean["bridge"] < 0.7 * mean["linear"]
    # The truth-picked continuation bounds the bridge's choice among the same continuations.
    assert mean["oracle_sample"] <= mean["bridge"]
    assert (errors[("oracle_sample", 2.0)] <= errors[("bridge", 2.0)] + 1e-12).all()
    assert errors[("bridge", 2.0)].shape == (30,)
    # With the training data and a first-order model, the same-information and causal baselines join in, on
    # the same gaps; without overlap, fewer gaps fit (each with its frames either side).
    first = PrototypeVLMM(prototypes=model.prototypes_, max_memory=1, epsilon=0.0).fit(eight_train(model))
    table, errors = occlusion.occlusion_errors(model, [C], 25, gaps_s=(2.0,), n_gaps=30, rng=np.random.default_rng(4),
                                               n_samples=10, train=eight_train(model), first_order=first,
                                               columns=[0], overlap=False)
    assert set(table.method) == set(occlusion.ALL_METHODS)
    n = int(table.n.iloc[0])
    assert (table.n == n).all() and n < 30 and all(e.shape == (n,) for e in errors.values())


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


def _paired(bridge=((0.9, 0.8, 1.1), (0.5, 0.4, 0.6), (0.4, 0.3, 0.5)), extrapolation=((1.5, 1.2, 1.9), (0.9, 0.7, 1.2),
            (0.7, 0.6, 0.8))):
    """fig13_occlusion_paired.csv rows at gaps 0.2, 1 and 2 s for cases a and b: ``bridge`` and ``extrapolation``
    the (ratio, low, high) against their best baseline; a second, weaker baseline beside each."""
    rows = []
    for d in ("a", "b"):
        for model, values, baselines in (("bridge", bridge, ("lookup", "spline")),
                                         ("extrapolation", extrapolation, ("velocity", "hold"))):
            for g, (ratio, low, high) in zip((0.2, 1.0, 2.0), values):
                rows.append(dict(dataset=d, gap_s=g, model=model, baseline=baselines[0], ratio=ratio, low=low,
                                 high=high, n=10, model_mean=ratio, baseline_mean=1.0))
                rows.append(dict(dataset=d, gap_s=g, model=model, baseline=baselines[1], ratio=0.1, low=0.05,
                                 high=0.2, n=10, model_mean=ratio, baseline_mean=9.0))
    return pd.DataFrame(rows)


def test_verdicts_and_crossover():
    v = comparison.occlusion_verdicts(_paired()).set_index("rule")
    # Against its best baseline (the lowest mean, not the weaker one beside it): the bridge's intervals at 1 and 2 s
    # lie below 1 (holds); at 0.2 s the interval straddles 1 (inconclusive); the extrapolation's 1 s interval
    # straddles 1 (inconclusive).
    assert v.verdict.to_dict() == {"occlusion_bridge": "holds", "occlusion_extrapolation": "inconclusive",
                                   "occlusion_short_gaps": "inconclusive"}
    assert "a 1 s: against lookup 0.500 [0.400, 0.600]" in v.loc["occlusion_bridge", "values"]
    worse = comparison.occlusion_verdicts(_paired(bridge=((1.3, 1.1, 1.5), (0.5, 0.4, 0.6), (1.2, 1.05, 1.4))))
    assert worse.set_index("rule").verdict[["occlusion_bridge", "occlusion_short_gaps"]].tolist() == ["fails", "fails"]
    assert comparison.occlusion_verdicts(_paired(extrapolation=((0.5, 0.4, 0.6), (0.8, 0.7, 0.9), (0.7, 0.6, 0.8)))
                                         ).set_index("rule").verdict["occlusion_extrapolation"] == "holds"
    with pytest.raises(ValueError, match="no bridge rows"):
        comparison.occlusion_verdicts(_paired().query("model != 'bridge'"))
    # The model's own lookup is judged as the bridge is, against the same-information baselines only (a row
    # against the bridge itself, with a lower mean, is not its baseline).
    own = _paired().query("model == 'bridge'").assign(model="model_lookup")
    against_bridge = own.assign(baseline="bridge", ratio=2.0, low=1.5, high=2.5, baseline_mean=0.1)
    v = comparison.occlusion_verdicts(pd.concat([_paired(), own, against_bridge])).set_index("rule")
    assert v.verdict["occlusion_model_lookup"] == "holds" and "bridge" not in v.loc["occlusion_model_lookup", "values"]
    assert "occlusion_model_lookup" not in set(comparison.occlusion_verdicts(_paired()).rule)
    assert comparison.crossover(_table()).to_dict() == {"a": 1.0, "b": 1.0}
    assert np.isnan(comparison.crossover(_table(bridge=(0.9, 0.5, 1.2)))["a"])
    wins = comparison.interpolation_wins(_table())
    assert list(zip(wins.dataset, wins.gap_s, wins.interpolation)) == [("a", 0.2, "linear"), ("b", 0.2, "linear")]


def test_paired_ratio_and_pairs():
    from vlmm.study import uncertainty
    rng = np.random.default_rng(3)
    b = rng.uniform(1, 2, 40)
    r = uncertainty.paired_ratio(0.5 * b + rng.normal(0, 0.01, 40), b, rng=1)
    assert abs(r["ratio"] - 0.5) < 0.01 and r["low"] < r["ratio"] < r["high"] and r["high"] < 0.52 and r["n"] == 40
    assert uncertainty.paired_ratio(b, b, rng=0)["low"] == 1.0          # the same errors: the ratio is exactly 1
    with pytest.raises(ValueError, match="same cases"):
        uncertainty.paired_ratio(b, b[:3])
    errors = {(m, 1.0): b * f for m, f in (("bridge", 0.5), ("extrapolation", 0.8), ("lookup", 1.0), ("hold", 2.0))}
    table = uncertainty.occlusion_pairs(errors, "case", n_boot=100)
    assert list(zip(table.model, table.baseline)) == [("bridge", "lookup"), ("extrapolation", "hold")]
    np.testing.assert_allclose(table.ratio, [0.5, 0.4])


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


def eight_train(model):
    """The training part of the figure of eight the ``eight`` fixture's model learned from."""
    return toy.figure_eight()[:3000]


def test_hermite_hold_and_velocity_fills():
    t = np.arange(40.0)[:, None]
    C = np.hstack([2.0 + 0.1 * t, (t - 20) ** 2 / 100])
    starts = np.array([10, 25])
    # A straight line is exactly what Hermite and constant velocity continue; a parabola nearly so for Hermite.
    np.testing.assert_allclose(occlusion.hermite_fill(C, starts, 5, [0], span=4)[:, :, 0],
                               C[starts[:, None] + np.arange(5), 0])
    np.testing.assert_allclose(occlusion.velocity_fill(C, starts, 5, [0], span=4)[:, :, 0],
                               C[starts[:, None] + np.arange(5), 0])
    assert np.abs(occlusion.hermite_fill(C, starts, 5, [1], span=2)[:, :, 0]
                  - C[starts[:, None] + np.arange(5), 1]).max() < 0.02
    np.testing.assert_array_equal(occlusion.hold_fill(C, starts, 3)[1], np.tile(C[24], (3, 1)))
    with pytest.raises(ValueError, match="span must be >= 2"):
        occlusion.hermite_fill(C, starts, 5, span=1)


def test_lookup_finds_the_training_stretch_and_joins_the_data():
    rng = np.random.default_rng(0)
    train = np.cumsum(rng.normal(size=(300, 3)), axis=0)
    C = train[100:160].copy()                   # the test sequence is a stretch of training: the lookup is exact
    filled = occlusion.lookup_fill([train], C, [20], 10, columns=[1, 2], k=1, context=4)
    np.testing.assert_allclose(filled[0], C[20:30, 1:], atol=1e-9)
    # k > 1 averages; the residual blend makes the fill meet the frames either side.
    shifted = C + 5.0
    f = occlusion.lookup_fill([train], shifted, [20], 10, k=3, context=4)
    assert f.shape == (1, 10, 3) and np.abs(f[0, 0] - shifted[19]).max() < np.abs(f[0, 5] - shifted[19]).max() + 5
    with pytest.raises(ValueError, match="k=999"):
        occlusion.lookup_fill([train], C, [20], 10, k=999, context=4)
    with pytest.raises(ValueError, match="frames a gap"):
        occlusion.lookup_fill([train[:10]], C, [20], 10, k=1, context=4)


def test_ridge_regresses_hidden_on_visible_columns():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(500, 2))
    train = np.hstack([X, X @ [[2.0], [-1.0]]])           # column 2 = 2 x0 - x1
    C = np.hstack([X[:50], X[:50] @ [[2.0], [-1.0]]])
    np.testing.assert_allclose(occlusion.ridge_fill([train], C, [10], 5, [2])[0, :, 0], C[10:15, 2], atol=1e-3)
    with pytest.raises(ValueError, match="needs visible columns"):
        occlusion.ridge_fill([train], C, [10], 5, [0, 1, 2])


def test_gaps_without_overlap_keep_their_frames_either_side_apart():
    for seed in range(20):
        s = occlusion.gap_starts(500, 30, 100, np.random.default_rng(seed), before=5, after=7, overlap=False)
        assert s.size == 500 // 42 and s.min() >= 5 and s.max() + 37 <= 500 and (np.diff(s) >= 42).all()


#: sha256 of the occlusion rules' text and settings, pinned on 2026-12-17 before the amended rules (the best
#: fill with the same information, gaps that do not overlap, paired intervals) were first run (notebook 11, now chapter 14).
RULES_DIGEST = "b5cac060207193ad"


def test_the_occlusion_rules_are_pinned():
    import hashlib
    text = repr((comparison.OCCLUSION_RULES, comparison.LONG_S, comparison.SHORT_S, occlusion.SAME_INFORMATION,
                 occlusion.CAUSAL, occlusion.LOOKUP_K, occlusion.MATCH_S, occlusion.GAPS_S))
    assert hashlib.sha256(text.encode()).hexdigest()[:16] == RULES_DIGEST
