"""Predicting future behaviour and scoring it (Sections 3.2.2 and 3.2.3, equation 9).

Every behaviour model (:class:`vlmm.PrototypeVLMM`, :class:`vlmm.StructuredModel`)
predicts the same way at the level of frames: at a frame t it continues from
the observed configuration (C_t, Ċ_t) through a sequence of prototypes it
generates (its *continuation*), timed by equation 8 and joined by cubic
Hermite interpolation. The models differ only in how they generate the
prototypes; this module holds what they share: the prototypes as known
online, the knot times, the Hermite evaluation, and the score. The error of
predicting T frames ahead is

    E_T = (1/n) Σ_j ||C^j_{t+T} - C*_{t+T}||              (equation 9)

over all frames t of all test sequences and all samples j, where both the
prediction and the ground truth C* exist. Like the paper's error bars we
report the mean ± the mean absolute deviation.

A prediction at frame t uses C_0 .. C_t only. The derivative of the last few
frames, which a centred estimate would take from the future, is estimated as
an online system would (:func:`vlmm.configuration.online_derivative`), and
recognition steps through the prototypes those estimates give. Frames before
the first full derivative window are not predicted from.

**Warm start.** A test part cut out of a longer recording has frames before
it that an online system would have seen. ``history=`` (of
:func:`frame_errors` and :func:`predictor_error`) gives each test sequence
those frames: the model reads them (recognition, the derivative window, the
structured model's keys so far), but only the test sequence's own frames are
predicted from and scored, so E_T is over the same frames as without history
and no model starts cold at the cut.

The chains of one sequence advance in lockstep (vectorised over frames and
samples); the Hermite curves and their errors are then evaluated chain by
chain in one compiled pass (numba).
"""
import os
from dataclasses import dataclass

import numba
import numpy as np
from scipy.spatial.distance import cdist

from . import _rows
from ._checks import check_array, check_int, check_mode, check_rng
from .configuration import online_derivative
from .interpolation import MAX_INTERVAL, MIN_INTERVAL

# Tokens per chain at most: a chain still short of its horizon has no prediction beyond.
MAX_TOKENS = 1024


@dataclass
class PredictionError:
    """E_T for T = 1 .. horizon: mean, mean absolute deviation, number of trials."""
    T: np.ndarray
    mean: np.ndarray
    mad: np.ndarray
    count: np.ndarray

    def to_frame(self, **columns):
        """As a pandas DataFrame, with constant ``columns`` (e.g. dataset, model) first."""
        import pandas as pd
        frame = pd.DataFrame({"T": self.T, "mean": self.mean, "mad": self.mad, "count": self.count})
        for k, v in reversed(list(columns.items())):
            frame.insert(0, k, v)
        return frame

    @property
    def overall(self):
        """Mean of E_T over T (weighting every T equally)."""
        return float(np.mean(self.mean))


@dataclass
class Continuations:
    """Continuations of a behaviour model from frames of one sequence.

    Chain c starts at frame ``frame[c]`` from the observed (C_t, Ċ_t) and then
    passes through prototypes ``tokens[c, 0], tokens[c, 1], ...`` at times
    ``times[c, 1], times[c, 2], ...`` frames after it (``times[c, 0]`` is 0).
    Trailing or embedded padding repeats a chain's previous prototype and
    takes no time.

    Attributes
    ----------
    frame : ndarray of int, shape (n_chains,)
    Cdot : ndarray, shape (n_frames, d)
        Ċ_t as known at each frame t (online).
    tokens : ndarray of int, shape (n_chains, S)
    times : ndarray, shape (n_chains, S + 1)
    """
    frame: np.ndarray
    Cdot: np.ndarray
    tokens: np.ndarray
    times: np.ndarray


@dataclass
class OnlineTokens:
    """The prototype sequence of C as an online system knows it at each frame.

    Attributes
    ----------
    tokens, starts : ndarray of int
        The final prototype sequence (equation 3) and its start frames.
    edge : ndarray of int, shape (n_frames, h)
        ``edge[t, j - 1]`` is the prototype of frame t - h + j as estimated
        at frame t (j = 1 .. h), from the online derivative.
    Cdot : ndarray, shape (n_frames, d)
        Ċ_t as known at frame t.
    valid : ndarray of bool, shape (n_frames,)
        Frames with a full derivative window.
    """
    tokens: np.ndarray
    starts: np.ndarray
    edge: np.ndarray
    Cdot: np.ndarray
    valid: np.ndarray

    def settled_index(self):
        """For each frame t, the index of the last token settled before its edge (t - h)."""
        n, h = self.edge.shape
        return np.searchsorted(self.starts, np.clip(np.arange(n) - h, 0, None), side="right") - 1


def online_tokens(prototypes, C):
    """The prototype sequence as known at each frame, from C[:t + 1] only (:class:`OnlineTokens`)."""
    tokens, starts = prototypes.tokens(C, return_frames=True)
    E = online_derivative(C, prototypes.window)  # (n, h + 1, d)
    n, h1, d = E.shape
    valid = np.isfinite(E[:, -1, 0])
    frames = np.arange(n)[:, None] - (h1 - 1) + np.arange(1, h1)[None, :]
    F = np.concatenate([C[np.clip(frames, 0, n - 1)], prototypes.lam * np.nan_to_num(E[:, 1:])], axis=2)
    edge = prototypes.assign(F.reshape(-1, 2 * d)).reshape(n, h1 - 1)
    return OnlineTokens(tokens, starts, edge, np.nan_to_num(E[:, -1]), valid)


def interval_tables(prototypes, C, Cdot):
    """Equation 8 between every pair of prototypes, and from every frame to each.

    Returns
    -------
    between : ndarray, shape (n_prototypes, n_prototypes)
        δ from prototype i to prototype j.
    from_frame : ndarray, shape (n_frames, n_prototypes)
        δ from the observed (C_t, Ċ_t) to prototype j.
    """
    Cp, Vp = prototypes.configuration, prototypes.velocity
    sp = np.linalg.norm(Vp, axis=1)
    sf = np.linalg.norm(Cdot, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        between = 2 * cdist(Cp, Cp) / (sp[:, None] + sp[None, :])
        from_frame = 2 * cdist(C, Cp) / (sf[:, None] + sp[None, :])

    def clip(delta):
        return np.clip(np.nan_to_num(delta, nan=MAX_INTERVAL, posinf=MAX_INTERVAL), MIN_INTERVAL, MAX_INTERVAL)
    return clip(between), clip(from_frame)


def knot_times(first_delta, tokens, between, pad=None):
    """Cumulative knot times (n_chains, S + 1) from the first δ and prototype pairs.

    ``pad`` (n_chains, S) marks padding tokens (repeats of a chain's last
    token that only make the array rectangular): they take no time.
    """
    n, S = tokens.shape
    delta = np.empty((n, S))
    delta[:, 0] = first_delta
    delta[:, 1:] = between[tokens[:, :-1], tokens[:, 1:]]
    if pad is not None:
        delta[pad] = 0.0
    # Summed along each row in place of two column_stack copies: the same running sums.
    out = np.empty((n, S + 1))
    out[:, 0] = 0.0
    np.cumsum(delta, axis=1, out=out[:, 1:])
    return out


def append_tokens(tokens, times, length, new, new_length, between):
    """Append ``new`` tokens after each chain's last real token (``length`` per chain).

    The arrays stay rectangular: whatever lies between (padding) takes no
    time, and so does the padding of ``new`` beyond ``new_length``. Returns
    the tokens, times and the new real length of every chain.
    """
    rows = np.arange(tokens.shape[0])
    last_real = tokens[rows, length - 1]
    d = np.column_stack([between[last_real, new[:, 0]], between[new[:, :-1], new[:, 1:]]])
    d[np.arange(new.shape[1])[None, :] >= new_length[:, None]] = 0.0
    return (np.hstack([tokens, new]), np.hstack([times, times[:, -1:] + np.cumsum(d, axis=1)]),
            np.where(new_length > 0, tokens.shape[1] + new_length, length))


@numba.njit(cache=True)
def _join(a, a_length, b, b_length, out):
    for i in range(a.shape[0]):
        k = 0
        for j in range(a_length[i]):
            out[i, k] = a[i, j]
            k += 1
        for j in range(b_length[i]):
            out[i, k] = b[i, j]
            k += 1
        last = out[i, k - 1] if k > 0 else b[i, 0]
        for j in range(k, out.shape[1]):
            out[i, j] = last


def join_rows(a, a_length, b, b_length):
    """Row-wise ``a[i, :a_length[i]] + b[i, :b_length[i]]``, right-padded with each row's last token.

    Returns the joined array and the lengths. Rows with nothing at all are padded with ``b[i, 0]``.
    """
    a_length, b_length = np.asarray(a_length, np.int64), np.asarray(b_length, np.int64)
    total = a_length + b_length
    out = np.empty((a.shape[0], max(int(total.max()), 1)), dtype=np.int64)
    _join(np.ascontiguousarray(a, np.int64), a_length, np.ascontiguousarray(b, np.int64), b_length, out)
    return out, total


# Partial sums of the squared error over d: the sum is taken in this many
# interleaved lanes, then the lanes in a fixed order. Written out, not left to
# the compiler: with ``fastmath`` LLVM would choose the order itself, by the
# vector width of the CPU it compiles for, and the errors' last bits would
# change from one machine to the next (``make portability``). Without it every
# operation is one IEEE operation in a fixed order (no reassociation, no fused
# multiply-add), so every machine computes the same bits, and the lanes are
# independent, so they still vectorise.
_LANES = 8


@numba.njit(cache=True)
def _hermite_kernel(C, Cdot, frame, tokens, times, Cp, Vp, horizon, beyond_data, errors, predicted):
    """Evaluate every chain's cubic Hermite curve at T = 1 .. horizon, fused with its error.

    Chain c starts at frame ``frame[c]`` from the observed (C_t, Ċ_t) and then
    passes through prototypes ``tokens[c, 0], tokens[c, 1], ...`` at times
    ``times[c, 1], times[c, 2], ...`` (``times[c, 0]`` is 0, the current
    frame). Each segment's curve is a polynomial in u = (T - t_r)/δ_r, with
    tangents scaled by δ_r,

        a0 + a1 u + a2 u² + a3 u³,   a0 = C_r, a1 = δ Ċ_r,
        a2 = 3(C_{r+1} - C_r) - δ(2Ċ_r + Ċ_{r+1}),  a3 = 2(C_r - C_{r+1}) + δ(Ċ_r + Ċ_{r+1}),

    its coefficients computed once per segment. With ``errors`` of shape
    (n_chains, horizon) it writes ||C^j_{t+T} - C*_{t+T}||, with
    ``predicted`` of shape (n_chains, horizon, d) the predictions themselves;
    NaN where a chain has no prediction (or, unless ``beyond_data``, the
    sequence no ground truth). One pass per chain, all in registers: the
    numpy equivalent was memory-bound and 7 times slower (``make bench``).
    """
    n, dp = C.shape
    d = predicted.shape[2] if predicted.shape[0] > 0 else dp
    n_chains, S = tokens.shape
    want_errors = errors.shape[0] > 0
    a0 = np.zeros(dp, np.float32)
    a1 = np.zeros(dp, np.float32)
    a2 = np.zeros(dp, np.float32)
    a3 = np.zeros(dp, np.float32)
    sq = np.zeros(dp, np.float32)
    for c in range(n_chains):
        f = frame[c]
        seg = -1
        t0 = 0.0
        delta = 1.0
        for T in range(1, horizon + 1):
            if times[c, S] < T or (not beyond_data and f + T >= n):
                for rest in range(T, horizon + 1):
                    if want_errors:
                        errors[c, rest - 1] = np.nan
                    else:
                        predicted[c, rest - 1, :] = np.nan
                break
            s = max(seg, 0)
            while times[c, s + 1] < T and s < S - 1:
                s += 1
            if s != seg:  # a new segment: its coefficients
                seg = s
                t0 = times[c, s]
                delta = max(times[c, s + 1] - t0, 1e-12)
                dl = np.float32(delta)
                # The segment's two ends as rows, chosen before the loop over k: with the choice inside it
                # the loop was not vectorised (the same operations, 1.9 times slower on the silhouettes).
                if s == 0:
                    P0, W0 = C[f], Cdot[f]
                else:
                    P0, W0 = Cp[tokens[c, s - 1]], Vp[tokens[c, s - 1]]
                P1, W1 = Cp[tokens[c, s]], Vp[tokens[c, s]]
                for k in range(d):
                    c0, v0, c1, v1 = P0[k], W0[k], P1[k], W1[k]
                    a0[k] = c0
                    a1[k] = dl * v0
                    a2[k] = 3 * (c1 - c0) - dl * (2 * v0 + v1)
                    a3[k] = 2 * (c0 - c1) + dl * (v0 + v1)
            u = np.float32(min((T - t0) / delta, 1.0))
            if want_errors:
                # C, Cp and Vp are padded with zeros to a multiple of the lanes (_kernel_inputs).
                x = C[f + T]
                for k in range(dp):
                    e = a0[k] + u * (a1[k] + u * (a2[k] + u * a3[k])) - x[k]
                    sq[k] = e * e
                s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = np.float32(0.0)
                for k in range(0, dp, _LANES):
                    s0 += sq[k]
                    s1 += sq[k + 1]
                    s2 += sq[k + 2]
                    s3 += sq[k + 3]
                    s4 += sq[k + 4]
                    s5 += sq[k + 5]
                    s6 += sq[k + 6]
                    s7 += sq[k + 7]
                acc = ((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7))
                errors[c, T - 1] = np.sqrt(acc)
            else:
                for k in range(d):
                    predicted[c, T - 1, k] = a0[k] + u * (a1[k] + u * (a2[k] + u * a3[k]))


def _kernel_inputs(C, cont, Cp, Vp):
    def padded(X):  # float32, zeros to a multiple of _LANES columns: they add exactly 0 to every sum
        out = np.zeros((X.shape[0], -(-X.shape[1] // _LANES) * _LANES), np.float32)
        out[:, :X.shape[1]] = X
        return out
    return (padded(C), padded(cont.Cdot), cont.frame.astype(np.int64), np.ascontiguousarray(cont.tokens, np.int64),
            np.ascontiguousarray(cont.times, np.float64), padded(Cp), padded(Vp))


def _distinct_chains(frame, tokens, times, horizon):
    """The chains that are the same up to T = ``horizon``, found once: (``rep``, ``inverse``) of
    :func:`vlmm._rows.distinct`.

    A chain's curve and error up to the horizon depend on its frame, the
    tokens and knot times of the segments it reaches by then, and its last
    knot time (when it ends): chain c computes exactly as chain
    ``rep[inverse[c]]``. Continuations drawn from a model that hardly branches
    repeat each other (the structured model's 50 continuations of a frame
    were 20 to 30 times the same on notebook 06's data), so the kernel runs
    once per distinct chain.
    """
    n, S = tokens.shape
    if n == 0:
        return np.arange(0), np.arange(0)
    reached = times >= horizon
    # The segments a chain can reach by T = horizon: up to the first knot at or beyond it (every one if none).
    width = int(np.where(reached.any(axis=1), reached.argmax(axis=1), S).max())
    return _rows.distinct([frame, times[:, S], (tokens, min(width, S)), (times, min(width + 1, S + 1))])


def _kernel(C, cont, Cp, Vp, horizon, beyond_data, predicted):
    """:func:`_hermite_kernel` once per distinct chain (:func:`_distinct_chains`), every chain's rows returned."""
    C32, Cdot32, frame, tokens, times, Cp32, Vp32 = _kernel_inputs(C, cont, Cp, Vp)
    rep, inverse = _distinct_chains(frame, tokens, times, horizon)
    args = (C32, Cdot32, frame[rep], tokens[rep], times[rep], Cp32, Vp32, horizon, beyond_data)
    if predicted:
        out = np.empty((rep.size, horizon, C.shape[1]), np.float32)
        _hermite_kernel(*args, np.empty((0, 0), np.float32), out)
    else:
        out = np.empty((rep.size, horizon), np.float32)
        _hermite_kernel(*args, out, np.empty((0, 0, 0), np.float32))
    return out[inverse]


def chain_errors(C, cont, Cp, Vp, horizon):
    """||C^j_{t+T} - C*_{t+T}|| of every continuation (:class:`Continuations`) against C.

    Errors are computed in float32: they are of order 0.1, far above its resolution.

    Returns
    -------
    ndarray, shape (n_chains, horizon)
        NaN where a chain has no prediction or C has no ground truth at t + T.
    """
    return _kernel(C, cont, Cp, Vp, horizon, False, predicted=False)


def predicted_frames(C, cont, Cp, Vp, horizon, beyond_data=True):
    """The predicted configurations themselves, shape (n_chains, horizon, d).

    NaN where a chain has no prediction (and, unless ``beyond_data``, where
    the sequence has no ground truth).
    """
    return _kernel(C, cont, Cp, Vp, horizon, beyond_data, predicted=True).astype(float)


def as_sequences(sequences, name="sequences"):
    """One (n_frames, d) array, a :class:`~vlmm.datasets.Sequence`, or a list of either, as arrays."""
    if isinstance(sequences, np.ndarray) or hasattr(sequences, "C"):
        sequences = [sequences]
    if not isinstance(sequences, (list, tuple)):
        raise TypeError(f"{name} must be an (n_frames, d) array, a Sequence or a list of them, "
                        f"got {type(sequences).__name__}")
    if not sequences:
        raise ValueError(f"{name} is empty: give at least one sequence")
    out = [check_array(getattr(s, "C", s), f"{name}[{i}]", ndim=2) for i, s in enumerate(sequences)]
    dims = {C.shape[1] for C in out}
    if len(dims) > 1:
        raise ValueError(f"every sequence in {name} must have the same dimension, got {sorted(dims)}")
    return out


@dataclass
class FrameErrors:
    """The errors of every continuation from every predicted test frame.

    Attributes
    ----------
    sequence, frame : ndarray of int, shape (n,)
        Which test sequence and frame each predicted frame is.
    row : ndarray of int, shape (n_chains,)
        The predicted frame (an index into ``frame``) each continuation starts from.
    errors : ndarray of float32, shape (n_chains, horizon)
        ||C^j_{t+T} - C*_{t+T}|| of every continuation j; NaN where it has no
        prediction or there is no truth.
    """
    sequence: np.ndarray
    frame: np.ndarray
    row: np.ndarray
    errors: np.ndarray

    def __add__(self, other):
        """Pool two sets of draws on the same frames (e.g. two Monte Carlo runs)."""
        if not (np.array_equal(self.sequence, other.sequence) and np.array_equal(self.frame, other.frame)):
            raise ValueError("can only pool errors on the same frames")
        return FrameErrors(self.sequence, self.frame, np.concatenate([self.row, other.row]),
                           np.concatenate([self.errors, other.errors]))

    def sums(self):
        """Per predicted frame: the sum of its continuations' errors and their number, each shape (n, horizon)."""
        valid = np.isfinite(self.errors)
        shape = (self.frame.size, self.errors.shape[1])
        # np.bincount over the flattened (frame, T) cell, not np.add.at (1.75 s of the real-motion notebook's 18 s
        # under cProfile, before it was split): both add each cell's terms one at a time in the order of the draws,
        # in float64, so the sums are the same.
        cell = (np.asarray(self.row, np.int64)[:, None] * shape[1] + np.arange(shape[1])).ravel()
        cells = shape[0] * shape[1]
        total = np.bincount(cell, np.where(valid, self.errors, 0).astype(np.float64).ravel(), minlength=cells)
        count = np.bincount(cell[valid.ravel()], minlength=cells).astype(np.int64)
        return total.reshape(shape), count.reshape(shape)

    def result(self):
        """E_T over all frames and continuations (equation 9), mean and MAD: what :func:`predictor_error` returns."""
        valid = np.isfinite(self.errors)
        count = valid.sum(axis=0)
        with np.errstate(invalid="ignore"):
            mean = np.where(valid, self.errors, 0).sum(axis=0, dtype=np.float64) / count
            mad = np.where(valid, np.abs(self.errors - mean.astype(np.float32)), 0).sum(axis=0,
                                                                                         dtype=np.float64) / count
        return PredictionError(T=np.arange(1, self.errors.shape[1] + 1), mean=mean, mad=mad, count=count)

    @property
    def overall(self):
        """Mean of E_T over T, as :attr:`vlmm.prediction.PredictionError.overall`."""
        return self.result().overall


def as_histories(history, seqs, dim):
    """``history`` of :func:`frame_errors` as one (n_i, d) array per test sequence (n_i = 0: none).

    None gives every sequence no history; one array or Sequence goes with a
    single test sequence; a list gives one (or None) per test sequence.
    """
    if history is None:
        return [np.empty((0, dim))] * len(seqs)
    if isinstance(history, np.ndarray) or hasattr(history, "C"):
        history = [history]
    if not isinstance(history, (list, tuple)):
        raise TypeError(f"history must be None, an (n_frames, d) array, a Sequence or a list of them (one per "
                        f"test sequence), got {type(history).__name__}")
    if len(history) != len(seqs):
        raise ValueError(f"history has {len(history)} entries for {len(seqs)} test sequences: give one per "
                         f"test sequence (None for none)")
    out = []
    for i, H in enumerate(history):
        if H is None:
            out.append(np.empty((0, dim)))
            continue
        H = check_array(getattr(H, "C", H), f"history[{i}]", ndim=2)
        if H.shape[1] != dim:
            raise ValueError(f"history[{i}] has {H.shape[1]} dimensions but the test sequences have {dim}")
        out.append(H)
    return out


def frame_errors(model, sequences, horizon, n_samples=20, rng=None, mode="stochastic", every=1, progress=False,
                 history=None):
    """Every continuation's errors and the frame it starts from: :func:`predictor_error` before pooling.

    :func:`predictor_error` is ``frame_errors(...).result()``; keeping the
    errors per frame lets :mod:`vlmm.study.uncertainty` resample the test frames.

    Parameters
    ----------
    model : PrototypeVLMM or StructuredModel
        Fitted.
    sequences : Sequence, ndarray of shape (n_frames, d), or a list of them
    horizon, n_samples, rng, mode, every, progress
        As for :func:`~vlmm.predictor_error` (no progress bar by default).
    history : ndarray of shape (n_history, d), Sequence, or a list of them (or None), optional
        As for :func:`~vlmm.predictor_error`: the frames before each test sequence.

    Returns
    -------
    FrameErrors
        ``frame`` counts from each test sequence's first frame (not its history's).
    """
    from tqdm.auto import tqdm

    seqs = as_sequences(sequences)
    histories = as_histories(history, seqs, seqs[0].shape[1])
    horizon = check_int(horizon, "horizon", minimum=1)
    n_samples = check_int(n_samples, "n_samples", minimum=1)
    mode = check_mode(mode)
    rng = check_rng(rng)
    every = check_int(every, "every", minimum=1)
    for i, C in enumerate(seqs):
        model.check_sequence(C if histories[i].shape[0] == 0 else np.vstack([histories[i], C]), f"sequences[{i}]")
    P = model.prototypes_
    if progress is None:
        # tqdm's notebook bar ignores TQDM_DISABLE, so it is read here (`make` sets it).
        progress = os.environ.get("TQDM_DISABLE", "").lower() not in ("1", "true", "yes")
    sequence, frame, row, errors = [], [], [], []
    for i, C in enumerate(tqdm(seqs, desc="prediction error", leave=False, disable=not progress)):
        h = histories[i].shape[0]
        full = C if h == 0 else np.vstack([histories[i], C])
        frames = model.predictable_frames(full.shape[0])
        frames = frames[frames >= h][::every]
        if frames.size == 0:
            raise ValueError(f"sequences[{i}] has no frame to predict from (shorter than the derivative window)")
        cont = model.continuations(full, horizon, n_samples, rng, mode, frames=frames)
        row.append(np.searchsorted(frames, cont.frame) + sum(f.size for f in frame))
        errors.append(chain_errors(full, cont, P.configuration, P.velocity, horizon))
        sequence.append(np.full(frames.size, i))
        frame.append(frames - h)
    return FrameErrors(*(np.concatenate(x) for x in (sequence, frame, row, errors)))


def predictor_error(model, sequences, horizon=70, n_samples=50, rng=None, mode="stochastic", every=1,
                    progress=None, history=None):
    """Monte Carlo prediction error E_T (equation 9) of a behaviour model over test sequences.

    Parameters
    ----------
    model : PrototypeVLMM or StructuredModel
        Any fitted behaviour model; its own :meth:`continuations` make the predictions.
    sequences : Sequence, ndarray of shape (n_frames, d), or a list of them
        Test data; only the configuration vectors C are used.
    horizon : int
        Largest T (70 frames ≈ 3 s at 25 fps; 150 at 50 fps).
    n_samples : int
        Stochastic predictions per frame (50 in the paper).
    rng : numpy.random.Generator, int or None
    mode : {"stochastic", "ml"}
    every : int
        Predict from every ``every``-th frame (1, every frame, as the paper;
        more for a cheaper estimate of the same curve).
    progress : bool, optional
        Show a progress bar; by default yes, unless the environment variable
        ``TQDM_DISABLE`` is set (``make`` sets it so stored outputs hold no bar).
    history : ndarray of shape (n_history, d), Sequence, or a list of them (or None), optional
        A warm start: the frames observed before each test sequence (one per
        sequence; None, the default, for none). The model reads them as it
        reads the test frames, but only the test frames are predicted from
        (``every`` counting from the first of them) and scored. With a test
        part cut out of a recording, give the recording's frames before the
        cut, so that no model starts cold at the cut.

    Returns
    -------
    PredictionError
    """
    # The continuations' errors kept per frame, then pooled: one computation of E_T (FrameErrors.result).
    return frame_errors(model, sequences, horizon, n_samples, rng, mode, every, progress, history).result()
