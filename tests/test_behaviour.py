"""The prototype-level behaviour model: equations 2, 3, 8, 9 (Sections 2 and 3.2)."""
import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline

from vlmm import VLMM, Prototypes, augment, collapse_repeats, predictor_error, synthesise
from vlmm.configuration import derivative, online_derivative, split
from vlmm.interpolation import MAX_INTERVAL, hermite, intervals
from vlmm.prediction import _hermite_steps, online_states


# ------------------------------------------------------------- equation 2
def test_augment_and_split(rng):
    C = rng.random((30, 4))
    F = augment(C, 10.0)
    assert F.shape == (30, 8)
    np.testing.assert_array_equal(F[:, :4], C)
    np.testing.assert_allclose(F[:, 4:], 10 * np.gradient(C, axis=0))
    C2, V2 = split(F, 10.0)
    np.testing.assert_allclose(V2, np.gradient(C, axis=0))


def test_savitzky_golay_derivative_is_exact_for_quadratics():
    t = np.arange(40.0)[:, None]
    C = 0.3 + 0.01 * t - 0.0004 * t ** 2
    np.testing.assert_allclose(derivative(C, window=7), 0.01 - 0.0008 * t, atol=1e-12)


def test_online_derivative_uses_only_the_past(rng):
    C = np.cumsum(rng.normal(size=(60, 3)), axis=0)
    E = online_derivative(C, 7)
    for t in (6, 20, 59):
        # What is known at t does not change when the future is cut off.
        np.testing.assert_allclose(online_derivative(C[:t + 1], 7)[t], E[t], atol=1e-12)
        # The oldest entry is the final centred estimate.
        np.testing.assert_allclose(E[t, 0], derivative(C, 7)[t - 3], atol=1e-12)
    assert np.isnan(E[5]).all()


# ------------------------------------------------------------- prototypes
def test_assignment_matches_brute_force(rng):
    X = np.vstack([rng.normal(loc=c, scale=0.3, size=(40, 6)) for c in rng.normal(size=(5, 6)) * 3])
    p = Prototypes(5, lam=1.0, rng=rng).fit(X)
    Y = rng.normal(size=(200, 6)) * 3
    brute = np.argmin(((Y[:, None, :] - p.vectors[None]) ** 2).sum(axis=2), axis=1)
    np.testing.assert_array_equal(p.assign(Y), brute)
    # k-means: every prototype is the mean of the frames assigned to it, none is empty.
    idx = p.assign(X)
    assert np.bincount(idx, minlength=5).min() > 0
    for j in range(5):
        np.testing.assert_allclose(p.vectors[j], X[idx == j].mean(axis=0), atol=1e-9)


def test_prototypes_are_reproducible_and_never_empty():
    X = np.repeat(np.eye(3), [50, 2, 1], axis=0)  # only 3 distinct points for 3 prototypes
    a = Prototypes(3, lam=1.0, rng=np.random.default_rng(0)).fit(X)
    b = Prototypes(3, lam=1.0, rng=np.random.default_rng(0)).fit(X)
    np.testing.assert_array_equal(a.vectors, b.vectors)
    assert np.bincount(a.assign(X), minlength=3).min() > 0


def test_collapse_repeats():
    tokens, frames = collapse_repeats(np.array([2, 2, 2, 0, 1, 1, 2]))
    assert tokens.tolist() == [2, 0, 1, 2] and frames.tolist() == [0, 3, 4, 6]
    with pytest.raises(ValueError, match="non-empty"):
        collapse_repeats([])


# ------------------------------------------------------------- equation 8
def test_equation_8_on_hand_made_prototypes():
    C = np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 4.0 + 2.0]])
    V = np.array([[1.0, 0.0], [0.0, 2.0], [0.0, 0.0]])
    # δ0 = 2·5 / (1 + 2) = 10/3;  δ1 = 2·2 / (2 + 0) = 2
    np.testing.assert_allclose(intervals(C, V), [10 / 3, 2.0])
    # Zero speed on both sides: the time is unbounded, so it is capped.
    assert intervals(C[:2], np.zeros((2, 2)))[0] == MAX_INTERVAL


def test_hermite_passes_through_the_knots_with_their_tangents(rng):
    C, V = rng.random((5, 3)), rng.normal(scale=0.05, size=(5, 3))
    frames, knots = hermite(C, V, times=None)
    spline = CubicHermiteSpline(knots, C, V)
    np.testing.assert_allclose(spline(knots), C, atol=1e-12)
    np.testing.assert_allclose(spline.derivative()(knots), V, atol=1e-12)
    np.testing.assert_allclose(frames, spline(np.arange(len(frames))), atol=1e-12)


def test_batched_hermite_equals_scipy(rng):
    Cp, Vp = rng.random((6, 3)), rng.normal(scale=0.05, size=(6, 3))
    C, Cdot = rng.random((40, 3)), rng.normal(scale=0.05, size=(40, 3))
    tokens = np.array([[2, 5, 1, 0, 3, 4, 2, 1]])
    frame = np.array([7])
    knots_C = np.vstack([C[7], Cp[tokens[0]]])
    knots_V = np.vstack([Cdot[7], Vp[tokens[0]]])
    times = np.concatenate([[0.0], np.cumsum(intervals(knots_C, knots_V))])[None]
    want = CubicHermiteSpline(times[0], knots_C, knots_V)
    for T, valid, pred in _hermite_steps(C, Cdot, frame, tokens, times, Cp, Vp, 30, np.float64):
        if valid[0]:
            np.testing.assert_allclose(pred[0], want(T), atol=1e-10)


# ------------------------------------------------------------- equation 9
def _single_prototype_model(point, lam=10.0):
    protos = Prototypes(1, lam=lam).fit(np.hstack([point[None], np.zeros((1, point.size))]))
    model = VLMM(max_memory=2, epsilon=0.0).fit([0, 0, 0])
    return protos, model


def test_predictor_error_is_zero_on_a_constant_sequence():
    c0 = np.array([0.2, 0.7, 0.5])
    protos, model = _single_prototype_model(c0)
    err = predictor_error(model, protos, np.tile(c0, (50, 1)), horizon=20, n_samples=5, rng=0)
    np.testing.assert_allclose(err.mean, 0.0, atol=1e-6)
    np.testing.assert_allclose(err.mad, 0.0, atol=1e-6)
    assert (err.count > 0).all()


def test_predictor_error_on_a_known_shift():
    # The test data sit still at c0 + s; the model's only prototype is c0, at
    # rest. A prediction starts at the observed c0 + s and reaches c0 along a
    # Hermite curve with zero tangents over MAX_INTERVAL frames (equation 8
    # divides by zero speed), then stays: the error is |s| (3u² - 2u³) with
    # u = T / MAX_INTERVAL, and exactly the shift |s| from then on.
    c0, s = np.array([0.2, 0.7, 0.5]), np.array([0.03, -0.04, 0.0])
    protos, model = _single_prototype_model(c0)
    err = predictor_error(model, protos, np.tile(c0 + s, (200, 1)), horizon=70, n_samples=3, rng=0)
    u = np.minimum(err.T / MAX_INTERVAL, 1.0)
    np.testing.assert_allclose(err.mean, np.linalg.norm(s) * (3 * u ** 2 - 2 * u ** 3), atol=1e-6)
    np.testing.assert_allclose(err.mean[err.T >= MAX_INTERVAL], 0.05, atol=1e-6)


def test_issue_pipeline_with_lam_given_at_prediction(rng):
    # The API as the issue writes it: prototypes made without λ, λ given to predictor_error.
    C = np.cumsum(rng.normal(scale=0.01, size=(120, 4)), axis=0) + 0.5
    F = augment(C, lam=10)
    protos = Prototypes(n_prototypes=6, rng=rng).fit([F])
    tokens, frames = collapse_repeats(protos.assign(F))
    model = VLMM(max_memory=3, epsilon=1e-4).fit(tokens, n_symbols=6)
    err = predictor_error(model, protos, C, lam=10, horizon=10, n_samples=4, rng=rng)
    assert np.isfinite(err.mean).all() and protos.lam is None


def test_prediction_never_sees_the_future(rng):
    from vlmm import datasets, experiments
    ds = datasets.load("silhouette", regenerate=False)
    protos = experiments.prototypes_for(ds, n_prototypes=20)
    model = VLMM(5, 1e-4).fit(experiments.token_sequences(protos, ds.train), n_symbols=20)
    C = ds.test[0].C[:240]
    state, Cdot, valid = online_states(model, protos, C)
    for t in (10, 57, 131, 239):
        s_t, c_t, v_t = online_states(model, protos, C[:t + 1])
        assert s_t[t] == state[t] and v_t[t] == valid[t]
        np.testing.assert_allclose(c_t[t], Cdot[t], atol=1e-12)


def test_synthesise_frames_and_reproducibility(rng):
    from vlmm import datasets, experiments
    ds = datasets.load("silhouette", regenerate=False)
    protos = experiments.prototypes_for(ds, n_prototypes=20)
    model = VLMM(5, 1e-4).fit(experiments.token_sequences(protos, ds.train), n_symbols=20)
    a = synthesise(model, protos, 120, rng=np.random.default_rng(5))
    b = synthesise(model, protos, 120, rng=np.random.default_rng(5))
    assert a.shape == (120, 64) and np.isfinite(a).all()
    np.testing.assert_array_equal(a, b)
    ml1 = synthesise(model, protos, 80, rng=1, mode="ml")
    ml2 = synthesise(model, protos, 80, rng=2, mode="ml")
    np.testing.assert_array_equal(ml1, ml2)
    # The trajectory starts at the first generated prototype.
    C, tokens = synthesise(model, protos, 50, rng=3, return_tokens=True)
    np.testing.assert_allclose(C[0], protos.configuration[tokens[0]])


# ------------------------------------------------------------- bad input
def test_pipeline_refuses_bad_input(rng):
    C = rng.random((30, 4))
    bad = C.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        augment(bad, 10)
    with pytest.raises(ValueError, match="lam"):
        augment(C, 0)
    with pytest.raises(ValueError, match="odd"):
        derivative(C, window=6)
    protos = Prototypes(3, lam=10.0, rng=rng).fit(augment(C, 10))
    with pytest.raises(ValueError, match="shape"):
        protos.assign(np.zeros((5, 3)))
    with pytest.raises(ValueError, match="NaN"):
        protos.assign(augment(C, 10) * np.where(np.arange(8) == 2, np.nan, 1))
    model = VLMM(2, 0.0).fit(collapse_repeats(protos.assign(augment(C, 10)))[0], n_symbols=3)
    with pytest.raises(ValueError, match="dimensions"):
        predictor_error(model, protos, rng.random((30, 5)), horizon=5)
    with pytest.raises(ValueError, match="prototypes"):
        predictor_error(model, None, C, horizon=5)
    with pytest.raises(ValueError, match="NaN"):
        predictor_error(model, protos, bad, horizon=5)
    with pytest.raises(ValueError, match="mode"):
        predictor_error(model, protos, C, horizon=5, mode="best")
    with pytest.raises(RuntimeError, match="fit"):
        Prototypes(3).assign(C)
    with pytest.raises(ValueError, match="frames"):
        Prototypes(50, lam=1.0).fit(C)
