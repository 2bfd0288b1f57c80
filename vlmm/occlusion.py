"""Help for tracking, measured: filling occlusion gaps with a behaviour model (beyond the paper).

The paper claims its models can improve "the robustness and efficiency of
object tracking systems" and never measures it. Here a tracker's loss of
data is simulated on test sequences whose ground truth is known: frames
``a .. a + g - 1`` (a gap of g frames) of some or all columns of C are
hidden, and three fills are compared with the truth:

* **spline** (what capture software does, and what :func:`vlmm.data.motion.fill_gaps`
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


# --------------------------------------------------------------- ground truth
def marker_ground_truth(split="test"):
    """The synthetic marker sequences as captured before their occlusion gaps, as C.

    The capture is regenerated with the seeds :func:`vlmm.data.datasets.load`
    uses, with no gaps drawn (they are drawn last, so the motion and noise are
    the same), and normalised as acquisition does (:func:`vlmm.data.markers.acquire`).

    Parameters
    ----------
    split : {"test", "train"}

    Returns
    -------
    list of ndarray, shape (n_frames, 39)
    """
    from .data import datasets, markers
    if split not in ("train", "test"):
        raise ValueError(f"split must be 'train' or 'test', got {split!r}")
    return [markers.acquire(rec) for rec in _marker_captures(split, datasets.PARAMS["markers"], gaps=False)]


def _marker_captures(split, p, gaps=True):
    """The raw captures behind ``datasets.load("markers")`` (the seeds of its generator)."""
    from .data import markers
    seeds = np.random.SeedSequence(p["seed"]).spawn(p["n_train"] + p["n_test"])
    seeds = seeds[:p["n_train"]] if split == "train" else seeds[p["n_train"]:]
    return [markers.capture(np.random.default_rng(s), noise_mm=p["noise_mm"], gap_rate=p["gap_rate"] if gaps else 0.0,
                            gap_frames=tuple(p["gap_frames"]), variability=p["variability"]) for s in seeds]


def marker_columns(names):
    """The columns of C holding the named markers (:data:`vlmm.data.markers.MARKERS`), x, y, z each."""
    from .data.markers import MARKERS
    if isinstance(names, str):
        names = [names]
    unknown = [n for n in names if n not in MARKERS]
    if unknown:
        raise ValueError(f"unknown markers {unknown}; the markers are {MARKERS}")
    return np.array([3 * MARKERS.index(n) + k for n in names for k in range(3)])


# --------------------------------------------------------------------------- rules
LONG_S = 1.0
SHORT_S = 0.5
#: The rules for the paper-versus-replication table's "beyond the paper" rows,
#: each the paper's claim (the model helps tracking) at some gaps, so that
#: "holds" always means the model helps. "The better interpolation" is, at
#: each gap length and case, whichever of the cubic spline and the straight
#: line has the lower mean error. (The short-gap rule once stated the
#: opposite, that the model does not help there, so its "fails" meant the
#: model helped; it now states the paper's claim like the others.)
RULES = {
    "occlusion_bridge": f"the bridge's mean error is below the better interpolation's (cubic spline or "
                        f"straight line) at every gap of {LONG_S:g} s and longer, in every case",
    "occlusion_extrapolation": "the maximum-likelihood extrapolation's mean error (from before the gap "
                               "only) is below the better interpolation's at every gap of "
                               f"{LONG_S:g} s and longer, in every case",
    "occlusion_short_gaps": f"the paper's claim at short gaps too: at every gap of {SHORT_S:g} s and shorter, "
                            "in every case, the better model fill (bridge or extrapolation) has a mean error "
                            "below the better interpolation's",
}


def verdicts(table):
    """The occlusion rules (:data:`RULES`) called on ``figures/fig13_occlusion.csv``.

    Parameters
    ----------
    table : pandas.DataFrame
        Columns ``dataset, method, gap_s, mean, mad, n``, methods :data:`METHODS`.

    Returns
    -------
    pandas.DataFrame
        ``rule, text, values, verdict`` ("holds": the model helps, as the rule
        states; or "fails"); ``values`` gives, per case and gap, the ratio of
        mean errors (model fill / better interpolation, below 1: the model
        helps) the verdict rests on.
    """
    import pandas as pd
    missing = {"dataset", "method", "gap_s", "mean", "mad", "n"} - set(table.columns)
    if missing:
        raise ValueError(f"table lacks columns {sorted(missing)}")
    wide = table.pivot(index=["dataset", "gap_s"], columns="method", values="mean")
    if set(METHODS) - set(wide.columns):
        raise ValueError(f"table needs the methods {METHODS}")
    ratio = wide[["extrapolation", "bridge"]].div(wide[list(INTERPOLATIONS)].min(axis=1), axis=0)
    gap = ratio.index.get_level_values("gap_s").to_numpy()
    long, short = gap >= LONG_S, gap <= SHORT_S

    def quote(sel, methods):
        return "; ".join(f"{d} {g:g} s: " + ", ".join(f"{m} {ratio.loc[(d, g), m]:.2f}" for m in methods)
                         for d, g in ratio.index[sel])

    rows = [("occlusion_bridge", bool((ratio.bridge[long] < 1).all()), quote(long, ["bridge"])),
            ("occlusion_extrapolation", bool((ratio.extrapolation[long] < 1).all()), quote(long, ["extrapolation"])),
            ("occlusion_short_gaps", bool((ratio[short].min(axis=1) < 1).all()),
             quote(short, ["extrapolation", "bridge"]))]
    return pd.DataFrame([dict(rule=r, text=RULES[r], values=v, verdict="holds" if ok else "fails")
                         for r, ok, v in rows])


def interpolation_wins(table):
    """Where an interpolation beats both model fills: the gaps at which the behaviour model does not help.

    Returns
    -------
    pandas.DataFrame
        ``dataset, gap_s, interpolation`` (the better one), ``its_mean`` and
        ``best_model_fill, its_mean_model`` for every (case, gap length) at
        which the better interpolation's mean error is the lowest of all.
    """
    import pandas as pd
    wide = table.pivot(index=["dataset", "gap_s"], columns="method", values="mean")
    interp, model = wide[list(INTERPOLATIONS)], wide[["extrapolation", "bridge"]]
    wins = interp.min(axis=1) < model.min(axis=1)
    out = pd.DataFrame(dict(interpolation=interp.idxmin(axis=1), its_mean=interp.min(axis=1),
                            best_model_fill=model.idxmin(axis=1), its_mean_model=model.min(axis=1)))
    return out[wins].reset_index()


def crossover(table):
    """Per case, the shortest gap from which the bridge beats the better interpolation at every longer gap.

    Returns
    -------
    pandas.Series
        Seconds, indexed by ``dataset``; NaN where the bridge is not below at the longest gap.
    """
    import pandas as pd
    wide = table.pivot(index=["dataset", "gap_s"], columns="method", values="mean")
    better = wide["bridge"] < wide[list(INTERPOLATIONS)].min(axis=1)
    out = {}
    for d, b in better.groupby(level="dataset", sort=False):
        b = b.droplevel("dataset").sort_index(kind="stable")
        tail = np.logical_and.accumulate(b.to_numpy()[::-1])[::-1]   # below at this gap and every longer one
        out[d] = float(b.index[np.argmax(tail)]) if tail.any() else np.nan
    return pd.Series(out, name="crossover_s").rename_axis("dataset")
