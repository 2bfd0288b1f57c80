"""Predicting future behaviour and scoring it (Sections 3.2.2 and 3.2.3, equation 9).

At every frame t of a test sequence the model is brought to its current state
in recognition mode (with the paper's back-off on unseen events), then
``n_samples`` stochastic continuations are generated from it, each turned into
frames by equation 8 and cubic Hermite interpolation, starting from the
current observed configuration. The error of predicting T frames ahead is

    E_T = (1/n) Σ_j ||C^j_{t+T} - C*_{t+T}||              (equation 9)

over all frames t of all test sequences and all samples j, where both the
prediction and the ground truth C* exist. Like the paper's error bars we
report the mean ± the mean absolute deviation.

A prediction at frame t uses C_0 .. C_t only. The derivative of the last few
frames, which a centred estimate would take from the future, is estimated as
an online system would (:func:`vlmm.configuration.online_derivative`), and
recognition steps through the prototypes those estimates give. Frames before
the first full derivative window are not predicted from.

Everything is vectorised over frames and samples: the chains of one sequence
advance in lockstep through the automaton, then the error at each T is one
gather and one Hermite evaluation for all of them.
"""
import copy
import os
from dataclasses import dataclass

import numpy as np
from scipy.spatial.distance import cdist

from ._checks import check_array, check_float, check_int, check_rng
from .configuration import online_derivative
from .interpolation import MAX_INTERVAL, MIN_INTERVAL
from .prototypes import collapse_repeats

# Values (chains x dimensions) per chunk of the error evaluation: ~1 MB of float32.
CHUNK_VALUES = 1 << 18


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
        frame = pd.DataFrame({"T": self.T, "mean": self.mean, "mad": self.mad,
                              "count": self.count})
        for k, v in reversed(list(columns.items())):
            frame.insert(0, k, v)
        return frame

    @property
    def overall(self):
        """Mean of E_T over T (weighting every T equally)."""
        return float(np.mean(self.mean))


def _as_arrays(sequences):
    if isinstance(sequences, np.ndarray) or hasattr(sequences, "C"):
        sequences = [sequences]
    out = [check_array(getattr(s, "C", s), f"sequences[{i}]", ndim=2)
           for i, s in enumerate(sequences)]
    if not out:
        raise ValueError("sequences is empty")
    return out


def online_tokens(prototypes, C):
    """The prototype sequence as known at each frame, from C[:t + 1] only.

    Returns
    -------
    tokens, starts : ndarray
        The final prototype sequence (equation 3) and its start frames.
    edge : ndarray of int, shape (n_frames, h)
        ``edge[t, j - 1]`` is the prototype of frame t - h + j as estimated
        at frame t (j = 1 .. h), from the online derivative.
    Cdot : ndarray, shape (n_frames, d)
        Ċ_t as known at frame t.
    valid : ndarray of bool, shape (n_frames,)
        Frames with a full derivative window.
    """
    lam = prototypes.lam
    tokens, starts = collapse_repeats(prototypes.assign(prototypes.augment(C)))
    E = online_derivative(C, prototypes.window)  # (n, h + 1, d)
    n, h1, d = E.shape
    valid = np.isfinite(E[:, -1, 0])
    frames = np.arange(n)[:, None] - (h1 - 1) + np.arange(1, h1)[None, :]
    F = np.concatenate([C[np.clip(frames, 0, n - 1)], lam * np.nan_to_num(E[:, 1:])], axis=2)
    edge = prototypes.assign(F.reshape(-1, 2 * d)).reshape(n, h1 - 1)
    return tokens, starts, edge, np.nan_to_num(E[:, -1]), valid


def online_states(model, prototypes, C):
    """The model's state at each frame, recognising C[:t + 1] only.

    Returns ``state`` (n_frames,), ``Cdot`` (n_frames, d) as known at each
    frame, and ``valid`` (frames with a full derivative window).
    """
    tokens, starts, edge, Cdot, valid = online_tokens(prototypes, C)
    settled = model.recognise(tokens)
    n, h = edge.shape
    k = np.searchsorted(starts, np.clip(np.arange(n) - h, 0, None), side="right") - 1
    state, prev = settled[k].copy(), tokens[k].copy()
    for j in range(h):
        tok = edge[:, j]
        moved = np.flatnonzero(tok != prev)
        state[moved] = model._step(state[moved], tok[moved])
        prev = tok
    return state, Cdot, valid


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
    clip = lambda d: np.clip(np.nan_to_num(d, nan=MAX_INTERVAL, posinf=MAX_INTERVAL),  # noqa: E731
                             MIN_INTERVAL, MAX_INTERVAL)
    return clip(between), clip(from_frame)


def knot_times(first_delta, tokens, between, pad=None):
    """Cumulative knot times (n_chains, S + 1) from the first δ and prototype pairs.

    ``pad`` (n_chains, S) marks padding tokens (repeats of a chain's last
    token that only make the array rectangular): they take no time, so their
    segments have zero length and are never evaluated.
    """
    delta = np.column_stack([first_delta, between[tokens[:, :-1], tokens[:, 1:]]])
    if pad is not None:
        delta[pad] = 0.0
    return np.column_stack([np.zeros(tokens.shape[0]), np.cumsum(delta, axis=1)])


MAX_TOKENS = 1024  # per chain: a chain still short of its horizon has no prediction beyond


def extend_chains(model, s0, tokens, times, need, between, rng, mode):
    """Generate more tokens from states ``s0`` until ``times[:, -1] >= need``.

    ``tokens`` (n_chains, S) and ``times`` (n_chains, S + 1) are what each
    chain has so far; the arrays stay rectangular (every chain is extended,
    only the short ones matter), growing by half their width per round up to
    :data:`MAX_TOKENS`.
    """
    state = s0
    while tokens.shape[1] < MAX_TOKENS:
        if np.all(times[:, -1] >= need):
            break
        more = min(max(tokens.shape[1] // 2, 16), MAX_TOKENS - tokens.shape[1])
        new, visited = model._run(state, more, rng, mode)
        d = np.column_stack([between[tokens[:, -1], new[:, 0]], between[new[:, :-1], new[:, 1:]]])
        times = np.hstack([times, times[:, -1:] + np.cumsum(d, axis=1)])
        tokens, state = np.hstack([tokens, new]), visited[:, -1]
    return tokens, times


def vlmm_continuations(model, prototypes, C, horizon, n_samples, rng, mode="stochastic"):
    """Continuations of a prototype VLMM from every frame of C (Section 3.2.2).

    Returns ``frame``, ``Cdot`` (as known at each frame), ``tokens`` and
    ``knot_times`` for :func:`errors_from_knots`.
    """
    state, Cdot, valid = online_states(model, prototypes, C)
    between, from_frame = interval_tables(prototypes, C, Cdot)
    frame = np.repeat(np.flatnonzero(valid), n_samples)
    s0 = state[frame]
    first, visited = model._run(s0, 16, rng, mode)
    times = knot_times(from_frame[frame, first[:, 0]], first, between)
    need = np.minimum(horizon, C.shape[0] - 1 - frame).astype(float)
    tokens, times = extend_chains(model, visited[:, -1], first, times, need, between, rng, mode)
    return frame, Cdot, tokens, times


def _hermite_steps(C, Cdot, frame, tokens, times, Cp, Vp, horizon, dtype=np.float32):
    """Yield (T, valid, predicted C_{t+T}) for T = 1 .. horizon.

    Chain c starts at frame ``frame[c]`` from the observed (C_t, Ċ_t) and then
    passes through prototypes ``tokens[c, 0], tokens[c, 1], ...`` at times
    ``times[c, 1], times[c, 2], ...`` (``times[c, 0]`` is 0, the current
    frame). ``valid`` marks the chains with a prediction and ground truth at
    t + T; the predictions of the others are meaningless. The yielded array is
    reused, so copy it to keep it.

    Each segment's cubic Hermite curve is written as a polynomial in
    u = (T - t_r)/δ_r, with tangents scaled by δ_r,

        a0 + a1 u + a2 u² + a3 u³,   a0 = C_r, a1 = δ Ċ_r,
        a2 = 3(C_{r+1} - C_r) - δ(2Ċ_r + Ċ_{r+1}),  a3 = 2(C_r - C_{r+1}) + δ(Ċ_r + Ċ_{r+1}),

    and the coefficients are recomputed only for the chains that enter a new
    segment at T, since a segment usually spans several frames.
    """
    n_chains, d = tokens.shape[0], C.shape[1]
    Cd, Vd = C.astype(dtype), Cdot.astype(dtype)
    Cpd, Vpd = Cp.astype(dtype), Vp.astype(dtype)
    n = C.shape[0]
    rows = np.arange(n_chains)
    last = times.shape[1] - 1
    seg = np.zeros(n_chains, dtype=np.int64)
    a = np.empty((4, n_chains, d), dtype=dtype)
    t0 = np.zeros(n_chains)
    delta = np.ones(n_chains)
    pred = np.empty((n_chains, d), dtype=dtype)
    boundary = times[:, 1].copy()  # end of each chain's current segment
    moved = np.zeros(n_chains, dtype=bool)
    changed = rows
    for T in range(1, horizon + 1):
        if T > 1:
            moved[:] = False
            while True:  # advance each chain to the segment containing T (T only grows)
                adv = np.flatnonzero(boundary < T)
                adv = adv[seg[adv] < last - 1]
                if adv.size == 0:
                    break
                seg[adv] += 1
                boundary[adv] = times[adv, seg[adv] + 1]
                moved[adv] = True
            changed = np.flatnonzero(moved)
        if changed.size:
            r = seg[changed]
            t0[changed] = times[changed, r]
            delta[changed] = times[changed, r + 1] - t0[changed]
            dl = delta[changed].astype(dtype)[:, None]
            prev = tokens[changed, np.maximum(r - 1, 0)]
            C0, V0 = Cpd[prev], Vpd[prev]
            first = np.flatnonzero(r == 0)
            C0[first], V0[first] = Cd[frame[changed[first]]], Vd[frame[changed[first]]]
            C1, V1 = Cpd[tokens[changed, r]], Vpd[tokens[changed, r]]
            a[0, changed] = C0
            a[1, changed] = dl * V0
            a[2, changed] = 3 * (C1 - C0) - dl * (2 * V0 + V1)
            a[3, changed] = 2 * (C0 - C1) + dl * (V0 + V1)
        u = ((T - t0) / delta).astype(dtype)[:, None]
        np.multiply(a[3], u, out=pred)
        pred += a[2]
        pred *= u
        pred += a[1]
        pred *= u
        pred += a[0]
        valid = (frame + T < n) & (times[:, -1] >= T)
        yield T, valid, pred


def errors_from_knots(C, Cdot, frame, tokens, times, Cp, Vp, horizon, progress=None):
    """Prediction errors of continuations given as prototype knots.

    See :func:`_hermite_steps` for the chains. Errors are computed in float32:
    they are of order 0.1, far above its resolution.

    Returns
    -------
    list of ndarray
        For T = 1 .. horizon, the errors ||C^j_{t+T} - C*_{t+T}|| of every
        chain with both a prediction and ground truth at t + T.
    """
    target = C.astype(np.float32)
    last = C.shape[0] - 1
    # Chains usually come in equal blocks per frame (n_samples each): then the
    # target is broadcast over a block instead of gathered for every chain.
    starts, counts = np.unique(frame, return_counts=True)
    block = counts[0] if (counts == counts[0]).all() and np.array_equal(
        frame, np.repeat(starts, counts[0])) else None
    out = []
    for T, valid, pred in _hermite_steps(C, Cdot, frame, tokens, times, Cp, Vp, horizon):
        if block is None:
            pred -= target[np.minimum(frame + T, last)]
        else:
            pred.reshape(starts.size, block, -1)[...] -= target[np.minimum(starts + T, last)][:, None]
        out.append(np.sqrt(np.einsum("ij,ij->i", pred, pred))[valid])
        if progress is not None:
            progress.update(1)
    return out


def predicted_frames(C, Cdot, frame, tokens, times, Cp, Vp, horizon):
    """The predicted configurations themselves, shape (n_chains, horizon, d).

    NaN where a chain has no prediction or the sequence has no ground truth.
    """
    out = np.full((tokens.shape[0], horizon, C.shape[1]), np.nan)
    for T, valid, pred in _hermite_steps(C, Cdot, frame, tokens, times, Cp, Vp, horizon, np.float64):
        out[valid, T - 1] = pred[valid]
    return out


def predictor_error(model, prototypes=None, sequences=None, lam=None, horizon=70, n_samples=50,
                    rng=None, mode="stochastic", progress=None):
    """Monte Carlo prediction error E_T (equation 9) over test sequences.

    Parameters
    ----------
    model : VLMM or StructuredModel
        A VLMM over prototype sequences, or a structured behaviour model
        (which carries its own prototypes).
    prototypes : Prototypes
        The prototypes the VLMM's symbols index (not needed for a
        StructuredModel). Their λ and derivative window define the features.
    sequences : Sequence, ndarray of shape (n_frames, d), or a list of them
        Test data; only the configuration vectors C are used.
    lam : float, optional
        λ of equation 2: used if the prototypes were made without one,
        otherwise it must equal theirs.
    horizon : int
        Largest T (70 frames ≈ 3 s at 25 fps; 150 at 50 fps).
    n_samples : int
        Stochastic predictions per frame (50 in the paper).
    rng : numpy.random.Generator, int or None
    mode : {"stochastic", "ml"}
    progress : bool, optional
        Show a progress bar; by default yes, unless the environment variable
        ``TQDM_DISABLE`` is set (``make`` sets it so stored outputs hold no bar).

    Returns
    -------
    PredictionError
    """
    from tqdm.auto import tqdm

    seqs = _as_arrays(sequences)
    horizon = check_int(horizon, "horizon", minimum=1)
    n_samples = check_int(n_samples, "n_samples", minimum=1)
    rng = check_rng(rng)
    if mode not in ("stochastic", "ml"):
        raise ValueError(f"mode must be 'stochastic' or 'ml', got {mode!r}")
    structured = hasattr(model, "continuations")
    if structured:
        prototypes = model.prototypes
    elif prototypes is None:
        raise ValueError("prototypes is required for a prototype VLMM")
    if prototypes.lam is None:
        if lam is None:
            raise ValueError("the prototypes do not know λ: pass lam= here or to Prototypes")
        prototypes = copy.copy(prototypes)  # the caller's object is left as it was
        prototypes.lam = check_float(lam, "lam", minimum=1e-12)
    elif lam is not None and not np.isclose(lam, prototypes.lam):
        raise ValueError(f"lam={lam} differs from the prototypes' λ={prototypes.lam}")
    if not structured and model.n_symbols > prototypes.n_prototypes:
        raise ValueError(f"the model has {model.n_symbols} symbols but there are only "
                         f"{prototypes.n_prototypes} prototypes")
    for i, C in enumerate(seqs):
        if C.shape[1] != prototypes.dim:
            raise ValueError(f"sequences[{i}] has {C.shape[1]} dimensions but the prototypes "
                             f"have {prototypes.dim}")
    Cp, Vp = prototypes.configuration, prototypes.velocity
    per_T = [[] for _ in range(horizon)]
    if progress is None:
        # tqdm's notebook bar ignores TQDM_DISABLE, so it is read here (`make` sets it).
        progress = os.environ.get("TQDM_DISABLE", "").lower() not in ("1", "true", "yes")
    bar = tqdm(total=horizon * len(seqs), desc="prediction error", leave=False,
               disable=not progress)
    for C in seqs:
        if structured:
            frame, Cdot, tokens, times = model.continuations(C, horizon, n_samples, rng, mode)
        else:
            frame, Cdot, tokens, times = vlmm_continuations(model, prototypes, C, horizon,
                                                            n_samples, rng, mode)
        # Chunks of whole frames small enough to stay in cache: the work per
        # step is a few passes over (chains, d) arrays.
        step = max(n_samples, (CHUNK_VALUES // (C.shape[1] * n_samples)) * n_samples)
        for lo in range(0, frame.size, step):
            part = slice(lo, lo + step)
            errs = errors_from_knots(C, Cdot, frame[part], tokens[part], times[part], Cp, Vp,
                                     horizon)
            for T, e in enumerate(errs):
                per_T[T].append(e)
        bar.update(horizon)
    bar.close()
    errs = [np.concatenate(e) for e in per_T]
    mean = np.array([e.mean() if e.size else np.nan for e in errs])
    mad = np.array([np.abs(e - m).mean() if e.size else np.nan for e, m in zip(errs, mean)])
    return PredictionError(T=np.arange(1, horizon + 1), mean=mean, mad=mad,
                           count=np.array([e.size for e in errs]))


def extrapolate(model, prototypes=None, sequence=None, at=None, n_frames=12, mode="ml", rng=None):
    """Extrapolated configurations from chosen frames of a sequence (Figure 7).

    Parameters
    ----------
    model : VLMM or StructuredModel
    prototypes : Prototypes
        Not needed for a StructuredModel.
    sequence : Sequence or ndarray, shape (n_frames, d)
    at : array_like of int
        Frames to extrapolate from (each must have a full derivative window).
    n_frames : int
        How far ahead.
    mode : {"ml", "stochastic"}

    Returns
    -------
    ndarray, shape (len(at), n_frames, d)
        Predicted C_{t+1} .. C_{t+n_frames}; NaN past the end of the sequence.
    """
    (C,) = _as_arrays(sequence)
    rng = check_rng(rng)
    structured = hasattr(model, "continuations")
    if structured:
        prototypes = model.prototypes
        frame, Cdot, tokens, times = model.continuations(C, n_frames, 1, rng, mode)
    else:
        frame, Cdot, tokens, times = vlmm_continuations(model, prototypes, C, n_frames, 1, rng, mode)
    at = np.asarray(at, dtype=np.int64)
    rows = np.searchsorted(frame, at)
    if np.any(rows >= frame.size) or np.any(frame[np.minimum(rows, frame.size - 1)] != at):
        raise ValueError("at holds frames that cannot be predicted from "
                         "(before the first full derivative window or outside the sequence)")
    return predicted_frames(C, Cdot, frame[rows], tokens[rows], times[rows],
                            prototypes.configuration, prototypes.velocity, n_frames)
