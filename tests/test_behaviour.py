"""The prototype-level behaviour model: equations 2, 3, 8, 9 (Sections 2 and 3.2)."""
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.interpolate import CubicHermiteSpline

from vlmm import VLMM, Prototypes, PrototypeVLMM, augment, collapse_repeats, predictor_error
from vlmm.study import datasets, experiments, paper
from vlmm.configuration import derivative, online_derivative, split
from vlmm.interpolation import MAX_INTERVAL, MIN_INTERVAL, hermite, intervals
from vlmm.prediction import Continuations, chain_errors, online_tokens, predicted_frames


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


def test_savitzky_golay_coefficients_are_exact():
    from fractions import Fraction

    from scipy.signal import savgol_coeffs

    from vlmm.configuration import savgol_matrix
    for window in (3, 5, 7, 13, 31):
        M = savgol_matrix(window)
        for pos in range(window):
            np.testing.assert_allclose(M[pos], savgol_coeffs(window, 2, deriv=1, pos=pos, use="dot"), atol=1e-13)
    # The centred filter is k / Σk², each weight the float nearest the exact fraction.
    h = 6
    assert savgol_matrix(2 * h + 1)[h].tolist() == [float(Fraction(k, 2 * sum(j * j for j in range(1, h + 1))))
                                                    for k in range(-h, h + 1)]


def test_derivative_is_scipys_savitzky_golay_filter(rng):
    from scipy.signal import savgol_filter
    C = np.cumsum(rng.normal(size=(80, 5)), axis=0)
    for window in (5, 13):
        np.testing.assert_allclose(derivative(C, window), savgol_filter(C, window, 2, deriv=1, axis=0, mode="interp"),
                                   atol=1e-12)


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
    p = Prototypes(5, lam=1.0, rng=rng).fit_features(X)
    Y = rng.normal(size=(200, 6)) * 3
    brute = np.argmin(((Y[:, None, :] - p.vectors_[None]) ** 2).sum(axis=2), axis=1)
    np.testing.assert_array_equal(p.assign(Y), brute)
    # k-means: every prototype is the mean of the frames assigned to it, none is empty.
    idx = p.assign(X)
    assert np.bincount(idx, minlength=5).min() > 0
    for j in range(5):
        np.testing.assert_allclose(p.vectors_[j], X[idx == j].mean(axis=0), atol=1e-9)


def test_prototypes_are_reproducible_and_never_empty():
    X = np.repeat(np.eye(3), [50, 2, 1], axis=0)  # only 3 distinct points for 3 prototypes
    a = Prototypes(3, lam=1.0, rng=np.random.default_rng(0)).fit_features(X)
    b = Prototypes(3, lam=1.0, rng=np.random.default_rng(0)).fit_features(X)
    np.testing.assert_array_equal(a.vectors_, b.vectors_)
    assert np.bincount(a.assign(X), minlength=3).min() > 0


def test_prototypes_do_not_depend_on_the_thread_count():
    """What make (OMP_NUM_THREADS=1) and a plain Jupyter kernel (all cores) compute is the same, to the bit.

    Without a limit inside ``fit``, scikit-learn's k-means sums its centres per
    thread and the silhouettes' prototypes differ in the last bit between one
    and two threads; the prototype cache (``experiments.prototypes_for``) has
    no thread count in its key and relies on this.
    """
    import sklearn.cluster  # noqa: F401  (loads the OpenMP runtime, so that the limits below reach it)
    from threadpoolctl import threadpool_limits
    ds = datasets.load("silhouette")
    s = paper.SETTINGS["silhouette"]
    fits = []
    for threads in (1, 2):
        with threadpool_limits(limits=threads):
            fits.append(experiments.prototypes_for(ds, cache=False).vectors_)
    np.testing.assert_array_equal(fits[0], fits[1])
    assert fits[0].shape == (s.n_prototypes, 2 * ds.dim)


def test_collapse_repeats():
    tokens, frames = collapse_repeats(np.array([2, 2, 2, 0, 1, 1, 2]))
    assert tokens.tolist() == [2, 0, 1, 2] and frames.tolist() == [0, 3, 4, 6]
    with pytest.raises(ValueError, match="non-empty"):
        collapse_repeats([])


@given(st.lists(st.integers(0, 4), min_size=1, max_size=60))
def test_collapse_repeats_properties(idx):
    tokens, frames = collapse_repeats(idx)
    assert np.all(tokens[1:] != tokens[:-1])                   # no repeat survives
    assert frames[0] == 0 and np.all(np.diff(frames) > 0)
    runs = np.diff(np.append(frames, len(idx)))
    assert np.repeat(tokens, runs).tolist() == list(idx)      # expanding the runs gives the input back


@given(st.integers(1, 12), st.integers(1, 40), st.integers(0, 2**31))
def test_assign_is_the_nearest_prototype(k, n, seed):
    rng = np.random.default_rng(seed)
    protos = Prototypes.from_vectors(rng.normal(size=(k, 6)), lam=1.0)
    F = rng.normal(size=(n, 6))
    d = ((F[:, None, :] - protos.vectors_[None]) ** 2).sum(axis=2)
    got = protos.assign(F)
    # The nearest, up to exact ties.
    np.testing.assert_allclose(d[np.arange(n), got], d.min(axis=1), rtol=1e-12, atol=1e-15)


def test_ties_go_to_the_lowest_index_whatever_the_last_bit(rng):
    """The mean of two prototypes is as near one as the other: the choice must not hang on rounding."""
    from vlmm.prototypes import nearest
    rows = rng.random((3, 40))
    rows[2] += 5.0                                                      # far from both
    mid = 0.5 * (rows[0] + rows[1])
    for order in ([0, 1, 2], [2, 1, 0], [1, 2, 0]):
        want = min(i for i, o in enumerate(order) if o != 2)
        for nudge in (None, np.inf, -np.inf):                          # every value one ulp up or down
            Y = rows[order] if nudge is None else np.nextafter(rows[order], nudge)
            assert nearest(mid[None], Y)[0] == want
    # Not a tie: the nearer one, however close.
    a, b = rows[0], rows[1]
    assert nearest((0.5 + 1e-6) * a[None] + (0.5 - 1e-6) * b[None], np.array([b, a]))[0] == 1


def test_choices_among_equal_values_do_not_hang_on_rounding(rng):
    from vlmm import _ties
    v = np.array([2.0, 1.0, 1.0, 3.0, 1.5])
    for _ in range(50):                                            # sums in another order: relative 1e-15 noise
        noisy = v * (1 + 1e-15 * rng.standard_normal(v.size))
        assert _ties.argmin(noisy) == 1 and _ties.argmax(-noisy) == 1 and _ties.argmax(noisy) == 3
    assert _ties.argmin([1.0, 1.0 + 1e-6]) == 0 and _ties.argmin([1.0 + 1e-6, 1.0]) == 1   # not ties
    # Infinities and NaN as numpy treats them.
    for v in ([0.1, 0.5, np.inf], [np.inf, np.inf], [1.0, np.nan, 0.5], [np.nan, np.nan], [3.0, -np.inf, -np.inf]):
        assert (_ties.argmin(v), _ties.argmax(v)) == (np.argmin(v), np.argmax(v)), v
    rows = np.array([[3.0, 1.0], [np.inf, np.inf], [np.nan, 1.0]])
    np.testing.assert_array_equal(_ties.argmin(rows, axis=1), np.argmin(rows, axis=1))


def test_prototypes_to_dict_round_trip(rng):
    p = Prototypes(4, lam=3.0, window=5, rng=rng).fit_features(rng.normal(size=(60, 6)))
    q = Prototypes.from_dict(p.to_dict())
    np.testing.assert_array_equal(q.vectors_, p.vectors_)
    assert (q.lam, q.window) == (3.0, 5)
    with pytest.raises(ValueError, match="vlmm-prototypes"):
        Prototypes.from_dict({"format": "other"})


# ------------------------------------------------------------- equation 8
def test_equation_8_on_hand_made_prototypes():
    C = np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 4.0 + 2.0]])
    V = np.array([[1.0, 0.0], [0.0, 2.0], [0.0, 0.0]])
    # δ0 = 2·5 / (1 + 2) = 10/3;  δ1 = 2·2 / (2 + 0) = 2
    np.testing.assert_allclose(intervals(C, V), [10 / 3, 2.0])
    # Zero speed on both sides: the time is unbounded, so it is capped.
    assert intervals(C[:2], np.zeros((2, 2)))[0] == MAX_INTERVAL


@given(st.lists(st.floats(-1, 1), min_size=4, max_size=4), st.lists(st.floats(-1, 1), min_size=4, max_size=4),
       st.floats(1e-3, 2.0), st.floats(0.1, 10.0))
def test_equation_8_properties(c0, c1, s0, scale):
    C = np.array([c0[:2], c1[:2]])
    V = np.array([c0[2:], c1[2:]]) * s0
    d = intervals(C, V)[0]
    assert MIN_INTERVAL <= d <= MAX_INTERVAL
    assert d == pytest.approx(intervals(C[::-1], V[::-1])[0])            # the same both ways
    speeds = np.linalg.norm(V[0]) + np.linalg.norm(V[1])
    raw = 2 * np.linalg.norm(C[1] - C[0]) / speeds if speeds > 0 else np.inf
    if MIN_INTERVAL < raw < MAX_INTERVAL:
        assert d == pytest.approx(raw, rel=1e-12)
        # Constant acceleration: moving s times faster takes s times less time.
        assert intervals(C, V * scale)[0] == pytest.approx(np.clip(raw / scale, MIN_INTERVAL, MAX_INTERVAL))


def test_hermite_passes_through_the_knots_with_their_tangents(rng):
    C, V = rng.random((5, 3)), rng.normal(scale=0.05, size=(5, 3))
    frames, knots = hermite(C, V, times=None)
    spline = CubicHermiteSpline(knots, C, V)
    np.testing.assert_allclose(spline(knots), C, atol=1e-12)
    np.testing.assert_allclose(spline.derivative()(knots), V, atol=1e-12)
    np.testing.assert_allclose(frames, spline(np.arange(len(frames))), atol=1e-12)


def test_compiled_hermite_equals_scipy(rng):
    Cp, Vp = rng.random((6, 3)), rng.normal(scale=0.05, size=(6, 3))
    C, Cdot = rng.random((40, 3)), rng.normal(scale=0.05, size=(40, 3))
    # Two chains from frames 7 and 30; the second runs out of ground truth, then of knots.
    tokens = np.array([[2, 5, 1, 0, 3, 4, 2, 1], [4, 4, 0, 1, 1, 1, 1, 1]])
    frame = np.array([7, 30])
    times = []
    for c in range(2):
        knots_C = np.vstack([C[frame[c]], Cp[tokens[c]]])
        knots_V = np.vstack([Cdot[frame[c]], Vp[tokens[c]]])
        times.append(np.concatenate([[0.0], np.cumsum(intervals(knots_C, knots_V))]))
    times = np.array(times)
    times[1, 4:] = times[1, 3]  # padding after the fourth knot: no time
    cont = Continuations(frame, Cdot, tokens, times)
    pred = predicted_frames(C, cont, Cp, Vp, 30)
    err = chain_errors(C, cont, Cp, Vp, 30)
    for c in range(2):
        S = 8 if c == 0 else 3
        want = CubicHermiteSpline(times[c, :S + 1], np.vstack([C[frame[c]], Cp[tokens[c, :S]]]),
                                  np.vstack([Cdot[frame[c]], Vp[tokens[c, :S]]]))
        for T in range(1, 31):
            if T <= times[c, S]:
                np.testing.assert_allclose(pred[c, T - 1], want(T), atol=1e-6)   # float32 inside
                if frame[c] + T < 40:
                    assert err[c, T - 1] == pytest.approx(np.linalg.norm(want(T) - C[frame[c] + T]), abs=1e-6)
                else:
                    assert np.isnan(err[c, T - 1])
            else:
                assert np.isnan(pred[c, T - 1]).all() and np.isnan(err[c, T - 1])


_KERNEL_CASE = """
import numpy as np
from vlmm.prediction import Continuations, chain_errors
from vlmm.study import paper


def errors():
    rng = np.random.default_rng(5)
    C, Cdot = rng.random((300, 39)), rng.normal(size=(300, 39))
    Cp, Vp = rng.random((20, 39)), rng.normal(size=(20, 39))
    tokens = rng.integers(0, 20, size=(400, 12))
    times = np.hstack([np.zeros((400, 1)), np.cumsum(rng.uniform(1, 9, size=(400, 12)), axis=1)])
    return chain_errors(C, Continuations(rng.integers(0, 250, 400), Cdot, tokens, times), Cp, Vp, 60)
"""


def test_compiled_errors_do_not_depend_on_the_compile_target(tmp_path):
    """The kernel's sums are in a fixed order, so numba's generic x86-64 target gives the same bits as the host's."""
    import os
    import subprocess
    import sys
    scope = {}
    exec(_KERNEL_CASE, scope)                                   # compiled for this CPU (numba's cache)
    host = scope["errors"]()
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), NUMBA_CPU_NAME="generic")
    subprocess.run([sys.executable, "-c", _KERNEL_CASE + "\nimport sys\nnp.save(sys.argv[1], errors())\n",
                    str(tmp_path / "generic.npy")], check=True, env=env)
    assert np.isfinite(host).any()
    assert host.tobytes() == np.load(tmp_path / "generic.npy").tobytes()



def _interpreted(monkeypatch):
    """Every numba kernel of :mod:`vlmm.prediction` swapped for the Python function it compiles (``py_func``)."""
    from numba.extending import is_jitted

    from vlmm import prediction
    kernels = {name: f for name, f in vars(prediction).items() if is_jitted(f)}
    for name, f in kernels.items():
        monkeypatch.setattr(prediction, name, f.py_func)
    return kernels


def test_compiled_kernels_compute_what_their_python_says(rng, monkeypatch):
    """The kernels as compiled and as written give the same predictions, errors and joined rows.

    d = 11 is not a multiple of the kernel's lanes; some chains run out of knots (padding: no time) or of
    ground truth before the horizon.
    """
    from numba.extending import is_jitted

    from vlmm import prediction
    d, n, horizon = 11, 60, 25
    C, Cdot = rng.random((n, d)), rng.normal(scale=0.05, size=(n, d))
    Cp, Vp = rng.random((7, d)), rng.normal(scale=0.05, size=(7, d))
    tokens = rng.integers(0, 7, size=(30, 6))
    steps = rng.uniform(0.5, 6.0, size=(30, 6)) * (rng.random((30, 6)) > 0.2)   # some knots padding
    cont = Continuations(rng.integers(0, n, 30), Cdot, tokens, np.hstack([np.zeros((30, 1)), np.cumsum(steps, 1)]))
    a, b = rng.integers(0, 9, size=(12, 5)), rng.integers(0, 9, size=(12, 4))
    a_length, b_length = rng.integers(0, 6, 12), rng.integers(0, 5, 12)
    a_length[0] = b_length[0] = 0                                                # nothing at all: b[0, 0]

    def run():
        return (chain_errors(C, cont, Cp, Vp, horizon), predicted_frames(C, cont, Cp, Vp, horizon),
                predicted_frames(C, cont, Cp, Vp, horizon, beyond_data=False),
                *prediction.join_rows(a, a_length, b, b_length))

    compiled = run()
    kernels = _interpreted(monkeypatch)
    assert len(kernels) == 2 and not any(is_jitted(f) for f in vars(prediction).values())
    python = run()
    assert np.isnan(compiled[0]).any() and np.isfinite(compiled[0]).any() and np.isnan(compiled[2]).any()
    for c, p in zip(compiled[:3], python[:3]):
        np.testing.assert_array_equal(np.isnan(c), np.isnan(p))
        np.testing.assert_allclose(c, p, rtol=1e-5, atol=1e-6)      # float32 arithmetic, in another order of casts
    joined, total = compiled[3:]
    np.testing.assert_array_equal(joined, python[3])
    np.testing.assert_array_equal(total, a_length + b_length)
    for i in range(12):
        row = a[i, :a_length[i]].tolist() + b[i, :b_length[i]].tolist()
        assert joined[i].tolist() == row + [row[-1] if row else b[i, 0]] * (joined.shape[1] - len(row))


def test_prediction_error_as_a_table():
    from vlmm import PredictionError
    err = PredictionError(T=np.arange(1, 4), mean=np.array([0.1, 0.2, 0.4]), mad=np.full(3, 0.01),
                          count=np.full(3, 7))
    frame = err.to_frame(dataset="toy", model="m")
    assert frame.columns.tolist() == ["dataset", "model", "T", "mean", "mad", "count"]
    assert frame.dataset.tolist() == ["toy"] * 3 and frame["mean"].tolist() == [0.1, 0.2, 0.4]
    assert err.overall == pytest.approx(0.7 / 3)


# ------------------------------------------------------------- equation 9
def _single_prototype_model(point, lam=10.0):
    protos = Prototypes.from_vectors(np.hstack([point[None], np.zeros((1, point.size))]), lam=lam)
    return PrototypeVLMM.from_parts(protos, VLMM(max_memory=2, epsilon=0.0).fit([0, 0, 0]))


def test_predictor_error_is_zero_on_a_constant_sequence():
    c0 = np.array([0.2, 0.7, 0.5])
    model = _single_prototype_model(c0)
    err = predictor_error(model, np.tile(c0, (50, 1)), horizon=20, n_samples=5, rng=0)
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
    model = _single_prototype_model(c0)
    err = predictor_error(model, np.tile(c0 + s, (200, 1)), horizon=70, n_samples=3, rng=0)
    u = np.minimum(err.T / MAX_INTERVAL, 1.0)
    np.testing.assert_allclose(err.mean, np.linalg.norm(s) * (3 * u ** 2 - 2 * u ** 3), atol=1e-6)
    np.testing.assert_allclose(err.mean[err.T >= MAX_INTERVAL], 0.05, atol=1e-6)
    # predict() continues past the end of the data, along the same curve.
    fut = model.predict(np.tile(c0 + s, (10, 1)), horizon=70, n_samples=2, rng=0)
    np.testing.assert_allclose(np.linalg.norm(fut - c0 - s, axis=2), np.tile(err.mean, (2, 1)), atol=1e-6)


def test_built_from_parts_is_the_low_level_pipeline(rng):
    # augment -> Prototypes -> collapse_repeats -> VLMM by hand, then wrapped: ready without fit.
    C = np.cumsum(rng.normal(scale=0.01, size=(120, 4)), axis=0) + 0.5
    protos = Prototypes(n_prototypes=6, lam=10, rng=rng).fit_features([augment(C, lam=10)])
    tokens, _ = collapse_repeats(protos.assign(protos.augment(C)))
    token_model = VLMM(max_memory=3, epsilon=1e-4).fit(tokens, n_symbols=6)
    model = PrototypeVLMM.from_parts(protos, token_model)
    assert model.vlmm_ is token_model and (model.max_memory, model.epsilon) == (3, 1e-4)
    assert (model.max_memory_, model.epsilon_) == (3, 1e-4) and model.prototypes is protos
    err = predictor_error(model, C, horizon=10, n_samples=4, rng=rng)
    assert np.isfinite(err.mean).all()
    # The same as fitting the model on the data with these prototypes.
    fitted = PrototypeVLMM(prototypes=protos, max_memory=3, epsilon=1e-4).fit(C)
    assert fitted.vlmm_.to_dict() == token_model.to_dict()
    # fit refits M_p with the same settings and prototypes: here the same data, so the same model.
    assert model.fit(C).vlmm_.to_dict() == token_model.to_dict()
    with pytest.raises(TypeError, match="vlmm must be a vlmm.VLMM"):
        PrototypeVLMM.from_parts(protos, "M_p")
    with pytest.raises(ValueError, match="not fitted"):
        PrototypeVLMM.from_parts(protos, VLMM(3))
    with pytest.raises(ValueError, match="symbols"):
        PrototypeVLMM.from_parts(protos, VLMM(1, 0.0).fit([0, 7]))
    with pytest.raises(ValueError, match="lam=3"):
        PrototypeVLMM(prototypes=protos, lam=3).fit(C)
    with pytest.raises(ValueError, match="λ"):
        PrototypeVLMM(prototypes=Prototypes(6, rng=rng).fit_features([augment(C, lam=10)])).fit(C)


@pytest.fixture(scope="module")
def silhouette_model():
    ds = datasets.load("silhouette", regenerate=False)
    protos = experiments.prototypes_for(ds, n_prototypes=20)
    return ds, PrototypeVLMM(prototypes=protos, max_memory=5, epsilon=1e-4).fit(ds.train)


def test_prediction_never_sees_the_future(silhouette_model):
    ds, model = silhouette_model
    C = ds.test[0].C[:240]
    state = model.online_states(online_tokens(model.prototypes_, C))
    full = model.continuations(C, horizon=5, n_samples=1, mode="ml")
    for t in (10, 57, 131, 239):
        part = online_tokens(model.prototypes_, C[:t + 1])
        assert model.online_states(part)[t] == state[t]
        row = np.flatnonzero(full.frame == t)[0]
        np.testing.assert_allclose(part.Cdot[t], full.Cdot[t], atol=1e-12)
        # What is predicted at t is the same whether or not the future was there.
        np.testing.assert_allclose(model.extrapolate(C[:t + 1], 5),
                                   model.predict(C[:t + 1], 5, n_samples=1, mode="ml")[0])
        assert full.tokens[row, 0] == model.continuations(C[:t + 1], 5, 1, mode="ml").tokens[-1, 0]


def test_generation_frames_and_reproducibility(silhouette_model):
    ds, model = silhouette_model
    a = model.generate(120, rng=np.random.default_rng(5))
    np.testing.assert_array_equal(a, model.generate(120, rng=np.random.default_rng(5)))
    assert a.shape == (120, 64) and np.isfinite(a).all()
    np.testing.assert_array_equal(model.generate(80, rng=1, mode="ml"), model.generate(80, rng=2, mode="ml"))
    # The trajectory starts at the first generated prototype and passes every knot.
    C, knots = model.generate(50, rng=3, return_knots=True)
    P = model.prototypes_
    np.testing.assert_allclose(C[0], P.configuration[knots.tokens[0]])
    assert knots.times[0] == 0 and np.all(np.diff(knots.times) > 0) and knots.times[-1] >= 49
    spline = CubicHermiteSpline(knots.times, P.configuration[knots.tokens], P.velocity[knots.tokens])
    np.testing.assert_allclose(C, spline(np.arange(50)), atol=1e-12)
    # generate_knots: the same draws, so the same knots, without the frames.
    only = model.generate_knots(50, rng=3)
    np.testing.assert_array_equal(only.tokens, knots.tokens)
    np.testing.assert_array_equal(only.times, knots.times)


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
    protos = Prototypes(3, lam=10.0, rng=rng).fit_features(augment(C, 10))
    with pytest.raises(ValueError, match="shape"):
        protos.assign(np.zeros((5, 3)))
    with pytest.raises(ValueError, match="NaN"):
        protos.assign(augment(C, 10) * np.where(np.arange(8) == 2, np.nan, 1))
    with pytest.raises(ValueError, match="fit"):
        Prototypes(3).assign(C)
    with pytest.raises(ValueError, match="frames"):
        Prototypes(50, lam=1.0).fit(C)
    with pytest.raises(ValueError, match="n_prototypes and lam"):
        PrototypeVLMM(max_memory=3).fit(C)


def test_repeated_continuations_are_computed_once_and_alike():
    """chain_errors and predicted_frames run the kernel once per distinct chain (continuations of a model that
    hardly branches repeat each other): every chain's rows are those it gets computed on its own, bit for bit,
    whether it repeats another chain in full, only up to the horizon (different beyond it) or not at all."""
    rng = np.random.default_rng(11)
    C, Cdot = rng.random((120, 6)), rng.normal(size=(120, 6))
    Cp, Vp = rng.random((9, 6)), rng.normal(size=(9, 6))
    tokens = rng.integers(0, 9, size=(40, 10))
    times = np.hstack([np.zeros((40, 1)), np.cumsum(rng.uniform(1, 6, size=(40, 10)), axis=1)])
    frame = rng.integers(0, 90, 40)
    pick = rng.integers(0, 40, 200)   # 200 chains drawn from 40: most repeat another
    frame, tokens, times = frame[pick], tokens[pick], times[pick]
    tokens[::7, -1] = (tokens[::7, -1] + 1) % 9   # the same up to the horizon, not beyond it
    times[::5] += 1e-9                             # nearly the same: distinct
    cont = Continuations(frame, Cdot, tokens, times)
    err, pred = chain_errors(C, cont, Cp, Vp, 25), predicted_frames(C, cont, Cp, Vp, 25, beyond_data=False)
    for c in range(200):
        one = Continuations(frame[c:c + 1], Cdot, tokens[c:c + 1], times[c:c + 1])
        assert np.array_equal(err[c], chain_errors(C, one, Cp, Vp, 25)[0], equal_nan=True)
        assert np.array_equal(pred[c], predicted_frames(C, one, Cp, Vp, 25, beyond_data=False)[0], equal_nan=True)
