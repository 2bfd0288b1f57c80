"""Help for tracking, measured: filling occlusion gaps with a behaviour model (beyond the paper).

The paper claims its models can improve "the robustness and efficiency of
object tracking systems" and never measures it. Here a tracker's loss of
data is simulated on test sequences whose ground truth is known: frames
``a .. a + g - 1`` (a gap of g frames) of some or all columns of C are
hidden, and three fills are compared with the truth:

* **spline** (what capture software does, and what :func:`vlmm.motion.fill_gaps`
  does at acquisition): a cubic spline (not-a-knot) through every observed
  frame of each hidden column, across the gap;
* **linear**: the straight line from the last frame before the gap to the
  first after it. An interpolating cubic spline follows the capture noise of
  the frames next to the gap and carries it, amplified, into the gap; the
  chord does not, and at long gaps it does not overshoot either, so it is the
  stronger of the two interpolations here, and the rules compare the model
  with the better of them;
* **extrapolation**: the behaviour model's maximum-likelihood continuation
  (:meth:`vlmm.PrototypeVLMM.extrapolate`) from the frames before the gap, as
  an online tracker would predict while the target is lost;
* **bridge**: of ``n_samples`` sampled continuations from before the gap
  (:meth:`~vlmm.PrototypeVLMM.predict`), the one that best meets what is
  observed afterwards (the least mean squared difference over the ``match``
  frames after the gap and, when only some columns are hidden, over the
  visible columns inside it), blended into the frame after the gap: its
  residual there is added in with weights rising smoothly (3u² - 2u³) from
  0 at the gap's start to 1 at its end.

The error of one filled gap is the mean over its frames of the Euclidean norm
of the difference in the hidden columns (as in equation 9). Gaps are placed at
seeded random frames; every method fills the same gaps.
"""
import numpy as np
from scipy.interpolate import CubicSpline

from ._checks import check_array, check_float, check_index_array, check_int, check_rng
from .prediction import predicted_frames

GAPS_S = (0.2, 0.5, 1.0, 2.0, 4.0)
METHODS = ("spline", "linear", "extrapolation", "bridge")
INTERPOLATIONS = ("spline", "linear")
MATCH_S = 0.2


def gap_frames(seconds, fps):
    """A gap of ``seconds`` at ``fps`` in whole frames (rounded, at least 1)."""
    seconds, fps = check_float(seconds, "seconds", minimum=0.0), check_float(fps, "fps", minimum=1e-9)
    return max(round(seconds * fps), 1)


def gap_starts(n_frames, gap, n_gaps, rng, before=1, after=1):
    """Random first frames of gaps, each with ``before`` observed frames before and ``after`` after.

    Parameters
    ----------
    n_frames, gap, n_gaps : int
    rng : numpy.random.Generator or int
    before, after : int
        Observed frames needed before and after each gap.

    Returns
    -------
    ndarray of int, shape (n_gaps,)
        Starts a with ``before <= a`` and ``a + gap + after <= n_frames``, uniformly drawn (independently).
    """
    n_frames, gap = check_int(n_frames, "n_frames", minimum=1), check_int(gap, "gap", minimum=1)
    n_gaps = check_int(n_gaps, "n_gaps", minimum=0)
    before, after = check_int(before, "before", minimum=0), check_int(after, "after", minimum=0)
    rng = check_rng(rng)
    last = n_frames - gap - after
    if last < before:
        raise ValueError(f"a gap of {gap} frames with {before} frames before and {after} after does not fit "
                         f"in {n_frames} frames")
    return rng.integers(before, last + 1, size=n_gaps)


def _check(C, starts, gap, columns, before=1, after=1):
    C = check_array(C, "C", ndim=2)
    gap = check_int(gap, "gap", minimum=1)
    starts = check_index_array(starts, "starts", C.shape[0]).ravel()
    if starts.size and (starts.min() < before or starts.max() + gap + after > C.shape[0]):
        raise ValueError(f"every gap needs {before} observed frames before it and {after} after it "
                         f"in the {C.shape[0]} frames of C")
    columns = np.arange(C.shape[1]) if columns is None else check_index_array(columns, "columns", C.shape[1]).ravel()
    if columns.size == 0 or np.unique(columns).size != columns.size:
        raise ValueError("columns must name at least one column of C, each once")
    return C, starts, gap, columns


def spline_fill(C, starts, gap, columns=None):
    """Cubic-spline fills of gaps, through every frame of C outside each gap.

    Parameters
    ----------
    C : ndarray, shape (n_frames, d)
        The sequence (what is inside the gaps is ignored).
    starts : array_like of int, shape (n_gaps,)
        First frame of each gap, filled one at a time.
    gap : int
        Frames per gap.
    columns : array_like of int, optional
        The hidden columns (default: all).

    Returns
    -------
    ndarray, shape (n_gaps, gap, n_columns)

    Examples
    --------
    >>> t = np.arange(20.0)[:, None]
    >>> spline_fill(np.hstack([t, t ** 3]), [5], 4).round(6).tolist()[0][0]
    [5.0, 125.0]
    """
    C, starts, gap, columns = _check(C, starts, gap, columns)
    t = np.arange(C.shape[0])
    out = np.empty((starts.size, gap, columns.size))
    for k, a in enumerate(starts):
        seen = (t < a) | (t >= a + gap)
        out[k] = CubicSpline(t[seen], C[seen][:, columns], axis=0)(t[a:a + gap])
    return out


def linear_fill(C, starts, gap, columns=None):
    """Straight-line fills of gaps, from the frame before each gap to the frame after it.

    Parameters and result as for :func:`spline_fill`.

    Examples
    --------
    >>> linear_fill(np.arange(10.0)[:, None] * [1.0, -2.0], [3], 2).tolist()
    [[[3.0, -6.0], [4.0, -8.0]]]
    """
    C, starts, gap, columns = _check(C, starts, gap, columns)
    u = np.arange(1, gap + 1)[None, :, None] / (gap + 1)
    left, right = C[starts - 1][:, None, columns], C[starts + gap][:, None, columns]
    return left + u * (right - left)


def _before(model, n_frames):
    """Frames needed before a gap: the model predicts from frames with a full derivative window."""
    return n_frames - model.predictable_frames(n_frames).size + 1


def _continuations(model, C, starts, horizon, n_samples, rng, mode):
    """(n_gaps, n_samples, horizon, d) continuations of ``model`` from the frame before each gap."""
    cont = model.continuations(C, horizon, n_samples, rng, mode=mode, frames=starts - 1, beyond_data=True)
    P = model.prototypes_
    pred = predicted_frames(C, cont, P.configuration, P.velocity, horizon)
    return pred.reshape(starts.size, n_samples, horizon, C.shape[1])


def extrapolation_fill(model, C, starts, gap, columns=None):
    """The model's maximum-likelihood continuation from the frames before each gap.

    Parameters
    ----------
    model : PrototypeVLMM or StructuredModel
        Fitted behaviour model.
    C : ndarray, shape (n_frames, d)
        Only the frames before each gap are used.
    starts, gap, columns
        As for :func:`spline_fill`; each gap needs a full derivative window before it.

    Returns
    -------
    ndarray, shape (n_gaps, gap, n_columns)
    """
    C, starts, gap, columns = _check(C, starts, gap, columns, before=_before(model, len(C)))
    return _continuations(model, C, starts, gap, 1, None, "ml")[:, 0][:, :, columns]


def bridge_fill(model, C, starts, gap, columns=None, n_samples=50, rng=None, match=5):
    """The sampled continuation that best meets the observed frames after each gap, blended in.

    Parameters
    ----------
    model : PrototypeVLMM or StructuredModel
        Fitted behaviour model.
    C : ndarray, shape (n_frames, d)
        Observed outside the gaps (and in the visible columns inside them).
    starts, gap, columns
        As for :func:`spline_fill`.
    n_samples : int
        Continuations sampled per gap.
    rng : numpy.random.Generator, int or None
    match : int
        Observed frames after the gap the continuations are compared with.

    Returns
    -------
    ndarray, shape (n_gaps, gap, n_columns)
    """
    match = check_int(match, "match", minimum=1)
    C, starts, gap, columns = _check(C, starts, gap, columns, before=_before(model, len(C)), after=match)
    n_samples = check_int(n_samples, "n_samples", minimum=1)
    pred = _continuations(model, C, starts, gap + match, n_samples, check_rng(rng), "stochastic")
    frames = starts[:, None] + np.arange(gap + match)[None, :]                     # (n_gaps, gap + match)
    seen = np.ones((gap + match, C.shape[1]), dtype=bool)
    seen[:gap, columns] = False
    sq = (pred - C[frames][:, None]) ** 2                                          # (n_gaps, n_samples, H, d)
    score = np.where(seen, sq, 0.0).sum(axis=(2, 3)) / seen.sum()
    best = pred[np.arange(starts.size), np.argmin(np.nan_to_num(score, nan=np.inf), axis=1)]
    residual = C[starts + gap][:, columns] - best[:, gap, columns]                 # at the frame after the gap
    u = np.arange(1, gap + 1) / (gap + 1)
    weight = u * u * (3 - 2 * u)
    return best[:, :gap][:, :, columns] + weight[None, :, None] * residual[:, None, :]


def fill_errors(filled, C, starts, gap, columns=None):
    """Mean over each gap's frames of ||filled - C|| in the hidden columns, shape (n_gaps,).

    NaN where a fill has no prediction (a continuation shorter than the gap).
    """
    C, starts, gap, columns = _check(C, starts, gap, columns)
    filled = check_array(filled, "filled", ndim=3, shape=(starts.size, gap, columns.size), finite=False)
    truth = C[starts[:, None] + np.arange(gap)[None, :]][:, :, columns]
    return np.linalg.norm(filled - truth, axis=2).mean(axis=1)


def occlusion_errors(model, sequences, fps, gaps_s=GAPS_S, n_gaps=20, rng=None, columns=None, n_samples=50,
                     match_s=MATCH_S):
    """Every fill at every gap length over test sequences: the rows of ``figures/fig13_occlusion.csv``.

    Parameters
    ----------
    model : PrototypeVLMM or StructuredModel
        Fitted on training data.
    sequences : list of ndarray, shape (n_frames, d)
        Ground truth test sequences.
    fps : float
    gaps_s : sequence of float
        Gap lengths in seconds.
    n_gaps : int
        Gaps per sequence and gap length.
    rng : numpy.random.Generator, int or None
        Draws the gap places and the bridge's samples.
    columns : array_like of int, optional
        Hidden columns (default all: the whole figure is lost).
    n_samples : int
        The bridge's sampled continuations per gap.
    match_s : float
        Seconds after the gap the bridge matches.

    Returns
    -------
    table : pandas.DataFrame
        ``method, gap_s, mean, mad, n``: mean error over gaps, its mean absolute deviation, gaps.
    errors : dict of (method, gap_s) to ndarray
        Every gap's error.
    """
    import pandas as pd
    rng = check_rng(rng)
    if isinstance(sequences, np.ndarray):
        sequences = [sequences]
    match = gap_frames(match_s, fps)
    errors = {}
    for seconds in gaps_s:
        g = gap_frames(seconds, fps)
        per = {m: [] for m in METHODS}
        for C in sequences:
            C = check_array(C, "sequences[i]", ndim=2)
            starts = gap_starts(len(C), g, n_gaps, rng, before=_before(model, len(C)), after=match)
            fills = {"spline": spline_fill(C, starts, g, columns), "linear": linear_fill(C, starts, g, columns),
                     "extrapolation": extrapolation_fill(model, C, starts, g, columns),
                     "bridge": bridge_fill(model, C, starts, g, columns, n_samples, rng, match)}
            for m in METHODS:
                per[m].append(fill_errors(fills[m], C, starts, g, columns))
        for m in METHODS:
            errors[(m, float(seconds))] = np.concatenate(per[m])
    rows = []
    for (m, seconds), e in errors.items():
        e = e[np.isfinite(e)]
        rows.append(dict(method=m, gap_s=seconds, mean=float(e.mean()), mad=float(np.abs(e - e.mean()).mean()),
                         n=int(e.size)))
    return pd.DataFrame(rows), errors
