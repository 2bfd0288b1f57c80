"""The checkers of the graded exercises: a student's function against the library on hidden cases.

Every checker takes the student's function, draws its cases from
``numpy.random.default_rng`` with a fixed seed (the same cases on every run,
none of them shown in the chapters), calls the function on a copy of each
input and compares the result with the library's (``np.allclose`` at the
tolerance each checker states, or exact equality for sets and indices). On
the first mismatch it raises ``AssertionError`` saying which case failed,
with its input, the expected and the returned value and a hint. An exception
raised by the student's function is reported the same way, except
``NotImplementedError``, which is passed on unchanged so that a chapter can
show the checker's call before the function is written.
"""
import numpy as np

from ..configuration import augment
from ..interpolation import MAX_INTERVAL, MIN_INTERVAL, intervals
from ..prediction import FrameErrors
from ..prototypes import collapse_repeats
from ..structured import key_prototypes, template_likelihood, template_posterior
from ..vlmm import VLMM

N_CASES = 20
RTOL, ATOL = 1e-6, 1e-9


def _show(value):
    """A short, stable text of an input or a result."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = float(value) if value.dtype.kind in "fiu" else value.item()
    if isinstance(value, np.ndarray):
        return np.array2string(value, precision=4, threshold=40, edgeitems=4, max_line_width=100)
    if isinstance(value, (list, tuple)) and value and isinstance(value[0], np.ndarray):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, str):
        return value
    return repr(value)


def _require_callable(fn, name):
    if not callable(fn):
        raise TypeError(f"check_{name} takes your function itself, e.g. check_{name}({name}); "
                        f"got {type(fn).__name__} {fn!r:.60}")


def _call(fn, name, k, args, inputs, hint):
    """The student's result on case k, or an AssertionError saying what it raised."""
    try:
        return fn(*args)
    except NotImplementedError:
        raise
    except Exception as exc:
        raise AssertionError(f"{name} raised {type(exc).__name__} on hidden case {k} of {N_CASES}: {exc}\n"
                             f"  input:    {inputs}\n"
                             f"  hint: {hint}") from exc


def _fail(name, k, inputs, expected, got, hint):
    raise AssertionError(f"{name} is wrong on hidden case {k} of {N_CASES}.\n"
                         f"  input:    {inputs}\n"
                         f"  expected: {_show(expected)}\n"
                         f"  got:      {_show(got)}\n"
                         f"  hint: {hint}")


def _as_array(got, name, k, inputs, shape, hint, dtype=float):
    try:
        arr = np.asarray(got, dtype=dtype)
    except (TypeError, ValueError):
        _fail(name, k, inputs, f"an array of shape {shape}", got, hint)
    if arr.shape != shape:
        _fail(name, k, inputs, f"an array of shape {shape}", f"shape {arr.shape}: {_show(arr)}", hint)
    return arr


def _close(name, k, inputs, expected, got, hint, equal_nan=False):
    shape = np.shape(expected)
    arr = _as_array(got, name, k, inputs, shape, hint)
    if not np.allclose(arr, expected, rtol=RTOL, atol=ATOL, equal_nan=equal_nan):
        _fail(name, k, inputs, expected, arr, hint)


def _passed(name):
    print(f"{name}: all {N_CASES} hidden cases pass.")


# ---------------------------------------------------------------- chapter 00
def check_delta_h(delta_h, rng=0):
    """Check ``delta_h(x, context)``, ΔH(aw, w) of equation 5 in nats, against :class:`vlmm.VLMM`.

    The student's function takes the training tokens ``x`` (a list of int)
    and a context ``aw`` (a tuple of int, oldest token first, length >= 1) and
    returns ΔH(aw, w) with w = aw without its oldest token, counted as the
    library counts (:mod:`vlmm.vlmm`): v(u) is the number of positions that u
    immediately precedes, v0 = len(x). Compared with ``context_table()``'s
    ``delta_h`` of a VLMM fitted at ε = 0, to a relative tolerance of 1e-6.
    """
    name = "delta_h"
    _require_callable(delta_h, name)
    hint = ("ΔH(aw, w) = P̂(aw) Σ_a' P̂(a'|aw) ln(P̂(a'|aw) / P̂(a'|w)), with P̂(aw) = v(aw)/v0, "
            "P̂(a'|u) = v(ua')/v(u) (equation 6), the natural logarithm, and w = context[1:] "
            "(drop the oldest token); for a one-token context w is empty and P̂(a'|w) = v(a')/v0.")
    rng = np.random.default_rng(rng)
    for k in range(1, N_CASES + 1):
        n_symbols = int(rng.integers(2, 5))
        x = rng.integers(0, n_symbols, int(rng.integers(15, 50)))
        depth = int(rng.integers(1, 4))
        table = VLMM(max_memory=depth, epsilon=0.0).fit(x).context_table()
        rows = table[table["depth"] == depth]
        row = rows.iloc[int(rng.integers(len(rows)))]
        context = tuple(int(a) for a in row["memory"])
        inputs = f"x = {x.tolist()}, context = {context}"
        got = _call(delta_h, name, k, (x.tolist(), context), inputs, hint)
        _close(name, k, inputs, float(row["delta_h"]), got, hint)
    _passed(name)


# ---------------------------------------------------------------- chapter 01
def check_augment(augment_fn, rng=1):
    """Check ``augment(C, lam)``, F_t = (C_t, λ Ċ_t) of equation 2, against :func:`vlmm.configuration.augment`.

    Ċ_t is the central difference (C_{t+1} - C_{t-1}) / 2, and at the first
    and last frame the one-sided difference (``window=None``). Inputs: C of
    shape (n_frames, d) with 2 <= n_frames <= 12, 1 <= d <= 4, and λ > 0;
    the result has shape (n_frames, 2 d). Relative tolerance 1e-6.
    """
    name = "augment"
    _require_callable(augment_fn, name)
    hint = ("F_t = (C_t, λĊ_t): the d columns of C, then λ times the d columns of Ċ, side by side. "
            "Ċ_t = (C_{t+1} - C_{t-1}) / 2 inside, C_1 - C_0 at the first frame and "
            "C_{n-1} - C_{n-2} at the last (what np.gradient does along axis 0).")
    rng = np.random.default_rng(rng)
    for k in range(1, N_CASES + 1):
        n, d = int(rng.integers(2, 13)), int(rng.integers(1, 5))
        C = rng.random((n, d))
        lam = float(rng.choice([1.0, 10.0, 30.0, round(float(rng.uniform(0.5, 50)), 2)]))
        inputs = f"C = {_show(C)}, lam = {lam:g}"
        got = _call(augment_fn, name, k, (C.copy(), lam), inputs, hint)
        _close(name, k, inputs, augment(C, lam, window=None), got, hint)
    _passed(name)


# ---------------------------------------------------------------- chapter 02
def check_prune(prune, rng=2):
    """Check ``prune(delta_h, epsilon)``, the prediction suffix tree of Section 3.1, against :class:`vlmm.VLMM`.

    The student's function takes a dict {context: ΔH(context, its parent)}
    over every context of length 1 .. N that occurs in the training data
    (contexts are tuples, oldest token first) and ε, and returns the set of
    contexts the PST keeps, the empty context ``()`` included. Compared with
    the contexts of ``VLMM(N, ε).fit(x)`` (``context_table()["memory"]``),
    exactly.
    """
    name = "prune"
    _require_callable(prune, name)
    hint = ("a context is significant when ΔH >= ε (not >: at ε = 0 every context is kept); the PST is "
            "every significant context together with all its suffixes (drop the oldest token, again and "
            "again, down to the empty context ()), even a suffix that is not significant itself.")
    rng = np.random.default_rng(rng)
    for k in range(1, N_CASES + 1):
        n_symbols = int(rng.integers(2, 5))
        x = rng.integers(0, n_symbols, int(rng.integers(30, 80)))
        depth = int(rng.integers(2, 5))
        table = VLMM(max_memory=depth, epsilon=0.0).fit(x).context_table()
        dh = {tuple(int(a) for a in m): float(v) for m, v in zip(table["memory"], table["delta_h"]) if m}
        values = np.array(sorted(dh.values()))
        # ε = 0, exactly one of the ΔH values (where >= and > differ), or between them.
        epsilon = float(rng.choice([0.0, values[int(rng.integers(values.size))],
                                    float(rng.uniform(0, np.quantile(values, 0.9)))]))
        expected = {tuple(int(a) for a in m) for m in VLMM(max_memory=depth, epsilon=epsilon).fit(x)
                    .context_table()["memory"]}
        inputs = (f"epsilon = {epsilon:.6g}, delta_h = {{{len(dh)} contexts up to length {depth}, "
                  f"from x = {x.tolist()}}}")
        got = _call(prune, name, k, (dict(dh), epsilon), inputs, hint)
        try:
            got_set = {tuple(int(a) for a in m) for m in got}
        except TypeError:
            _fail(name, k, inputs, "a set of tuples", got, hint)
        if got_set != expected:
            def listed(contexts):
                return ", ".join(f"{c} (ΔH {dh[c]:.4g})" if c in dh else repr(c)
                                 for c in sorted(contexts, key=lambda c: (len(c), c))[:6]) or "none"
            _fail(name, k, inputs, f"{len(expected)} contexts",
                  f"{len(got_set)} contexts; missing: {listed(expected - got_set)}; "
                  f"not in the PST: {listed(got_set - expected)}", hint)
    _passed(name)


# ---------------------------------------------------------------- chapter 03
def check_prediction_error(prediction_error, rng=3):
    """Check ``prediction_error(predicted, truth)``, E_T of equation 9, against :class:`vlmm.prediction.FrameErrors`.

    ``predicted`` and ``truth`` have shape (n_trials, horizon, d): trial j's
    prediction C^j_{t+T} and the ground truth C*_{t+T} at T = 1 .. horizon,
    NaN where there is no prediction (a trial that ran out) or no ground
    truth (past the end of the test sequence). The result has shape
    (horizon,); every T has at least one trial with both. Relative tolerance
    1e-6.
    """
    name = "prediction_error"
    _require_callable(prediction_error, name)
    hint = ("E_T = Σ_j ||C^j_{t+T} - C*_{t+T}|| / n: the Euclidean norm of each trial's error vector "
            "(not squared, not per coordinate), averaged over the n trials at that T where both the "
            "prediction and the ground truth exist (count them per T; skip the NaN ones).")
    rng = np.random.default_rng(rng)
    for k in range(1, N_CASES + 1):
        n, horizon, d = int(rng.integers(2, 9)), int(rng.integers(1, 7)), int(rng.integers(1, 4))
        truth = rng.random((n, horizon, d))
        predicted = truth + rng.normal(0, 0.2, (n, horizon, d))
        # Some trials run out early, some reach past the end of the data; trial 0 always has both.
        for j in range(1, n):
            if rng.random() < 0.4:
                predicted[j, int(rng.integers(1, horizon + 1)):] = np.nan
            if rng.random() < 0.4:
                truth[j, int(rng.integers(1, horizon + 1)):] = np.nan
        errors = np.linalg.norm(predicted - truth, axis=-1)
        expected = FrameErrors(sequence=np.zeros(n, int), frame=np.arange(n), row=np.arange(n),
                               errors=errors).result().mean
        inputs = f"predicted = {_show(predicted)}, truth = {_show(truth)}"
        got = _call(prediction_error, name, k, (predicted.copy(), truth.copy()), inputs, hint)
        _close(name, k, inputs, expected, got, hint)
    _passed(name)


# ---------------------------------------------------------------- chapter 04
def check_key_prototypes(key_prototypes_fn, rng=4):
    """Check ``key_prototypes(speed, token_sequences, key_speed)``, equation 10, against the library's.

    ``speed`` (shape (n_prototypes,)) is |Ċ| of every prototype,
    ``token_sequences`` a list of prototype sequences (repeats removed) and
    ``key_speed`` the threshold as a multiple of the median prototype speed.
    The result is the key prototypes, slowest first, as
    :func:`vlmm.structured.key_prototypes` gives them; compared exactly.
    """
    name = "key_prototypes"
    _require_callable(key_prototypes_fn, name)
    hint = ("a key prototype is slower than key_speed × the median of speed, occurs at least once, and is a "
            "local minimum of speed in at least half of its occurrences; an occurrence is a local minimum "
            "when neither neighbour in its sequence is slower (<=, and never at a sequence's first or last "
            "token). Return them sorted by speed, slowest first.")
    rng = np.random.default_rng(rng)
    for k in range(1, N_CASES + 1):
        n_protos = int(rng.integers(5, 13))
        speed = np.round(rng.uniform(0.01, 1.0, n_protos), 4)
        sequences = []
        for _ in range(int(rng.integers(1, 4))):
            t = rng.integers(0, n_protos, int(rng.integers(4, 30)))
            sequences.append(collapse_repeats(t)[0])
        t = max(sequences, key=len)
        if k % 2 == 0 and t.size >= 3:
            # A slow prototype as slow as its neighbour: a local minimum all the same (<=).
            i = 1 + int(np.argmin(speed[t[1:-1]]))
            speed[t[i - 1]] = speed[t[i]]
        key_speed = float(rng.choice([0.45, round(float(rng.uniform(0.3, 1.2)), 2)]))
        expected = key_prototypes(speed, sequences, key_speed)
        inputs = (f"speed = {_show(speed)}, token_sequences = {[s.tolist() for s in sequences]}, "
                  f"key_speed = {key_speed:g}")
        got = _call(key_prototypes_fn, name, k, (speed.copy(), [s.copy() for s in sequences], key_speed),
                    inputs, hint)
        arr = np.asarray(got)
        ok = arr.shape == expected.shape and np.array_equal(arr, expected)
        if not ok:
            _fail(name, k, inputs, expected, arr, hint)
    _passed(name)


# ---------------------------------------------------------------- chapter 05
def check_intervals(intervals_fn, rng=5):
    """Check ``intervals(C, Cdot)``, δ_r of equation 8, against :func:`vlmm.interpolation.intervals`.

    ``C`` and ``Cdot`` have shape (n_knots, d); the result has shape
    (n_knots - 1,), in frames, clipped to [MIN_INTERVAL, MAX_INTERVAL] =
    [0.1, 50] as the library does (two prototypes are never less than a tenth
    of a frame or more than 50 frames apart). Relative tolerance 1e-6.
    """
    name = "intervals"
    _require_callable(intervals_fn, name)
    hint = (f"δ_r = 2 |C_(r+1) - C_r| / (|Ċ_(r+1)| + |Ċ_r|), with |·| the Euclidean norm of each row, "
            f"then clipped to [{MIN_INTERVAL:g}, {MAX_INTERVAL:g}] frames (np.clip).")
    rng = np.random.default_rng(rng)
    for k in range(1, N_CASES + 1):
        n, d = int(rng.integers(2, 9)), int(rng.integers(1, 5))
        C = rng.random((n, d))
        Cdot = rng.normal(0, 0.05, (n, d))
        if k % 4 == 0:
            Cdot[int(rng.integers(n))] *= 1e-4     # a knot at rest: long intervals, clipped at 50
        if k % 5 == 0:
            C[1] = C[0] + 1e-4                     # two knots almost on top of each other: clipped at 0.1
        inputs = f"C = {_show(C)}, Cdot = {_show(Cdot)}"
        got = _call(intervals_fn, name, k, (C.copy(), Cdot.copy()), inputs, hint)
        _close(name, k, inputs, intervals(C, Cdot), got, hint)
    _passed(name)


# ---------------------------------------------------------------- chapter 06
def check_posterior(posterior, rng=6):
    """Check ``posterior(costs, template_probs, key_probs)``, equation 13 with 12 and 14, against the library.

    For the templates α_ij^l leaving the last key k_i: ``costs`` are their
    DTW costs c_t(i, j, l), ``template_probs`` their P(α_ij^l) and
    ``key_probs`` P_Mk(k_j | s k_i) of each one's end key (all shape
    (n_candidates,)). The result is the normalised posterior of equation 13,
    the likelihood being equation 14 (1 for a single candidate or when every
    cost is zero) and the prior equation 12, with θ = 0 (no fallback). As
    :func:`vlmm.structured.template_posterior` of
    :func:`vlmm.structured.template_likelihood`; relative tolerance 1e-6.
    """
    name = "posterior"
    _require_callable(posterior, name)
    hint = ("likelihood (eq. 14) = 1 - costs / costs.sum() (1 each when there is one candidate or every cost "
            "is zero); prior (eq. 12) = template_probs × key_probs; posterior (eq. 13) = likelihood × prior, "
            "divided by its sum so that it sums to one.")
    rng = np.random.default_rng(rng)
    for k in range(1, N_CASES + 1):
        n = 1 if k == 1 else int(rng.integers(2, 7))
        costs = np.zeros(n) if k == 2 else np.round(rng.uniform(0.1, 5.0, n), 3)
        template_probs = rng.dirichlet(np.ones(n))
        key_probs = rng.uniform(0.05, 1.0, n)
        if n > 2 and k % 3 == 0:
            key_probs[int(rng.integers(n))] = 0.0   # a key M_k never saw after this history
        expected, _ = template_posterior(template_likelihood(costs), template_probs * key_probs, theta=0.0)
        inputs = f"costs = {_show(costs)}, template_probs = {_show(template_probs)}, key_probs = {_show(key_probs)}"
        got = _call(posterior, name, k, (costs.copy(), template_probs.copy(), key_probs.copy()), inputs, hint)
        _close(name, k, inputs, expected, got, hint)
    _passed(name)
